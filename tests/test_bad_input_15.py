"""Bad input, fifth round: work without bound refused before any work starts — a sweep's unit
cell too large for any case to run, and ``granular make``'s mesh size refused as soon as the
specimen exists, not after the print sets and the fixture drawing have been built for nothing.
"""

from __future__ import annotations

import json

import pytest

from granular_cli.errors import InputError
from tests.conftest import one_line_error, run_cli


def test_sweep_refuses_a_unit_cell_too_large_before_any_case(tmp_path):
    out = tmp_path / "sweep.csv"
    r = run_cli("sweep", "P8p-P7p", "--chi", "0.4", "--cells", "1000x1000", "--workers", "0", "-o", out,
                env={"GRANULAR_DB": str(tmp_path / "db.sqlite")})
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "--cells = 1000x1000" in lines[0] and "limit of 100,000" in lines[0], r.stderr
    assert "Traceback" not in r.stderr
    assert not out.exists()


def test_sweep_cases_take_the_largest_valid_cell():
    """The limit is M1·M2 ≤ MAX_PARTICLES // (discs per primitive cell): the largest cell it names
    is accepted, one more disc is not."""
    from granular_cli.fabrication.layout import MAX_PARTICLES
    from granular_cli.sweep import make_cases

    per_cell = 3                                       # P8': one L and two S discs per primitive cell
    largest = MAX_PARTICLES // per_cell
    assert len(make_cases("P8p-P7p", [0.4], strain=-0.3, engine="builtin", cells=(largest, 1))) == 1
    with pytest.raises(InputError, match=f"M1·M2 ≤ {largest:,}"):
        make_cases("P8p-P7p", [0.4], strain=-0.3, engine="builtin", cells=(largest + 1, 1))


def test_make_refuses_a_too_fine_mesh_before_the_print_sets(tmp_path, monkeypatch):
    """The decks' checks run in the specimen stage: the stages after it never start."""
    from granular_cli.bundle import MakeOptions, build_package

    monkeypatch.setenv("GRANULAR_DB", str(tmp_path / "db.sqlite"))      # the default database, created
    for mesh, needle in ((0.001, "limit of 500,000"), (3.0, "smallest particle radius 2.4 mm")):
        started = []
        with pytest.raises(InputError, match=needle):
            build_package(MakeOptions(mesh_mm=mesh, simulate=False),
                          tmp_path / "out", on_stage=lambda name, label: started.append(name))
        assert started == ["design", "plots", "specimen"]
        assert not (tmp_path / "out").exists()


# --- a usability review's findings (fifteenth session) ------------------------------------------

@pytest.fixture(scope="module")
def docs15(tmp_path_factory):
    d = tmp_path_factory.mktemp("docs15")
    env = {"GRANULAR_DB": str(d / "db.sqlite")}
    for args in (("design", "-o", "design.json"), ("specimen", "design.json", "--cells", "2x2", "-o", "specimen.json")):
        r = run_cli(*args, cwd=d, env=env)
        assert r.returncode == 0, r.stderr
    return d


@pytest.mark.parametrize("args, what", [
    (("design", "-o", "des.inp"), "a design document"),
    (("specimen", "{d}/design.json", "--cells", "2x2", "-o", "sp.stl"), "a specimen document"),
    (("scene", "{d}/design.json", "-o", "sc.png"), "a scene document"),
])
def test_documents_are_written_only_under_a_json_name(tmp_path, docs15, args, what):
    r = run_cli(*(a.format(d=docs15) for a in args), cwd=tmp_path)
    one_line_error(r, "--output", what, ".json")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("args, needles", [
    (("--mu-wall", "0.1"), ("--mu-wall = 0.1", "no walls")),
    (("--mu", "-0.1"), ("--mu = -0.1", "0 ≤ μ ≤ 1")),
    (("--mu", "5"), ("--mu = 5", "0 ≤ μ ≤ 1")),
    (("--friction-passes", "2"), ("--friction-passes = 2", "--mu > 0")),
])
def test_scene_options_are_checked_by_their_names(tmp_path, docs15, args, needles):
    r = run_cli("scene", docs15 / "design.json", *args, "-o", "scene.json", cwd=tmp_path)
    one_line_error(r, *needles)
    assert list(tmp_path.iterdir()) == []


