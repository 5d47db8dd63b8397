"""Nothing the user stored is lost: ``make``/``export stl`` --force replace only their own earlier
output, frames replace only frames, ``verify`` never overwrites earlier results without --force,
and a failing run leaves no partial files.  Each refusal is one line on stderr, exit code 2.

Budget: ~25 s (two `make --no-sim --mesh 2` runs of ~4 s; the CalculiX ones ~1 s each).
"""

import hashlib
import json
import re
import shutil
import types

import pytest

from tests.conftest import run_cli

needs_ccx = pytest.mark.skipif(shutil.which("ccx") is None, reason="ccx (calculix-ccx) is not installed")


def one_error_line(r, *needles):
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert len(lines) == 1 and lines[0].startswith("error:"), r.stderr
    assert "Traceback" not in r.stderr
    for n in needles:
        assert n in lines[0], (n, lines[0])


def tree(folder):
    """{relative path: bytes} of every file, and the set of folders."""
    files = {p.relative_to(folder).as_posix(): p.read_bytes() for p in folder.rglob("*") if p.is_file()}
    dirs = {p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_dir()}
    return files, dirs


def hidden(folder):
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


@pytest.fixture
def work(tmp_path):
    """An empty folder of its own (tmp_path also holds the test's materials database)."""
    d = tmp_path / "w"
    d.mkdir()
    return d


# ---------------------------------------------------------------- make

MAKE = ("make", "--no-sim", "--mesh", "2")


@pytest.fixture(scope="module")
def package(tmp_path_factory):
    root = tmp_path_factory.mktemp("pkg")
    r = run_cli(*MAKE, "-o", root / "pkg")
    assert r.returncode == 0, r.stderr
    return root / "pkg"


def test_make_force_refuses_a_folder_with_the_users_files(tmp_path):
    u = tmp_path / "u"
    (u / "sub").mkdir(parents=True)
    (u / "thesis.tex").write_text("x")
    (u / "sub" / "data.csv").write_text("1,2\n")
    before = tree(u)
    r = run_cli(*MAKE, "-o", u, "--force")
    one_error_line(r, f"{str(u)!r}", "thesis.tex")
    assert tree(u) == before and hidden(tmp_path) == []


def test_make_force_replaces_an_earlier_package(tmp_path, package):
    out = tmp_path / "pkg"
    shutil.copytree(package, out)
    (out / "plots" / "theta.png").write_bytes(b"")          # a stale file would survive a merge...
    doc = json.loads((out / "manifest.json").read_text())  # ...so list it as the earlier run's, unchanged
    for f in doc["files"]:
        if f["file"] == "plots/theta.png":
            f["sha256"], f["bytes"] = hashlib.sha256(b"").hexdigest(), 0
    doc["files"].append({"file": "old/stale.txt", "what": "x", "sha256": hashlib.sha256(b"s").hexdigest(), "bytes": 1})
    (out / "old").mkdir()
    (out / "old" / "stale.txt").write_bytes(b"s")
    (out / "manifest.json").write_text(json.dumps(doc))
    r = run_cli(*MAKE, "-o", out, "--force")
    assert r.returncode == 0, r.stderr
    files, _ = tree(out)
    listed = {f["file"] for f in json.loads(files["manifest.json"])["files"]} | {"manifest.json"}
    assert set(files) == listed and "old/stale.txt" not in files and len(files["plots/theta.png"]) > 1000
    assert hidden(tmp_path) == []


@pytest.mark.parametrize("change", ["added", "edited", "ccx results"])
def test_make_force_refuses_an_earlier_package_the_user_added_to(tmp_path, package, change):
    out = tmp_path / "pkg"
    shutil.copytree(package, out)
    if change == "added":
        (out / "notes.md").write_text("mine")
        needle = "notes.md"
    elif change == "edited":
        with open(out / "report.md", "a") as fh:
            fh.write("my edit\n")
        needle = "report.md"
    else:
        (out / "decks" / "unit_cell_ccx.frd").write_text("a long run")
        needle = "decks/unit_cell_ccx.frd"
    before = tree(out)
    one_error_line(run_cli(*MAKE, "-o", out, "--force"), needle)
    assert tree(out) == before and hidden(tmp_path) == []


