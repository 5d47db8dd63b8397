"""Bad input gives one clear line on stderr and exit code 2 — no traceback, no partial output.

Unwritable output paths (files.py), NaN/inf and unphysical values in saved documents
(documents.py), and folders / binary files / bad addresses where the sweep and
``window --simulated`` expect a results CSV, a deck folder or a Dask scheduler.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from granular_cli.errors import GranularError, OutputError
from tests.conftest import one_line_error, run_cli

SWEEP = ("sweep", "P8p-P7p", "--chi", "0.4", "--engine", "geometry", "--workers", "0")


@pytest.fixture(scope="module")
def docs(tmp_path_factory):
    """A design, a specimen of it and a unit-cell scene, built once by the real commands."""
    d = tmp_path_factory.mktemp("docs")
    env = {"GRANULAR_DB": str(d / "db.sqlite")}
    for args in (("design", "-o", "design.json"),
                 ("specimen", "design.json", "--cells", "2x2", "-o", "specimen.json"),
                 ("scene", "design.json", "-o", "scene.json")):
        r = run_cli(*args, cwd=d, env=env)
        assert r.returncode == 0, r.stderr
    return {k: json.loads((d / f"{k}.json").read_text()) for k in ("design", "specimen", "scene")}


def _edited(doc: dict, path: tuple, value, out: Path) -> Path:
    doc = json.loads(json.dumps(doc))
    o = doc
    for k in path[:-1]:
        o = o[k]
    o[path[-1]] = value
    out.write_text(json.dumps(doc))       # json.dumps writes NaN / Infinity as Python's json reads them
    return out


# --- 1. unwritable output paths ------------------------------------------------------


@pytest.mark.parametrize("target", ["/proc/x.json", "/sys/x.json", "/proc/no/such/x.json"])
def test_design_to_unwritable_path(tmp_path, target):
    if not os.path.isdir("/" + target.split("/")[1]):
        pytest.skip("no /proc or /sys here")
    r = run_cli("design", "-o", target, cwd=tmp_path)
    one_line_error(r, target, "cannot write")
    assert not os.path.exists(target)


@pytest.mark.parametrize("args, target", [
    ((*SWEEP, "-o", "/proc/x.csv"), "/proc/x.csv"),
    (("window", "P8p-P7p", "--plot", "/proc/t.png"), "/proc/t.png"),
    ((*SWEEP, "--decks-only", "-o", "/proc/decks"), "/proc/decks"),
])
def test_sweep_and_plot_to_unwritable_path(tmp_path, args, target):
    if not os.path.isdir("/proc"):
        pytest.skip("no /proc here")
    one_line_error(run_cli(*args, cwd=tmp_path), target, "cannot write")
    assert not os.path.exists(target)


def test_write_bytes_failure_leaves_no_temp_file(tmp_path, monkeypatch):
    """A failure after the temp file exists (disk full, rename refused) is OutputError and
    leaves neither the temp file nor the target."""
    from granular_cli import files

    def refuse(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(files.os, "replace", refuse)
    target = tmp_path / "out.json"
    with pytest.raises(OutputError, match="cannot write .*out.json.*No space left"):
        files.write_text(target, "{}")
    assert list(tmp_path.iterdir()) == []


def test_write_bytes_temp_file_refused(tmp_path, monkeypatch):
    from granular_cli import files

    real = files.tempfile.mkstemp

    def refuse(*a, **kw):
        if kw.get("suffix") == ".tmp":
            raise PermissionError(13, "Permission denied")
        return real(*a, **kw)

    monkeypatch.setattr(files.tempfile, "mkstemp", refuse)
    with pytest.raises(OutputError, match="cannot write .*x.json.*Permission denied"):
        files.write_bytes(tmp_path / "x.json", b"{}")
    assert list(tmp_path.iterdir()) == []


def test_too_long_file_name(tmp_path):
    r = run_cli("design", "-o", "a" * 300 + ".json", cwd=tmp_path)
    one_line_error(r, "cannot write", "aaaa")
    assert list(tmp_path.iterdir()) == []


# --- 2. NaN / inf / unphysical values in documents --------------------------------------


@pytest.mark.parametrize("kind, path, value, command, field", [
    ("design", ("theta_deg",), float("nan"), ("specimen", "{f}", "--cells", "2x2", "-o", "out.json"), "theta_deg"),
    ("design", ("radius_mm",), float("inf"), ("deck", "abaqus", "{f}", "-o", "out.inp"), "radius_mm"),
    ("design", ("initial_cell", "discs", 0, "radius"), -1.0, ("scene", "{f}", "-o", "out.json"),
     "initial_cell.discs.0.radius"),
    ("design", ("stretches", 1), float("-inf"), ("scene", "{f}", "-o", "out.json"), "stretches.1"),
    ("scene", ("a1",), [float("nan"), 0.0], ("simulate", "{f}", "--json"), "a1.0"),
    ("scene", ("a2",), [0.0, 0.0], ("simulate", "{f}", "--json"), "span no area"),
    ("scene", ("loading", "theta_deg"), float("inf"), ("simulate", "{f}", "--json"), "loading.theta_deg"),
    ("specimen", ("width_mm",), float("nan"), ("export", "dxf", "{f}", "-o", "out.dxf"), "width_mm"),
    ("specimen", ("parts",), [], ("export", "stl", "{f}", "-o", "out"), "parts"),
    ("specimen", ("thickness_mm",), 0, ("export", "stl", "{f}", "-o", "out"), "thickness_mm"),
    ("specimen", ("parts",), [], ("scene", "{f}", "-o", "out.json"), "parts"),
    ("specimen", ("thickness_mm",), 0, ("scene", "{f}", "-o", "out.json"), "thickness_mm"),
    ("specimen", ("cells", 0), 0, ("export", "dxf", "{f}", "-o", "out.dxf"), "cells.0"),
])
def test_bad_document_value(tmp_path, docs, kind, path, value, command, field):
    f = _edited(docs[kind], path, value, tmp_path / f"bad-{kind}.json")
    r = run_cli(*(a.format(f=f) for a in command), cwd=tmp_path)
    line = one_line_error(r, "bad-", field)
    assert "Traceback" not in line
    assert sorted(p.name for p in tmp_path.iterdir()) == [f.name], "no output may be written"


def test_documents_refuse_non_finite_in_memory_too():
    from pydantic import ValidationError

    from granular_cli.documents import DiscDoc

    with pytest.raises(ValidationError):
        DiscDoc(kind="L", x=float("nan"), y=0.0, radius=1.0)
    with pytest.raises(ValidationError):
        DiscDoc(kind="L", x=0.0, y=0.0, radius=0.0)


def test_valid_documents_round_trip(tmp_path, docs):
    """The documents the tool writes still load (nothing legitimate was NaN, inf or zero)."""
    from granular_cli.documents import load_document

    for kind, doc in docs.items():
        p = tmp_path / f"{kind}.json"
        p.write_text(json.dumps(doc))
        assert load_document(p).kind == kind


# --- 3. folders, binary files and bad addresses ---------------------------------------


def test_window_simulated_directory(tmp_path):
    (tmp_path / "folder").mkdir()
    one_line_error(run_cli("window", "P8p-P7p", "--simulated", "folder", cwd=tmp_path), "'folder'", "directory")


def test_window_simulated_binary(tmp_path):
    (tmp_path / "bin.csv").write_bytes(bytes(range(128, 256)) * 3)
    one_line_error(run_cli("window", "P8p-P7p", "--simulated", "bin.csv", cwd=tmp_path), "'bin.csv'", "UTF-8")


def test_sweep_into_binary_results_file(tmp_path):
    data = bytes(range(128, 256)) * 3
    (tmp_path / "bin.csv").write_bytes(data)
    one_line_error(run_cli(*SWEEP, "-o", "bin.csv", cwd=tmp_path), "'bin.csv'", "not a granular sweep results file")
    assert (tmp_path / "bin.csv").read_bytes() == data
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bin.csv"]


def test_sweep_decks_only_into_a_file(tmp_path):
    (tmp_path / "afile").write_text("x\n")
    one_line_error(run_cli(*SWEEP, "--decks-only", "-o", "afile", cwd=tmp_path), "'afile'", "folder")
    assert (tmp_path / "afile").read_text() == "x\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


@pytest.mark.parametrize("address", ["bogus", "tcp://bogus", "foo://h:1", "h:0", "tcp://h:abc"])
def test_sweep_bad_scheduler(tmp_path, address):
    r = run_cli(*SWEEP, "--scheduler", address, "-o", "s.csv", cwd=tmp_path)
    one_line_error(r, f"--scheduler {address!r}", "HOST:PORT")
    assert list(tmp_path.iterdir()) == []


def test_check_scheduler_accepts_addresses():
    from granular_cli.sweep.runner import check_scheduler

    for a in ("tcp://127.0.0.1:8786", "localhost:8786", "tls://node-1.cluster:9000", "tcp://[::1]:8786"):
        assert check_scheduler(a) == a


def test_results_file_errors_are_granular(tmp_path):
    from granular_cli.sweep import ResultsFile

    (tmp_path / "d").mkdir()
    with pytest.raises(GranularError, match="directory"):
        ResultsFile(tmp_path / "d")


@pytest.mark.parametrize("args, needle", [(("design", "--soft", "nosuch"), "unknown material 'nosuch'"),
                                          (("design", "--hard", "nosuch"), "unknown material 'nosuch'"),
                                          (("design", "--strain", "-0.99"), "[-0.6, 0)"),
                                          (("sweep", "P8p-P7p", "--chi", "0.4", "--strain", "0.5"), "--strain = 0.5"),
                                          (("sweep", "P8p-P7p", "--chi", "0.4", "--strain", "0"), "--strain = 0")])
def test_design_and_sweep_refuse_what_later_steps_would(tmp_path, args, needle):
    """An unknown material or a strain the decks and scenes refuse is refused by ``design`` (it was
    written and refused later), and a sweep's bad strain before any case runs (each case used to
    fail on its own, exit 0): one line, exit 2, no file."""
    out = tmp_path / ("s.csv" if args[0] == "sweep" else "d.json")
    one_line_error(run_cli(*args, "-o", out), needle)
    assert not out.exists()