def test_scene_prints_its_path_as_strains(tmp_path, docs15):
    r = run_cli("scene", docs15 / "design.json", "--unload", "-o", "scene.json", cwd=tmp_path)
    assert r.returncode == 0 and "ε → -0.2 → 0," in r.stdout, r.stdout


def test_deck_reports_on_stdout_and_names_the_model_of_a_specimen(tmp_path, docs15):
    r = run_cli("deck", "abaqus", docs15 / "specimen.json", "-o", "cell.inp", cwd=tmp_path)
    assert r.returncode == 0 and r.stderr.strip() == "", r.stderr
    assert r.stdout.startswith("wrote cell.inp") and "--model full" in r.stdout


def test_piped_tables_keep_their_names_and_numbers(tmp_path):
    r = run_cli("materials", "list", env={"GRANULAR_DB": str(tmp_path / "db.sqlite")})
    assert r.returncode == 0 and "VeroWhite" in r.stdout and "…" not in r.stdout, r.stdout


def test_sweep_refuses_an_unphysical_friction(tmp_path):
    r = run_cli("sweep", "P8p-P7p", "--chi", "0.4", "--mu", "3", "--workers", "0", "-o", tmp_path / "s.csv")
    one_line_error(r, "--mu = 3", "0 ≤ μ ≤ 1")
    assert not (tmp_path / "s.csv").exists()


@pytest.mark.parametrize("args, needles", [
    (("export", "dxf", "{d}/specimen.json", "-o", "fixture.dxf"), ("names a .dxf file", "'fixture'")),
    (("export", "stl", "{d}/specimen.json", "-o", "print", "--chord-error", "100"), ("--chord-error = 100", "12 facets")),
    (("export", "stl", "{d}/specimen.json", "-o", "print.stl"), ("names a .stl file", "'print'")),
    (("window", "P8p-P7p", "--order-plot", "op.png"), ("--order-plot", "--simulated")),
    (("window", "P8p-P7p", "--samples", "1"), ("--samples = 1", "3 … 1000")),
])
def test_options_that_would_do_nothing_or_nonsense_are_refused(tmp_path, docs15, args, needles):
    r = run_cli(*(a.format(d=docs15) for a in args), cwd=tmp_path)
    one_line_error(r, *needles)
    assert list(tmp_path.iterdir()) == []


def test_print_set_refuses_a_chord_error_coarser_than_a_cylinder():
    from granular_cli.fabrication import make_specimen
    from granular_cli.fabrication.stl import print_set
    from granular_cli.fabrication.tessellation import MIN_PRINT_SEGMENTS, max_chord_error
    from granular_cli.geometry.design import make_design

    spec = make_specimen(make_design(), (1, 1))
    top = max_chord_error(2.4)                                     # the paper's hard discs, r = 2.4 mm
    assert min(print_set(spec, top).segments.values()) >= MIN_PRINT_SEGMENTS   # the coarsest valid one
    with pytest.raises(InputError, match=r"fewer than 12 facets; valid: 0 < chord error <= 0.0817 mm"):
        print_set(spec, 1.01 * top)


@pytest.mark.parametrize("make, needle", [
    (lambda p: p.write_text('{"files": []}'), 'not a granular document (no "kind" name)'),
    (lambda p: p.write_text('{"kind": ["design"]}'), 'not a granular document (no "kind" name)'),
    (lambda p: p.write_text('{"kind": {}}'), 'not a granular document (no "kind" name)'),
    (lambda p: p.write_text('[1, 2]'), 'not a granular document (no "kind" name)'),
    (lambda p: p.write_bytes(b"solid\x00\xff\xfe binary STL"), "is not text (a binary file"),
    (lambda p: p.write_text("{bad"), "is not JSON (line 1"),
    (lambda p: p.mkdir(), "is a folder, not a granular JSON document"),
])
def test_a_wrong_file_is_named_for_what_it_is(tmp_path, make, needle):
    wrong = tmp_path / "given.json"
    make(wrong)
    r = run_cli("specimen", wrong, "--cells", "2x2", "-o", tmp_path / "out.json")
    one_line_error(r, needle)
    assert not (tmp_path / "out.json").exists()


