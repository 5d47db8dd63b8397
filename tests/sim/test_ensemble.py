"""``granular simulate SCENE --seeds``: the scene once per seed, the median and range of σ_eng(ε).

Each seed's curve must be the one a single run with that seed gives, bit for bit, in this process
and in spawned workers alike; the summary must be the numbers of those curves."""

import json

import numpy as np
import pytest
from PIL import Image

from granular_cli.errors import InputError
from granular_cli.geometry.design import make_design
from granular_cli.materials import read_db
from granular_cli.sim import simulate
from granular_cli.sim.ensemble import MAX_SEEDS, parse_seeds, run_seeds
from granular_cli.sim.scene import scene_from_design
from tests.conftest import one_line_error


@pytest.fixture(scope="module")
def scene():
    d = make_design()
    mats = read_db(None)
    # the 1×1 cell to −0.03: the seeded jitter moves its saddle's path (docs/sim.md), in a second
    return scene_from_design(d, mats.get(d.soft_material), mats.get(d.hard_material), strain=-0.03)


def test_each_seed_is_the_single_run_with_that_seed(scene):
    ens = run_seeds(scene, [0, 3], workers=1)
    for k, s in enumerate((0, 3)):
        one = simulate(scene.model_copy(update={"seed": s}))
        assert np.array_equal(ens.stress_MPa[k], one.stress_MPa)       # the same run: exactly
        assert ens.iterations[k] == one.iterations.sum() and ens.converged[k] == one.converged.all()
    assert np.array_equal(ens.strain, one.strain)
    assert not np.array_equal(ens.stress_MPa[0], ens.stress_MPa[1])    # the seed does move the path


def test_spawned_workers_give_the_same_curves(scene):
    serial = run_seeds(scene, [1, 2, 4], workers=1)
    parallel = run_seeds(scene, [1, 2, 4], workers=2)
    assert parallel.workers == 2 and parallel.seeds == (1, 2, 4)
    assert np.array_equal(serial.stress_MPa, parallel.stress_MPa)
    assert np.array_equal(serial.iterations, parallel.iterations)


def test_cli_seeds_json_and_plot(cli, tmp_path):
    d, s, png = tmp_path / "design.json", tmp_path / "scene.json", tmp_path / "seeds.png"
    assert cli("design", "-o", d).returncode == 0
    assert cli("scene", d, "--strain", "-0.03", "-o", s).returncode == 0
    r = cli("simulate", s, "--seeds", "0-2", "--workers", "1", "--json", "--plot", png)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    per = np.array(out["stress_MPa"]["per_seed"])
    assert out["seeds"] == [0, 1, 2] and per.shape == (3, len(out["strain"]))
    assert np.allclose(out["stress_MPa"]["median"], np.median(per, axis=0), rtol=0, atol=0)
    assert out["stress_MPa"]["least"] == per.max(axis=0).tolist()           # σ < 0: the least compressive
    assert out["stress_MPa"]["most"] == per.min(axis=0).tolist()
    m = abs(out["stress_MPa"]["median"][-1])
    assert out["peak_strain"] == out["strain"][-1] == -0.03
    assert out["spread_at_peak_strain"] == pytest.approx((per[:, -1].max() - per[:, -1].min()) / m, rel=1e-12)
    assert len(out["iterations"]) == 3 and all(out["converged"]) and out["plot"] == str(png)
    with Image.open(png) as im:
        assert im.format == "PNG" and im.size[0] > 300
    r = cli("simulate", s, "--seeds", "0,2")                                # the tables, in words
    assert r.returncode == 0, r.stderr
    assert "median" in r.stdout and "each seed" in r.stdout and "range at ε = -0.030" in r.stdout
    r = cli("simulate", s, "--plot", tmp_path / "one.svg")                  # one run's curve
    assert r.returncode == 0 and b"<svg" in (tmp_path / "one.svg").read_bytes()[:2000]


@pytest.mark.parametrize("args,needle", [
    (("--seeds", "3-1"), "'3-1'"), (("--seeds", "-1"), "'-1'"), (("--seeds", "x"), "'x'"),
    (("--seeds", f"0-{MAX_SEEDS}"), f"asks for {MAX_SEEDS + 1} seeds"), (("--seeds", "1,1"), "a seed twice"),
    (("--seeds", "0-1", "--workers", "0"), "--workers = 0"), (("--workers", "2",), "with --seeds"),
    (("--seeds", "0-1", "--frames", "fr"), "keeps no snapshots"), (("--plot", "p.txt"), "'.txt'"),
    (("--seeds", "1_0"), "'1_0'"), (("--seeds", "+3"), "'+3'"), (("--seeds", "\u0663"), "valid"),
])
def test_bad_seeds_options_are_refused_in_one_line(cli, tmp_path, args, needle):
    d, s = tmp_path / "design.json", tmp_path / "scene.json"
    assert cli("design", "-o", d).returncode == 0
    assert cli("scene", d, "--strain", "-0.02", "-o", s).returncode == 0
    r = cli("simulate", s, *args, cwd=tmp_path)
    one_line_error(r, needle, "valid")
    assert not (tmp_path / "fr").exists() and not (tmp_path / "p.txt").exists()


@pytest.mark.parametrize("text,seeds", [("0-3", [0, 1, 2, 3]), ("5", [5]), ("0,3,5", [0, 3, 5]), (" 2-2 ", [2])])
def test_parse_seeds(text, seeds):
    assert parse_seeds(text) == seeds


def test_parse_seeds_refuses_too_many_listed():
    with pytest.raises(InputError, match="seeds"):
        parse_seeds(",".join(str(i) for i in range(MAX_SEEDS + 1)))


