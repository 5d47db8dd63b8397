"""Sweeps: a real local Dask cluster equals the serial run; resume; a failing case is recorded."""

import csv
import json

import pytest

from granular_cli.sweep import Case, ResultsFile, make_cases, parse_range, run_sweep, simulated_windows
from granular_cli.errors import InputError
from granular_cli.sweep.engines import run_case

COMPARED = ("case_id", "chi", "theta_deg", "order_parameter", "error", "transformed")


def _rows(path):
    with open(path, newline="") as fh:
        return sorted(({k: r[k] for k in COMPARED} for r in csv.DictReader(fh)), key=lambda r: r["case_id"])


def test_parse_range():
    assert parse_range("0.2:0.3:0.05") == [0.2, 0.25, 0.3]
    assert parse_range("0.4") == [0.4] and parse_range("0.1,0.2") == [0.1, 0.2]
    for bad in ("0.3:0.2:0.1", "0.2:0.3:0", "a:b:c", "nan"):
        with pytest.raises(ValueError):
            parse_range(bad)


def test_local_dask_cluster_equals_serial(tmp_path):
    cases = make_cases("P8'->P7'", parse_range("0.2:0.5:0.05"), strain=-0.2, engine="geometry",
                       thetas=[20.0, 30.0])
    serial, parallel = tmp_path / "serial.csv", tmp_path / "dask.csv"
    assert run_sweep(cases, serial, workers=0)["ran"] == len(cases)
    stats = run_sweep(cases, parallel, workers=2)  # scheduler + 2 worker processes on loopback
    assert stats == {"total": len(cases), "skipped": 0, "ran": len(cases), "failed": 0}
    assert _rows(serial) == _rows(parallel)


def test_interrupted_sweep_resumes_only_missing(tmp_path):
    cases = make_cases("P8'->P3'", parse_range("0.3:0.6:0.05"), strain=-0.2, engine="geometry")
    out = tmp_path / "r.csv"

    def stop_after_three(row, done, todo):
        if done == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(cases, out, workers=0, on_done=stop_after_three)
    assert len(ResultsFile(out).rows()) == 3
    with open(out, "a") as fh:  # a row half-written when the process was killed
        fh.write("P8'->P3'|chi=0.45")
    stats = run_sweep(cases, out, workers=0)
    assert stats["skipped"] == 3 and stats["ran"] == len(cases) - 3
    ids = [r["case_id"] for r in ResultsFile(out).rows()]
    assert sorted(ids) == sorted(c.case_id for c in cases) and len(ids) == len(set(ids))


def test_failing_case_is_recorded_others_finish(tmp_path):
    good = make_cases("P8'->P7'", [0.3, 0.4], strain=-0.2, engine="geometry")
    bad = Case("P8'->P7'", 1.0, -0.2, "geometry")  # θ undefined at χ = 1: make_design raises
    out = tmp_path / "r.csv"
    stats = run_sweep(good[:1] + [bad] + good[1:], out, workers=0)
    assert stats["failed"] == 1 and stats["ran"] == 3
    rows = {r["case_id"]: r for r in ResultsFile(out).rows()}
    assert "DesignError" in rows[bad.case_id]["error"] and "undefined" in rows[bad.case_id]["error"]
    assert all(rows[c.case_id]["error"] == "" for c in good)


def test_friction_is_part_of_the_case_and_reaches_the_simulator():
    (plain,) = make_cases("P8'->P7'", [0.4], strain=-0.05, engine="builtin")
    (fric,) = make_cases("P8'->P7'", [0.4], strain=-0.05, engine="builtin", mu=0.1)
    assert "mu=" not in plain.case_id and fric.case_id.endswith("|mu=0.1")   # old results files still resume
    r0, r1 = run_case(plain.to_dict()), run_case(fric.to_dict())
    assert r0["error"] == r1["error"] == "" and r1["converged"]
    s0, s1 = (json.loads(r["sigma_MPa"]) if isinstance(r["sigma_MPa"], str) else r["sigma_MPa"] for r in (r0, r1))
    assert s1["-0.05"] < s0["-0.05"] < 0          # friction resists the rearrangement: more compressive
    with pytest.raises(InputError, match="mu"):
        make_cases("P8'->P7'", [0.4], strain=-0.05, engine="builtin", mu=-0.1)


def test_sweep_cli_refuses_a_negative_mu_and_writes_nothing(tmp_path):
    from tests.conftest import run_cli

    out = tmp_path / "r.csv"
    r = run_cli("sweep", "P8p-P7p", "--chi", "0.4", "--mu", "-1", "--workers", "0", "-o", out)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--mu" in r.stderr and "-1" in r.stderr
    assert not out.exists()


def test_run_case_never_raises():
    row = run_case(Case("P8'->P7'", 0.4, -0.2, "no-such-engine").to_dict())
    assert row["error"].startswith("KeyError")


