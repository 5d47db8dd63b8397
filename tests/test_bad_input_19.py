"""Hand-edited documents with absurd or unphysical numbers are refused on load, in one line,
before any work (nineteenth session's review: they reached the solver, the mesher or the STL
writer and ended in a traceback, a numpy warning or a silent σ = 0)."""

import json
from pathlib import Path

import pytest

from tests.conftest import edited_document, made_documents, one_line_error, run_cli


@pytest.fixture(scope="module")
def docs(tmp_path_factory):
    return made_documents(
        tmp_path_factory.mktemp("docs19"),
        ("design", "-o", "design.json"),
        ("specimen", "design.json", "--cells", "2x2", "-o", "specimen.json"),
        ("scene", "specimen.json", "--mu", "0.1", "--strain", "-0.02", "-o", "scene.json"),
        ("scene", "design.json", "--strain", "-0.02", "-o", "cell.json"),
    )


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
    bad = edited_document(docs / src, tmp_path / "bad.json", change)
    frames = tmp_path / "frames"
    r = run_cli("simulate", bad, "--frames", frames)
    one_line_error(r, "bad.json", needle)
    assert not frames.exists()


@pytest.mark.parametrize("change, needle", [
    (lambda d: d["parts"][0].update(radius=1e6), "parts.0.radius"),          # was a gmsh exception, rc 1
    (lambda d: d["parts"][0].update(centre=[1e300, 0.0]), "parts.0.centre"),
    (lambda d: d["parts"][0].update(centre=[500.0, 10.0]), "outside the cavity"),
])
def test_deck_and_export_refuse_a_hand_edited_specimen_in_one_line(docs, tmp_path, change, needle):
    bad = edited_document(docs / "specimen.json", tmp_path / "bad.json", change)
    for args in (("deck", "abaqus", bad, "--model", "full", "--mesh", "2.5", "-o", tmp_path / "full.inp"),
                 ("export", "stl", bad, "-o", tmp_path / "print")):
        one_line_error(run_cli(*args), "bad.json", needle)
    assert [p.name for p in tmp_path.iterdir() if p.name not in ("bad.json", "db.sqlite")] == []


def test_export_dxf_refuses_a_wall_whose_drawing_has_no_end(docs, tmp_path):
    """--wall 1e9: bolt holes every 60 mm round the plate hung the export; now one line."""
    r = run_cli("export", "dxf", docs / "specimen.json", "-o", tmp_path / "fixture", "--wall", "1e9")
    one_line_error(r, "--wall = 1e+09 mm", "up to 1000")
    assert not (tmp_path / "fixture").exists()


def test_a_reading_command_refuses_an_empty_database_file_and_leaves_it(docs, tmp_path):
    """--db names an existing database; a 0-byte file is not one, and was rewritten into one."""
    empty = tmp_path / "empty.sqlite"
    empty.write_bytes(b"")
    r = run_cli("scene", docs / "design.json", "--db", empty, "-o", tmp_path / "s.json")
    one_line_error(r, "empty.sqlite", "empty file")
    assert empty.read_bytes() == b"" and not (tmp_path / "s.json").exists()


def test_deck_full_refuses_the_unit_cells_cells_option(docs, tmp_path):
    """--cells was silently ignored by --model full (while --jitter on a unit cell is refused)."""
    r = run_cli("deck", "abaqus", docs / "specimen.json", "--model", "full", "--cells", "3x3", "-o", tmp_path / "f.inp")
    one_line_error(r, "--cells 3x3", "unit-cell model")
    assert not (tmp_path / "f.inp").exists()


@pytest.fixture(scope="module")
def deck(docs):
    r = run_cli("deck", "abaqus", docs / "design.json", "--dialect", "calculix", "--mesh", "1.2", "--strain", "-0.03",
                "-o", docs / "cell.inp")
    assert r.returncode == 0, r.stderr
    return docs / "cell.inp"


def _with_meta(deck: Path, out: Path, **changes) -> Path:
    from granular_cli.decks.deck import META_PREFIX, read_meta

    meta = {**read_meta(deck), **changes}
    lines = [ln for ln in deck.read_text().splitlines() if not ln.startswith(META_PREFIX)]
    out.write_text("\n".join([lines[0], META_PREFIX + json.dumps(meta), *lines[1:]]) + "\n")
    return out


@pytest.mark.parametrize("field, value", [
    ("thickness_mm", 0.0),      # σ = −inf, and with --json a traceback
    ("thickness_mm", -1.0),
    ("strain", 5.0),            # results for a load never applied
    ("theta_deg", 1e300),
    ("periods", []),            # ZeroDivisionError after the run
    ("dep_sets", {}),           # StopIteration after the run
    ("A1", [0.0, 0.0]),
])
def test_verify_refuses_a_deck_with_edited_meta_before_ccx_runs(deck, tmp_path, field, value):
    bad = _with_meta(deck, tmp_path / "bad.inp", **{field: value})
    r = run_cli("verify", bad, "--json")
    one_line_error(r, "bad.inp", "granular-meta", "valid")
    assert sorted(p.name for p in tmp_path.iterdir() if p.name != "db.sqlite") == ["bad.inp"]