@pytest.mark.parametrize("target", [".", ".."])
def test_make_into_the_current_folder_is_refused_without_debris(tmp_path, target):
    here = tmp_path / "work"
    here.mkdir()
    (here / "keep.txt").write_text("k")
    one_error_line(run_cli(*MAKE, "-o", target, "--force", cwd=here), "current folder")
    assert (here / "keep.txt").read_text() == "k" and hidden(here) == [] and hidden(tmp_path) == []


# ---------------------------------------------------------------- export stl


@pytest.fixture(scope="module")
def specimen(tmp_path_factory):
    root = tmp_path_factory.mktemp("spec")
    assert run_cli("design", "-o", root / "design.json").returncode == 0
    r = run_cli("specimen", root / "design.json", "--cells", "5x3", "-o", root / "specimen.json")
    assert r.returncode == 0, r.stderr
    return root / "specimen.json"


def test_export_stl_force_leaves_no_stale_plate(tmp_path, specimen):
    st = tmp_path / "st"
    assert run_cli("export", "stl", specimen, "-o", st, "--spacing", "1e9").returncode == 0
    assert (st / "DM60" / "plate_20.stl").exists()
    r = run_cli("export", "stl", specimen, "-o", st, "--force")
    assert r.returncode == 0, r.stderr
    files, _ = tree(st)
    assert set(files) == set(json.loads(files["manifest.json"])["files"])
    assert "DM60/plate_20.stl" not in files and hidden(tmp_path) == []


def test_export_stl_force_refuses_foreign_files(tmp_path, specimen):
    st = tmp_path / "st"
    assert run_cli("export", "stl", specimen, "-o", st).returncode == 0
    (st / "DM60" / "my_fixed_part.stl").write_bytes(b"solid mine")
    before = tree(st)
    one_error_line(run_cli("export", "stl", specimen, "-o", st, "--force"), "DM60/my_fixed_part.stl")
    assert tree(st) == before and hidden(tmp_path) == []


def test_export_stl_still_writes_beside_other_files_without_force(tmp_path, specimen):
    fab = tmp_path / "fab"
    fab.mkdir()
    (fab / "fixture.dxf").write_text("mine")
    assert run_cli("export", "stl", specimen, "-o", fab).returncode == 0
    assert (fab / "fixture.dxf").read_text() == "mine" and (fab / "manifest.json").is_file()
    assert hidden(fab) == []


def test_failing_export_leaves_nothing(tmp_path, specimen):
    doc = json.loads(specimen.read_text())
    seg = next(p for p in doc["parts"] if p["shape"] == "segment")   # written after the full and half STLs
    seg["outline"][0][0] = float("nan")
    bad = tmp_path / "nan.json"
    bad.write_text(json.dumps(doc))
    r = run_cli("export", "stl", bad, "-o", tmp_path / "out")
    one_error_line(r)
    assert not (tmp_path / "out").exists() and hidden(tmp_path) == []


# ---------------------------------------------------------------- frames


def fake_run(n):
    return types.SimpleNamespace(frames=[None] * n)


@pytest.fixture
def fake_snapshot(monkeypatch):
    from granular_cli.sim import snapshots

    monkeypatch.setattr(snapshots, "snapshot", lambda result, i, fmt="png", images=1: f"{fmt} {i}".encode())
    return snapshots


def test_frames_force_replaces_old_frames_of_either_format(tmp_path, fake_snapshot):
    fr = tmp_path / "fr"
    fake_snapshot.write_frames(fake_run(5), fr, "png")
    with pytest.raises(Exception, match="--force"):
        fake_snapshot.write_frames(fake_run(3), fr, "svg")
    written = fake_snapshot.write_frames(fake_run(3), fr, "svg", force=True)
    assert sorted(p.name for p in fr.iterdir()) == ["frame_000.svg", "frame_001.svg", "frame_002.svg"]
    assert [p.name for p in written] == ["frame_000.svg", "frame_001.svg", "frame_002.svg"]
    assert (fr / "frame_002.svg").read_bytes() == b"svg 2"