def test_simulated_windows_criterion():
    rows = [{"pair": "A", "chi": c, "transformed": t, "order_parameter": "1"} for c, t in
            [(0.2, "False"), (0.25, "True"), (0.3, "True"), (0.35, "False"), (0.4, "True")]]
    wins, pts = simulated_windows(rows, "A")
    assert wins == [(0.25, 0.3), (0.4, 0.4)] and len(pts) == 5


@pytest.mark.calculix
def test_calculix_engine_case(tmp_path):
    """One real CalculiX case through the sweep machinery (coarse mesh, small strain)."""
    from granular_cli.decks import find_ccx

    if find_ccx() is None:
        pytest.skip("ccx not installed")
    cases = make_cases("P8'->P7'", [0.4], strain=-0.04, engine="calculix", mesh_mm=1.5)
    out = tmp_path / "ccx.csv"
    stats = run_sweep(cases, out, workers=0)
    (row,) = ResultsFile(out).rows()
    assert stats["failed"] == 0, row["error"]
    assert row["converged"] == "True" and row["order_parameter"] not in ("", None)
    assert 0.0 <= float(row["order_parameter"]) < 0.5  # at ε = −0.04 nothing has rearranged yet


def test_existing_scheduler_by_address(tmp_path):
    """--scheduler tcp://host:port: submit to a cluster that is already running."""
    from dask.distributed import LocalCluster

    cases = make_cases("P7'->P3'", [0.4, 0.5, 0.6], strain=-0.2, engine="geometry")
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None,
                      host="127.0.0.1") as cluster:
        stats = run_sweep(cases, tmp_path / "r.csv", scheduler=cluster.scheduler_address)
    assert stats["ran"] == 3 and stats["failed"] == 0
    run_sweep(cases, tmp_path / "s.csv", workers=0)
    assert _rows(tmp_path / "r.csv") == _rows(tmp_path / "s.csv")


def test_sigkilled_sweep_resumes(tmp_path):
    """A real `granular sweep` process killed with SIGKILL mid-run: the rerun computes only the rest."""
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "r.csv"
    args = [sys.executable, "-m", "granular_cli.cli.app", "sweep", "P8p-P7p", "--chi", "0.2:0.45:0.05",
            "--strain", "-0.05", "--engine", "builtin", "--workers", "0", "-o", str(out), "--json"]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.time() + 120
    while time.time() < deadline and len(ResultsFile(out).rows()) < 2:
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    done = len(ResultsFile(out).rows())
    assert 2 <= done < 6, done
    r = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    import json

    stats = json.loads(r.stdout)
    assert stats["skipped"] == done and stats["ran"] == 6 - done
    ids = [row["case_id"] for row in ResultsFile(out).rows()]
    assert len(ids) == 6 and len(set(ids)) == 6


@pytest.mark.parametrize("args,named", [
    (["--chi", "0:1:1e-9"], "--chi"),                 # a billion cases: refused before any is made
    (["--chi", "0.4", "--workers", "1000000"], "--workers"),
    (["--chi", "0.4", "--theta", "400"], "--theta"),
])
def test_sweep_cli_refuses_sizes_past_their_limits_in_one_line(tmp_path, args, named):
    from tests.conftest import run_cli

    out = tmp_path / "r.csv"
    r = run_cli("sweep", "P8p-P7p", *args, "--engine", "geometry", "-o", out)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and named in r.stderr and "valid" in r.stderr
    assert not out.exists()


def test_results_must_be_a_csv(tmp_path):
    from tests.conftest import run_cli

    r = run_cli("sweep", "P8p-P7p", "--chi", "0.4", "--engine", "geometry", "-o", tmp_path / "r.json")
    assert r.returncode == 2 and ".csv" in r.stderr and not (tmp_path / "r.json").exists()


def test_a_damaged_results_file_is_refused_and_left_as_it_was(tmp_path):
    """A row without the file's columns (not a cut-off last line) is damage: one line naming the line,
    exit 2, the file byte for byte as it was; a cut-off last line is noted and its case runs again."""
    from tests.conftest import run_cli

    out = tmp_path / "r.csv"
    args = ("sweep", "P8p-P7p", "--chi", "0.3,0.4", "--engine", "geometry", "--workers", "0", "-o", out)
    assert run_cli(*args).returncode == 0
    good = out.read_bytes()
    out.write_bytes(good + b"garbage,row\n")
    r = run_cli(*args)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "line 4" in r.stderr
    assert out.read_bytes() == good + b"garbage,row\n"
    out.write_bytes(good[:-20])                       # the last row cut off mid-write
    r = run_cli(*args)
    assert r.returncode == 0 and "cut off" in r.stderr
    rows = ResultsFile(out).rows()
    assert len(rows) == 2 and len({row["case_id"] for row in rows}) == 2 and out.read_bytes().endswith(b"\n")