def test_a_seed_runs_the_scene_granular_scene_writes_for_it(cli, tmp_path):
    """--seeds N sets the imperfections' seeds as well as the jitter's, as granular scene --seed N
    does: the ensemble's seed 2 is the scene written with --seed 2, bit for bit."""
    d = tmp_path / "design.json"
    assert cli("design", "-o", d).returncode == 0
    for seed in (0, 2):
        r = cli("scene", d, "--strain", "-0.03", "--radius-scatter", "0.02", "--position-scatter", "0.05",
                "--seed", seed, "-o", tmp_path / f"rs{seed}.json")
        assert r.returncode == 0, r.stderr
    ens = json.loads(cli("simulate", tmp_path / "rs0.json", "--seeds", "0,2", "--workers", "1", "--json").stdout)
    for k, seed in enumerate((0, 2)):
        one = json.loads(cli("simulate", tmp_path / f"rs{seed}.json", "--json").stdout)
        assert ens["stress_MPa"]["per_seed"][k] == one["stress_MPa"]


def test_the_spread_is_taken_at_the_most_compressive_strain(scene):
    """An unloading path ends at ε = 0, where σ ≈ 0 and a range over the median says nothing."""
    from granular_cli.documents import SceneLoading

    there_and_back = scene.model_copy(update={"loading": SceneLoading(
        theta_deg=scene.loading.theta_deg, path=(-0.03, 0.0), d_strain=scene.loading.d_strain)})
    ens = run_seeds(there_and_back, [0, 1], workers=1)
    assert ens.strain[-1] == 0.0 and ens.strain[ens.peak] == -0.03
    k = ens.peak
    assert ens.spread() == pytest.approx((ens.low[k] - ens.high[k]) / abs(ens.median[k]), rel=1e-12)
    assert ens.spread() < 0.5


def test_an_error_in_a_worker_is_one_line_naming_the_seed(cli, tmp_path):
    d, s = tmp_path / "design.json", tmp_path / "scene.json"
    assert cli("design", "-o", d).returncode == 0
    assert cli("scene", d, "--strain", "-0.02", "-o", s).returncode == 0
    doc = json.loads(s.read_text())
    for disc in doc["discs"]:
        disc["kind"] = "S"                      # loads, but the simulator needs a soft disc
    bad = tmp_path / "hard-only.json"
    bad.write_text(json.dumps(doc))
    one_line_error(cli("simulate", bad, "--seeds", "3-4", "--workers", "1"), "seed 3: ", "soft")
    line = one_line_error(cli("simulate", bad, "--seeds", "3-4", "--workers", "2"), "soft")
    assert line.startswith(("error: seed 3: ", "error: seed 4: "))     # side by side: whichever fails first


def test_a_killed_worker_is_one_line_not_a_traceback(tmp_path):
    """kill -9 of a worker (or the kernel's out-of-memory killer) broke the pool with a 51-line
    traceback; now one line, exit 1 (a failed run, not bad input)."""
    import os
    import signal
    import subprocess
    import sys
    import time

    from tests.conftest import run_cli

    assert run_cli("design", "-o", tmp_path / "d.json").returncode == 0
    assert run_cli("scene", tmp_path / "d.json", "--strain", "-0.3", "-o", tmp_path / "s.json").returncode == 0
    p = subprocess.Popen([sys.executable, "-m", "granular_cli.cli.app", "simulate", str(tmp_path / "s.json"),
                          "--seeds", "0-63", "--workers", "2"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, env={**os.environ, "GRANULAR_DB": str(tmp_path / "db.sqlite")})
    victim, deadline = None, time.monotonic() + 60
    while victim is None and time.monotonic() < deadline:
        time.sleep(0.1)
        for pid in filter(str.isdigit, os.listdir("/proc")):
            try:
                with open(f"/proc/{pid}/stat") as f:
                    ppid = int(f.read().rsplit(")", 1)[1].split()[1])
                with open(f"/proc/{pid}/cmdline") as f:
                    cmd = f.read()
            except (OSError, ValueError, IndexError):
                continue
            if ppid == p.pid and "spawn_main" in cmd and "resource_tracker" not in cmd:
                victim = int(pid)
                break
    assert victim is not None, "no worker process appeared"
    time.sleep(0.5)                         # 64 seeds to −0.3 take ≈ 10 s on two workers: mid-run
    os.kill(victim, signal.SIGKILL)
    _, err = p.communicate(timeout=300)
    assert p.returncode == 1 and "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: a worker process ended without its result"), err


def test_ctrl_c_inside_a_compiled_kernel_is_an_interrupt_not_a_traceback(tmp_path):
    """numba's dispatcher returns from a kernel with the KeyboardInterrupt set and Python raises
    SystemError: Ctrl-C during a simulation printed that traceback and exit 1 (a review found it)."""
    import os
    import signal
    import subprocess
    import sys
    import time

    from granular_cli.cli.app import _interrupted
    from tests.conftest import run_cli

    try:
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt:
            raise SystemError("CPUDispatcher(...) returned a result with an exception set")  # noqa: B904
    except SystemError as exc:
        assert _interrupted(exc)
    assert not _interrupted(SystemError("a real one"))
    for args in (("design", "-o", tmp_path / "d.json"), ("specimen", tmp_path / "d.json", "--cells", "5x3", "-o",
                 tmp_path / "s.json"), ("scene", tmp_path / "s.json", "--mu", "0.1", "--fine", "-o", tmp_path / "f.json")):
        assert run_cli(*args).returncode == 0
    p = subprocess.Popen([sys.executable, "-m", "granular_cli.cli.app", "simulate", str(tmp_path / "f.json")],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         env={**os.environ, "GRANULAR_DB": str(tmp_path / "db.sqlite")})
    time.sleep(3.0)                          # the fine level runs ≈ 7 s: mid-solve, in a kernel or not
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130 and "Traceback" not in err, err
