"""Bad input, fourth round: file modes, a read-only materials command on a missing database,
a hard material softer than the soft one, absurd sizes, work without bound, and messages that
name the option and what is valid (one line on stderr, exit 2, nothing written).
"""

from __future__ import annotations

import json
import os
import stat
import time
from contextlib import contextmanager
from pathlib import Path

import pytest

from tests.conftest import one_line_error, run_cli


def _mode(path: Path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


@contextmanager
def _umask(mask: int):
    """This process's umask (inherited by the subprocesses it starts) set to ``mask`` for a while."""
    old = os.umask(mask)
    try:
        yield
    finally:
        os.umask(old)


@pytest.fixture(scope="module")
def docs(tmp_path_factory):
    """A design and a 2x2 specimen of it, written by the real commands."""
    d = tmp_path_factory.mktemp("docs14")
    env = {"GRANULAR_DB": str(d / "db.sqlite")}       # module scope: before the per-test private database
    for args in (("design", "-o", "design.json"), ("specimen", "design.json", "--cells", "2x2", "-o", "specimen.json")):
        r = run_cli(*args, cwd=d, env=env)
        assert r.returncode == 0, r.stderr
    return {"dir": d, "design": d / "design.json", "specimen": d / "specimen.json"}


@pytest.fixture
def work(tmp_path):
    """An empty folder for a test's outputs (``tmp_path`` also holds the private materials database)."""
    out = tmp_path / "work"
    out.mkdir()
    return out


def _edited(src: Path, out: Path, **fields) -> Path:
    doc = json.loads(src.read_text())
    doc.update(fields)
    out.write_text(json.dumps(doc))
    return out


# --- 1. file modes -------------------------------------------------------------------


@pytest.mark.parametrize("mask", [0o022, 0o027, 0o002], ids=oct)
def test_new_file_gets_the_umask_mode(work, mask):
    """write_bytes used mkstemp's 0600: a new file now has 0o666 less the umask, as open() gives."""
    from granular_cli.files import write_text

    with _umask(mask):
        write_text(work / "new.json", "{}")
    assert _mode(work / "new.json") == 0o666 & ~mask


@pytest.mark.parametrize("mode", [0o640, 0o664, 0o600], ids=oct)
def test_forced_replace_keeps_the_mode(work, mode):
    from granular_cli.files import write_text

    target = work / "old.json"
    target.write_text("old")
    os.chmod(target, mode)
    with _umask(0o022):
        write_text(target, "new", force=True)
    assert target.read_text() == "new" and _mode(target) == mode


def test_cli_outputs_get_the_umask_modes(work):
    """A design file, the decks of a --decks-only sweep and a staged export folder: files
    0o666 & ~umask, folders 0o777 & ~umask (mkstemp / mkdtemp make 0600 / 0700)."""
    with _umask(0o022):
        assert run_cli("design", "-o", "d.json", cwd=work).returncode == 0
        r = run_cli("sweep", "P8p-P7p", "--chi", "0.4", "--decks-only", "--mesh", "2", "-o", "decks", cwd=work)
        assert r.returncode == 0, r.stderr
        assert run_cli("specimen", "d.json", "--cells", "2x2", "-o", "s.json", cwd=work).returncode == 0
        assert run_cli("export", "dxf", "s.json", "-o", "fixture", cwd=work).returncode == 0
    files = [work / "d.json", work / "s.json", *(p for p in (work / "decks").rglob("*") if p.is_file()),
             work / "fixture" / "fixture.dxf"]
    assert len(files) > 4
    assert {p.name: _mode(p) for p in files} == {p.name: 0o644 for p in files}
    for folder in (work / "decks", work / "fixture"):
        assert _mode(folder) == 0o755, folder


# --- 2. read-only materials commands never create a database ---------------------------------


@pytest.mark.parametrize("args", [("list",), ("show", "DM60"), ("export",), ("remove", "nosuch")])
def test_materials_read_commands_refuse_a_missing_db(work, args):
    r = run_cli("materials", *args, "--db", "nodir/x.db", cwd=work)
    one_line_error(r, "'nodir/x.db'", "does not exist")
    assert list(work.iterdir()) == [], "neither the folder nor the database may be created"


def test_materials_default_and_add_still_create_the_db(work):
    """The default database ($GRANULAR_DB here) is created on first use, and add creates a --db file."""
    db = work / "first-use.sqlite"
    r = run_cli("materials", "list", "--json", env={"GRANULAR_DB": str(db)})
    assert r.returncode == 0, r.stderr
    assert {m["name"] for m in json.loads(r.stdout)["materials"]} == {"DM60", "VeroWhite"} and db.exists()
    toml = work / "rubber.toml"
    toml.write_text('name = "Rubber Y"\nmodel = "neo-hookean"\nC10_MPa = 0.3\nD1_per_MPa = 0.05\nsource = "test"\n')
    other = work / "new" / "other.sqlite"
    assert run_cli("materials", "add", toml, "--db", other).returncode == 0
    r = run_cli("materials", "show", "rubber y", "--db", other, "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["name"] == "Rubber Y"


# --- 3. the hard material must be the stiffer one -----------------------------------------------


@pytest.mark.parametrize("soft, hard, needles", [
    ("VeroWhite", "DM60", ("hard material 'DM60' (E0 = 2.485 MPa)", "soft material 'VeroWhite' (E0 = 2000 MPa)")),
    ("DM60", "dm60", ("hard material 'DM60' (E0 = 2.485 MPa)", "soft material 'DM60' (E0 = 2.485 MPa)")),
    ("verowhite", "VeroWhite", ("hard material 'VeroWhite' (E0 = 2000 MPa)", "soft material 'VeroWhite'")),
])
def test_design_refuses_a_hard_material_not_stiffer(work, soft, hard, needles):
    r = run_cli("design", "--soft", soft, "--hard", hard, "-o", "d.json", cwd=work)
    one_line_error(r, *needles, "not stiffer")
    assert list(work.iterdir()) == []


@pytest.mark.parametrize("kind", ["design", "specimen"])
def test_scene_refuses_swapped_materials_in_a_document(work, docs, kind):
    """A hand-edited document with the materials swapped is refused by scene (the same check)."""
    doc = json.loads(docs[kind].read_text())
    doc["soft_material"], doc["hard_material"] = "VeroWhite", "DM60"
    if kind == "specimen":
        doc["design"].update(soft_material="VeroWhite", hard_material="DM60")
        for part in doc["parts"] + doc["dropped"]:       # swapped throughout (a part of another
            part["material"] = {"DM60": "VeroWhite", "VeroWhite": "DM60"}[part["material"]]   # material: refused on load)
    (work / "swapped.json").write_text(json.dumps(doc))
    r = run_cli("scene", "swapped.json", "-o", "scene.json", cwd=work)
    one_line_error(r, "hard material 'DM60'", "soft material 'VeroWhite'", "not stiffer")
    assert sorted(p.name for p in work.iterdir()) == ["swapped.json"]


def test_check_soft_hard_in_the_library():
    from granular_cli.errors import MaterialError
    from granular_cli.materials import LinearElastic, check_soft_hard, shipped_material

    dm60, vero = shipped_material("DM60"), shipped_material("VeroWhite")
    assert check_soft_hard(dm60, vero) == (dm60, vero)
    just_stiffer = LinearElastic(name="x", E_MPa=dm60.E0_MPa * 1.001, nu=0.3)
    assert check_soft_hard(dm60, just_stiffer)[1] is just_stiffer
    for soft, hard in ((vero, dm60), (dm60, dm60), (dm60, LinearElastic(name="y", E_MPa=dm60.E0_MPa, nu=0.3))):
        with pytest.raises(MaterialError, match="not stiffer"):
            check_soft_hard(soft, hard)


def test_deck_refuses_swapped_materials(docs):
    from granular_cli.decks import unit_cell_deck
    from granular_cli.documents import load_document
    from granular_cli.errors import MaterialError
    from granular_cli.materials import shipped_material

    design = load_document(docs["design"])
    with pytest.raises(MaterialError, match="not stiffer"):
        unit_cell_deck(design, mesh_mm=2.0, soft=shipped_material("VeroWhite"), hard=shipped_material("DM60"))


# --- 4. sizes ------------------------------------------------------------------------------


@pytest.mark.parametrize("args, needle", [(("--radius", "1e-300"), "R = 1e-300 mm"), (("--radius", "2000"), "R = 2000 mm"),
                                          (("--thickness", "0.01"), "T = 0.01 mm"),
                                          (("-R", "1e300"), "R = 1e+300 mm")])
def test_design_refuses_absurd_sizes(work, args, needle):
    r = run_cli("design", *args, "-o", "d.json", cwd=work)
    one_line_error(r, needle, "0.1–1000 mm")
    assert list(work.iterdir()) == []


@pytest.mark.parametrize("args", [("--radius", "0.1"), ("--radius", "1000"), ("--thickness", "0.1")])
def test_design_takes_the_ends_of_the_size_range(work, args):
    r = run_cli("design", *args, "-o", "d.json", cwd=work)
    assert r.returncode == 0, r.stderr


def test_size_option_help_states_the_range():
    for command in ("design", "make"):
        r = run_cli(command, "--help", env={"COLUMNS": "200"})
        assert r.stdout.count("(0.1–1000)") == 2, r.stdout


@pytest.mark.parametrize("field, value", [("radius_mm", 1e-300), ("radius_mm", 5000.0), ("thickness_mm", 1e-5)])
def test_hand_edited_design_with_absurd_size_is_refused_on_load(work, docs, field, value):
    f = _edited(docs["design"], work / "bad-design.json", **{field: value})
    r = run_cli("specimen", f, "--cells", "2x2", "-o", "out.json", cwd=work)
    one_line_error(r, "bad-design.json", field)
    assert sorted(p.name for p in work.iterdir()) == ["bad-design.json"]


def test_design_model_refuses_absurd_sizes_in_memory(docs):
    from pydantic import ValidationError

    from granular_cli.documents import Design

    doc = json.loads(docs["design"].read_text())
    Design.model_validate(doc)
    for field, value in (("radius_mm", 1e-300), ("thickness_mm", 1e4)):
        with pytest.raises(ValidationError, match=field):
            Design.model_validate({**doc, field: value})


# --- 5. work without bound -------------------------------------------------------------------


@pytest.mark.parametrize("args, needles", [
    (("deck", "abaqus", "{design}", "--cells", "1000x1000", "-o", "out.inp"), ("unit cell 1000x1000", "e+08 elements")),
    (("deck", "gmsh", "{design}", "--cells", "300x300", "-o", "out.geo"), ("unit cell 300x300", "elements")),
])
def test_deck_refuses_too_many_elements(work, docs, args, needles):
    t = time.perf_counter()
    r = run_cli(*(a.format(**docs) for a in args), cwd=work)
    one_line_error(r, *needles, "limit of 500,000")
    assert time.perf_counter() - t < 60, "refused before any meshing"
    assert list(work.iterdir()) == []


@pytest.mark.parametrize("args", [
    ("deck", "abaqus", "{design}", "--mesh", "1e-6", "-o", "out.inp"),
    ("deck", "gmsh", "{design}", "--mesh", "1e-3", "-o", "out.geo"),
    ("deck", "abaqus", "{specimen}", "--model", "full", "--mesh", "0.08", "-o", "out.inp"),
    ("sweep", "P8p-P7p", "--chi", "0.4", "--decks-only", "--mesh", "0.05", "-o", "decks"),
])
def test_deck_refuses_a_mesh_finer_than_gmsh_quads_the_discs(work, docs, args):
    """Below 0.1 mm gmsh's recombination left triangles in the paper's discs (0.08 mm: exit 1 after
    meshing); now one line before any work, naming the size and the smallest valid one."""
    r = run_cli(*(a.format(**docs) for a in args), cwd=work)
    one_line_error(r, "--mesh = ", "0.1 or more")
    assert list(work.iterdir()) == []


def test_export_stl_refuses_too_many_triangles(work, docs):
    r = run_cli("export", "stl", docs["specimen"], "--chord-error", "1e-9", "-o", "print", cwd=work)
    one_line_error(r, "chord error = 1e-09 mm", "triangles", "limit of 10,000,000")
    assert list(work.iterdir()) == []


@pytest.mark.parametrize("args, needle", [(("--cells", "1000x1000"), "cells = 1000x1000"),
                                          (("--cells", "200x200"), "cells = 200x200")])
def test_specimen_refuses_too_many_particles(work, docs, args, needle):
    r = run_cli("specimen", docs["design"], *args, "-o", "s.json", cwd=work)
    one_line_error(r, needle, "particles", "limit of 100,000")
    assert list(work.iterdir()) == []


def test_scene_refuses_too_many_cells(work, docs):
    r = run_cli("scene", docs["design"], "--cells", "1000x1000", "-o", "scene.json", cwd=work)
    one_line_error(r, "--cells = 1000x1000", "3,000,000 discs", "limit of 100,000")
    assert list(work.iterdir()) == []


def test_limits_leave_the_documented_examples_alone(docs):
    """The finest models the README and docs/ show stay well inside every limit: the 5x5 unit
    cell and the paper's 5x3 specimen at the paper's 0.3 mm mesh, its print set at the default
    chord error, and a 50x50 specimen."""
    from granular_cli.decks.mesh import MAX_ELEMENTS, check_element_budget
    from granular_cli.decks.unit_cell import check_cell_budget
    from granular_cli.documents import load_document
    from granular_cli.fabrication import make_specimen
    from granular_cli.fabrication.stl import MAX_TRIANGLES, check_triangle_budget

    design = load_document(docs["design"])
    assert check_cell_budget(design, (5, 5), 0.3) < MAX_ELEMENTS / 5
    paper = make_specimen(design, (5, 3))
    assert check_element_budget(sum(p.area_mm2 for p in paper.parts), 0.3, "specimen") < MAX_ELEMENTS / 5
    assert check_triangle_budget(paper, 0.016) < MAX_TRIANGLES / 100
    assert len(make_specimen(design, (50, 50)).parts) > 10_000


# --- 6. messages that name the option, the value and what is valid -----------------------------


def test_export_stl_negative_spacing(work, docs):
    r = run_cli("export", "stl", docs["specimen"], "--spacing", "-1", "-o", "print", cwd=work)
    one_line_error(r, "--spacing = -1 mm", "≥ 0")
    assert list(work.iterdir()) == []


@pytest.mark.parametrize("fmt, out, valid", [("abaqus", "cell.txt", ".inp"), ("abaqus", "cell", ".inp"),
                                             ("gmsh", "cell.inp", ".geo"), ("abaqus", "cell.geo", ".inp")])
def test_deck_wrong_output_extension(work, docs, fmt, out, valid):
    r = run_cli("deck", fmt, docs["design"], "-o", out, cwd=work)
    one_line_error(r, f"--output {out!r}", f"ending in {valid}")
    assert list(work.iterdir()) == []


@pytest.mark.parametrize("args, needle", [
    (("window", "P8p-P7p", "--plot", "a.png", "--density-plot", "b.jpg"), "--density-plot 'b.jpg'"),
    (("window", "P8p-P7p", "--plot", "a"), "--plot 'a'"),
    (("materials", "show", "DM60", "--plot", "c.jpg"), "--plot 'c.jpg'"),
    (("bench", "accuracy", "--plot", "f.jpg"), "--plot 'f.jpg'"),
])
def test_plot_options_refuse_an_unknown_image_type_before_any_work(work, args, needle):
    """Checked before anything is drawn: ``window`` used to write the first plot and then fail
    on the second, and ``bench`` only after its runs."""
    r = run_cli(*args, cwd=work)
    one_line_error(r, needle, ".png, .svg, .pdf")
    assert list(work.iterdir()) == []


def test_simulate_animate_not_gif_is_refused_first(work):
    r = run_cli("simulate", "missing-scene.json", "--animate", "run.mp4", cwd=work)
    one_line_error(r, "--animate 'run.mp4'", "file type '.mp4'", "ending in .gif")


def test_verify_refine_plot_is_a_png(work, docs):
    r = run_cli("verify", "refine", docs["design"], "--plot", "study.svg", cwd=work)
    one_line_error(r, "--plot 'study.svg'", "ending in .png")
    assert list(work.iterdir()) == []