def test_frames_force_refuses_foreign_files(tmp_path, fake_snapshot):
    from granular_cli.errors import GranularError

    fr = tmp_path / "fr"
    fake_snapshot.write_frames(fake_run(2), fr, "png")
    (fr / "notes.txt").write_text("mine")
    before = tree(fr)
    with pytest.raises(GranularError, match="notes.txt") as e:
        fake_snapshot.write_frames(fake_run(2), fr, "png", force=True)
    assert e.value.exit_code == 2 and tree(fr) == before


def test_failing_frames_leave_the_old_ones(tmp_path, fake_snapshot, monkeypatch):
    fr = tmp_path / "fr"
    fake_snapshot.write_frames(fake_run(3), fr, "png")
    before = tree(fr)

    def broken(result, i, fmt="png", images=1):
        if i == 1:
            raise RuntimeError("drawing failed")
        return b"new"

    monkeypatch.setattr(fake_snapshot, "snapshot", broken)
    with pytest.raises(RuntimeError):
        fake_snapshot.write_frames(fake_run(3), fr, "svg", force=True)
    assert tree(fr) == before and hidden(fr) == []
    with pytest.raises(RuntimeError):
        fake_snapshot.write_frames(fake_run(3), tmp_path / "new", "svg")
    assert not (tmp_path / "new").exists() and hidden(tmp_path) == []


# ---------------------------------------------------------------- verify


def test_verify_a_folder_is_one_line(tmp_path):
    (tmp_path / "somedir.inp").mkdir()
    one_error_line(run_cli("verify", tmp_path / "somedir.inp"), "somedir.inp", "folder")


@pytest.fixture
def cell_deck(work):
    from granular_cli.decks import homogeneous_cell_deck
    from granular_cli.materials import get_material

    deck = work / "h.inp"
    deck.write_text(homogeneous_cell_deck(get_material("DM60"), [[1.0, 0.0], [0.0, 0.9]]).text)
    return deck


def test_verify_cut_short_deck_is_refused_before_ccx(work, cell_deck):
    t = work / "t.inp"
    data = cell_deck.read_bytes()
    t.write_bytes(data[:len(data) * 2 // 3])
    one_error_line(run_cli("verify", t), "t.inp", "incomplete")
    assert sorted(p.name for p in work.iterdir()) == ["h.inp", "t.inp"]


@pytest.mark.parametrize("ext", [".dat", ".log", ".12d"])
def test_verify_refuses_earlier_results_without_force(work, cell_deck, ext):
    mine = cell_deck.with_suffix(ext)
    mine.write_text("an earlier, expensive run")
    one_error_line(run_cli("verify", cell_deck), mine.name, "--force")
    assert mine.read_text() == "an earlier, expensive run"
    assert sorted(p.name for p in work.iterdir()) == sorted(["h.inp", mine.name])


@pytest.mark.calculix
@needs_ccx
def test_verify_results_land_beside_the_deck_and_force_replaces_them(work, cell_deck):
    assert run_cli("verify", cell_deck, "--json").returncode == 0
    dat = cell_deck.with_suffix(".dat")
    first = dat.read_bytes()
    dat.write_text("stale")
    r = run_cli("verify", cell_deck, "--json")
    one_error_line(r, "h.dat", "--force")
    assert dat.read_text() == "stale"
    r = run_cli("verify", cell_deck, "--json", "--force")
    assert r.returncode == 0, r.stderr
    assert dat.read_bytes() == first and json.loads(r.stdout)["converged"]
    names = sorted(p.name for p in work.iterdir())
    assert names == sorted(f"h{e}" for e in (".inp", ".dat", ".frd", ".log", ".sta", ".cvg", ".12d"))


@pytest.mark.calculix
@needs_ccx
def test_verify_a_deck_ccx_rejects_keeps_only_its_log(work, cell_deck):
    bad = work / "bad.inp"
    text, n = re.subn(r"\*ELEMENT, TYPE=\w+", "*ELEMENT, TYPE=ZZZ9", cell_deck.read_text(), count=1)
    assert n == 1
    bad.write_text(text)
    r = run_cli("verify", bad)
    one_error_line(r, "bad.inp", "ZZZ9")
    assert sorted(p.name for p in work.iterdir()) == ["bad.inp", "bad.log", "h.inp"]
