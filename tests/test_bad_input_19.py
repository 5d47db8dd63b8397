"""Hand-edited documents with absurd or unphysical numbers are refused on load, in one line,
before any work (nineteenth session's review: they reached the solver, the mesher or the STL
writer and ended in a traceback, a numpy warning or a silent σ = 0)."""

import json
from pathlib import Path

import pytest

from tests.conftest import run_cli


@pytest.fixture(scope="module")
def docs(tmp_path_factory):
    d = tmp_path_factory.mktemp("docs19")
    env = {"GRANULAR_DB": str(d / "db.sqlite")}
    for args in (("design", "-o", "design.json"), ("specimen", "design.json", "--cells", "2x2", "-o", "specimen.json"),
                 ("scene", "specimen.json", "--mu", "0.1", "--strain", "-0.02", "-o", "scene.json"),
                 ("scene", "design.json", "--strain", "-0.02", "-o", "cell.json")):
        r = run_cli(*args, cwd=d, env=env)
        assert r.returncode == 0, r.stderr
    return d


def _edit(src: Path, out: Path, change) -> Path:
    doc = json.loads(src.read_text())
    change(doc)
    out.write_text(json.dumps(doc))
    return out


def _one_line(r, *needles):
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and "Traceback" not in r.stderr, r.stderr
    for n in needles:
        assert n in lines[0], (n, lines[0])


SCENE_EDITS = [
    ("scene.json", lambda d: d["discs"][0].update(x=1e300), "discs.0.x"),                 # was LinAlgError
    ("scene.json", lambda d: d.update(perturbation_mm=1e300), "perturbation_mm"),         # was FloatingPointError
    ("scene.json", lambda d: d["discs"][0].update(radius=1e300), "discs.0.radius"),       # was numpy warnings, rc 0
    ("scene.json", lambda d: d["discs"][0].update(x=200.0), "outside the cavity"),        # a disc beside the fixture
    ("scene.json", lambda d: d.update(mu_particle=5.0), "mu_particle"),                   # the CLI allows 0 … 1
    ("cell.json", lambda d: d.update(mu_wall=5.0), "mu_wall"),
    ("scene.json", lambda d: d["hard_material"].update(nu=0.7), "nu = 0.7 is outside"),    # rigid discs: never read
    ("cell.json", lambda d: d["soft_material"].update(D1_per_MPa=1e300), "initial K0"),  # ν0 = −1, σ = 0
    ("scene.json", lambda d: d.update(imperfections=[{"kind": "position", "scatter": 50.0, "seed": 0}]),
     "position scatter"),
]


@pytest.mark.parametrize("src, change, needle", SCENE_EDITS, ids=[e[2] for e in SCENE_EDITS])
def test_simulate_refuses_a_hand_edited_scene_in_one_line(docs, tmp_path, src, change, needle):
    bad = _edit(docs / src, tmp_path / "bad.json", change)
    frames = tmp_path / "frames"
    r = run_cli("simulate", bad, "--frames", frames)
    _one_line(r, "bad.json", needle)
    assert not frames.exists()


@pytest.mark.parametrize("change, needle", [
    (lambda d: d["parts"][0].update(radius=1e6), "parts.0.radius"),          # was a gmsh exception, rc 1
    (lambda d: d["parts"][0].update(centre=[1e300, 0.0]), "parts.0.centre"),
    (lambda d: d["parts"][0].update(centre=[500.0, 10.0]), "outside the cavity"),
])
def test_deck_and_export_refuse_a_hand_edited_specimen_in_one_line(docs, tmp_path, change, needle):
    bad = _edit(docs / "specimen.json", tmp_path / "bad.json", change)
    for args in (("deck", "abaqus", bad, "--model", "full", "--mesh", "2.5", "-o", tmp_path / "full.inp"),
                 ("export", "stl", bad, "-o", tmp_path / "print")):
        _one_line(run_cli(*args), "bad.json", needle)
    assert [p.name for p in tmp_path.iterdir() if p.name not in ("bad.json", "db.sqlite")] == []


def test_export_dxf_refuses_a_wall_whose_drawing_has_no_end(docs, tmp_path):
    """--wall 1e9: bolt holes every 60 mm round the plate hung the export; now one line."""
    r = run_cli("export", "dxf", docs / "specimen.json", "-o", tmp_path / "fixture", "--wall", "1e9")
    _one_line(r, "--wall = 1e+09 mm", "up to 1000")
    assert not (tmp_path / "fixture").exists()


def test_a_reading_command_refuses_an_empty_database_file_and_leaves_it(docs, tmp_path):
    """--db names an existing database; a 0-byte file is not one, and was rewritten into one."""
    empty = tmp_path / "empty.sqlite"
    empty.write_bytes(b"")
    r = run_cli("scene", docs / "design.json", "--db", empty, "-o", tmp_path / "s.json")
    _one_line(r, "empty.sqlite", "empty file")
    assert empty.read_bytes() == b"" and not (tmp_path / "s.json").exists()


def test_deck_full_refuses_the_unit_cells_cells_option(docs, tmp_path):
    """--cells was silently ignored by --model full (while --jitter on a unit cell is refused)."""
    r = run_cli("deck", "abaqus", docs / "specimen.json", "--model", "full", "--cells", "3x3", "-o", tmp_path / "f.inp")
    _one_line(r, "--cells 3x3", "unit-cell model")
    assert not (tmp_path / "f.inp").exists()