def test_the_bolt_holes_message_names_every_way_out(tmp_path, docs15):
    r = run_cli("export", "dxf", docs15 / "specimen.json", "-o", "fixture", "--wall", "2", cwd=tmp_path)
    one_line_error(r, "--bolt-diameter", "--wall", "--no-bolts")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("args, needles", [
    (("verify", "refine", "{d}/design.json", "--sizes", "0.3,1.2"), ("coarse to fine", "1.2,0.3")),
    (("packings", "--group", "1:6", "--chi", "0.4"), ("group 1:6", "valid groups: 1:1, 1:2")),
    (("theta", "P8p-P7p", "--chi", "0.4", "-a", "-1"), ("--alternatives = -1",)),
])
def test_more_options_named_in_their_refusal(tmp_path, docs15, args, needles):
    r = run_cli(*(a.format(d=docs15) for a in args), cwd=tmp_path)
    one_line_error(r, *needles)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("args", [
    ("design", "-o", "d.json"),
    ("scene", "{d}/design.json", "-o", "s.json"),
    ("make", "--no-sim", "-o", "out"),
    ("sweep", "P8p-P7p", "--chi", "0.4", "--workers", "0", "-o", "s.csv"),
])
def test_a_named_database_must_exist_where_it_is_only_read(tmp_path, docs15, args):
    """--db names a database to read from: a missing one is refused (not created and seeded), as
    the materials commands that only read refuse it; the default database is still created."""
    missing = tmp_path / "lab.sqlite"
    r = run_cli(*(a.format(d=docs15) for a in args), "--db", missing, cwd=tmp_path)
    one_line_error(r, "does not exist", "lab.sqlite")
    assert list(tmp_path.iterdir()) == []


def test_design_and_scene_read_their_materials_from_the_named_database(tmp_path, docs15):
    db = tmp_path / "lab.sqlite"
    toml = tmp_path / "rubber.toml"
    toml.write_text('[[material]]\nname = "LabRubber"\nmodel = "mooney-rivlin"\nC10_MPa = 0.2\nC01_MPa = 0.2\n'
                    'D1_per_MPa = 0.05\nsource = "a lab measurement"\n')
    assert run_cli("materials", "add", toml, "--db", db).returncode == 0
    r = run_cli("design", "--soft", "LabRubber", "-o", tmp_path / "d.json", "--db", db)
    assert r.returncode == 0, r.stderr
    r = run_cli("scene", tmp_path / "d.json", "-o", tmp_path / "s.json", "--db", db, "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["soft_material"]["name"] == "LabRubber"
    r = run_cli("design", "--soft", "LabRubber", "-o", tmp_path / "d2.json",
                env={"GRANULAR_DB": str(tmp_path / "other.sqlite")})
    assert r.returncode == 2 and "LabRubber" in r.stderr           # not in the default database


def test_friction_passes_range_is_checked_before_the_friction(tmp_path, docs15):
    r = run_cli("scene", docs15 / "specimen.json", "--friction-passes", "-1", "-o", "s.json", cwd=tmp_path)
    one_line_error(r, "--friction-passes = -1 is outside 0–")


def test_a_geometry_sweep_takes_any_cell():
    """The geometry engine builds no unit cell: the cell limit is not its."""
    from granular_cli.sweep import make_cases

    assert len(make_cases("P8p-P7p", [0.4], strain=-0.3, engine="geometry", cells=(1000, 1000))) == 1


def test_the_no_load_warning_names_one_strain_once():
    from granular_cli.sim.simulate import _no_load_note

    one = _no_load_note([-0.01, -0.03, -0.05], [-0.01, 0.0, -0.02], 0.8)
    assert "at 1 of 3 increments, ε = -0.030:" in one
    two = _no_load_note([-0.01, -0.03, -0.05], [0.0, 0.0, -0.02], 0.8)
    assert "at 2 of 3 increments, ε = -0.010 … -0.030:" in two
    assert _no_load_note([-0.01], [-0.01], 0.8) is None