def test_verify_refuses_a_folder_where_its_results_go(deck, tmp_path):
    mine = tmp_path / "cell.frd"
    mine.mkdir()
    (mine / "keep.txt").write_text("mine")
    copy = tmp_path / "cell.inp"
    copy.write_text(deck.read_text())
    r = run_cli("verify", copy, "--force")
    one_line_error(r, "cell.frd", "is a folder")
    assert (mine / "keep.txt").read_text() == "mine" and not (tmp_path / "cell.dat").exists()


@pytest.mark.parametrize("args, needle", [
    (("refine", "{design}", "--sizes", "2.4,0.01"), "--sizes = 0.01 mm"),      # hung meshing
    (("refine", "{design}", "--cells", "1000x1000"), "--cells = 1000x1000"),    # hung
    (("refine", "{design}", "--cells", "99999999999999999999x1"), "--cells"),   # OverflowError
    (("refine", "{design}", "--strain", "nan"), "--strain = nan"),
    (("{deck}", "--threads", "1000000"), "--threads 1000000"),
])
def test_verify_refuses_sizes_counts_and_strains_out_of_range(docs, deck, args, needle):
    r = run_cli("verify", *(a.format(design=docs / "design.json", deck=deck) for a in args))
    one_line_error(r, needle, "valid")


def test_window_refuses_what_hung_it_or_left_half_of_it(tmp_path):
    r = run_cli("window", "P8p-P7p", "--samples", "100000")
    one_line_error(r, "--samples = 100000", "3 … 1000")
    plot = tmp_path / "same.png"
    r = run_cli("window", "P8p-P7p", "--plot", plot, "--density-plot", plot)
    one_line_error(r, "--plot and --density-plot", "same.png")
    assert not plot.exists()


def test_window_refuses_a_sweep_file_with_a_value_that_is_not_a_number(tmp_path):
    out = tmp_path / "r.csv"
    r = run_cli("sweep", "P8p-P7p", "--chi", "0.3,0.4", "--engine", "geometry", "--workers", "0", "-o", out)
    assert r.returncode == 0, r.stderr
    lines = out.read_text().splitlines()
    for bad in ("abc", "inf"):
        row = lines[1].split(",")
        row[3] = bad                                              # χ
        f = tmp_path / f"{bad}.csv"
        f.write_text("\n".join([lines[0], ",".join(row), *lines[2:]]) + "\n")
        one_line_error(run_cli("window", "P8p-P7p", "--simulated", f, "--json"), f"chi = '{bad}'", "finite number")


@pytest.mark.parametrize("field, value, needle", [
    ("pair", "P0->P10", "unknown pattern 'P0'"),
    ("initial", "P10", "unknown pattern 'P10'"),
    ("final", "P3'", "are not the pair"),
    ("group", "9:9", "group '9:9'"),
    ("small_radius_mm", 100.0, "is not χ·R"),
    ("theta_deg", 1e300, "theta_deg = 1e+300"),
])
def test_specimen_refuses_a_hand_edited_design_in_one_line(docs, tmp_path, field, value, needle):
    """They were taken on trust: a specimen was written from a design of pattern P10 or r = 100 mm."""
    bad = edited_document(docs / "design.json", tmp_path / "bad.json", lambda d: d.update({field: value}))
    r = run_cli("specimen", bad, "--cells", "2x2", "-o", tmp_path / "s.json")
    one_line_error(r, "bad.json", needle)
    assert not (tmp_path / "s.json").exists()


def test_specimen_refuses_a_min_piece_that_leaves_every_trimmed_piece_out(docs, tmp_path):
    r = run_cli("specimen", docs / "design.json", "--cells", "2x2", "--min-piece", "1e300", "-o", tmp_path / "s.json")
    one_line_error(r, "--min-piece = 1e+300 mm", "valid: 0 … 12 mm")
    assert not (tmp_path / "s.json").exists()


def test_a_specimen_with_a_part_twice_is_refused_on_load(docs, tmp_path):
    """export preview drew duplicated parts (185 000 of them hung it); the real file, whose dropped
    pieces are numbered on their own, loads."""
    assert run_cli("export", "preview", docs / "specimen.json", "-o", tmp_path / "ok").returncode == 0
    bad = edited_document(docs / "specimen.json", tmp_path / "bad.json", lambda d: d.update(parts=d["parts"] + d["parts"][:1]))
    one_line_error(run_cli("export", "preview", bad, "-o", tmp_path / "pv"), "part id 1 is used more than once")
    assert not (tmp_path / "pv").exists()
