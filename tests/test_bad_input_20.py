"""Hand-edited specimen and scene documents whose bodies overlap, or whose parts are of a
material the specimen does not name, are refused on load in one line (twentieth session: the
preview drew them, the STL writer printed a set for the unknown material, the simulator started
from overlapping bodies)."""

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from granular_cli.documents import MAX_OVERLAP_MM, Specimen, _worst_overlap, overlap_tolerance
from tests.conftest import edited_document, made_documents, one_line_error, run_cli


@pytest.fixture(scope="module")
def docs(tmp_path_factory):
    return made_documents(
        tmp_path_factory.mktemp("docs20"),
        ("design", "-o", "design.json"),
        ("specimen", "design.json", "--cells", "2x2", "-o", "specimen.json"),
        ("scene", "specimen.json", "--strain", "-0.02", "-o", "scene.json"),
        ("scene", "design.json", "--strain", "-0.02", "-o", "cell.json"),
        ("scene", "design.json", "--cells", "2x2", "--strain", "-0.02", "-o", "cell22.json"),
    )


def _move_part_onto_next(doc):
    """Part 0's circle moved to 1 mm from part 1's centre (its outline moved with it)."""
    p, q = doc["parts"][0], doc["parts"][1]
    dx, dy = q["centre"][0] + 1.0 - p["centre"][0], q["centre"][1] - p["centre"][1]
    p["centre"] = [p["centre"][0] + dx, p["centre"][1] + dy]
    p["outline"] = [[x + dx, y + dy, b] for x, y, b in p["outline"]]


def _soft_part_of(material):
    def change(doc):
        next(p for p in doc["parts"] if p["kind"] == "soft")["material"] = material
    return change


@pytest.mark.parametrize("command", [("export", "preview"), ("export", "stl"), ("export", "dxf")])
@pytest.mark.parametrize("change,needle", [(_move_part_onto_next, "overlap by"),
                                           (_soft_part_of("Unobtainium"), "'Unobtainium'"),
                                           (_soft_part_of("VeroWhite"), "soft material is 'DM60'")])
def test_an_edited_specimen_is_refused_before_any_output(docs, tmp_path, command, change, needle):
    bad = edited_document(docs / "specimen.json", tmp_path / "bad.json", change)
    out = tmp_path / "out"
    r = run_cli(*command, bad, "-o", out, env={"GRANULAR_DB": str(docs / "db.sqlite")})
    one_line_error(r, needle, "valid:")
    assert not out.exists()


@pytest.mark.parametrize("doc,change,needle", [
    ("scene.json", lambda d: d["discs"][1].update(x=d["discs"][0]["x"] + 1.0, y=d["discs"][0]["y"]),
     "disc 0 and disc 1 overlap"),
    ("cell.json", lambda d: d["discs"][1].update(x=d["discs"][0]["x"] + 1.0, y=d["discs"][0]["y"]),
     "disc 0 and disc 1 overlap"),
    # a unit cell narrower than the soft disc: the discs overlap the images one cell over
    ("cell.json", lambda d: d.update(a1=[10.0, 0.0]), " a1, "),
    # a 2×2 cell's a1 and a2 are the whole cell's: shrunk by a tenth, its discs overlap the images
    ("cell22.json", lambda d: d.update(a1=[0.9 * d["a1"][0], 0.9 * d["a1"][1]]), "(its image"),
])
def test_a_scene_whose_bodies_overlap_is_refused(docs, tmp_path, doc, change, needle):
    bad = edited_document(docs / doc, tmp_path / "bad.json", change)
    r = run_cli("simulate", bad, "--json", env={"GRANULAR_DB": str(docs / "db.sqlite")})
    one_line_error(r, needle, "valid:")


def test_the_documents_the_tool_writes_pass(docs):
    """The check is no stricter than the layouts: the CLI's own specimen and scenes load (the
    fixtures above made them), and so does every layout perturbed as the decks perturb it."""
    from granular_cli.fabrication import MAX_JITTER_MM, make_specimen, perturbed_specimen
    from granular_cli.geometry.design import make_design

    s = make_specimen(make_design(), (5, 3))
    tol = overlap_tolerance([p.radius for p in s.parts])
    assert MAX_JITTER_MM * 5 * math.sqrt(2) < tol <= MAX_OVERLAP_MM    # 5 std of a tangent pair's overlap
    for seed in range(12):
        p = perturbed_specimen(s, MAX_JITTER_MM, seed=seed)
        Specimen.model_validate(json.loads(p.model_dump_json()))     # validated again, as a file is


circles = st.lists(st.tuples(st.floats(-50, 50), st.floats(-50, 50), st.floats(0.1, 8.0)), min_size=0, max_size=40)


@settings(max_examples=200, deadline=None)
@given(circles)
def test_sweep_and_prune_finds_the_worst_overlap_of_every_pair(cs):
    c = np.array([(x, y) for x, y, _ in cs]).reshape(-1, 2)
    r = np.array([q for _, _, q in cs])
    worst = 0.0
    for i in range(len(r)):
        for j in range(i + 1, len(r)):
            worst = max(worst, r[i] + r[j] - math.dist(c[i], c[j]))
    found = _worst_overlap(c, r)
    if len(r) < 2 or worst <= overlap_tolerance(r):
        assert found is None
    else:
        i, j, depth = found
        assert i != j
        assert depth == pytest.approx(worst, abs=1e-12)                        # the same pair's numbers
        assert depth == pytest.approx(r[i] + r[j] - math.dist(c[i], c[j]), abs=1e-12)


@pytest.mark.parametrize("size", [("1e300", "50.4"), ("84.7", "1e300"), ("2e5", "50.4")])
def test_an_absurd_fixture_size_is_refused_in_a_short_line(docs, tmp_path, size):
    """--width 1e300 named a period count of 300 digits (and a particle count of 400) in its error."""
    r = run_cli("specimen", docs / "design.json", "--width", size[0], "--height", size[1], "-o", tmp_path / "s.json",
                env={"GRANULAR_DB": str(docs / "db.sqlite")})
    line = one_line_error(r, "up to 100000 mm")
    assert len(line) < 200 and not (tmp_path / "s.json").exists()


def test_the_overlap_search_stays_linear_on_a_long_thin_layout():
    """A column of 20 000 tangent circles (a 1×N crystal, or a specimen 1 period wide): sorted
    along x alone, every pair was a candidate (5.2 GB for the 2000 discs of a 1×1000 cell)."""
    n = 20_000
    centres = np.column_stack([np.zeros(n), 2.0 * np.arange(n)])
    assert _worst_overlap(centres, np.ones(n)) is None
    centres[123, 1] -= 0.5                                  # one circle pushed into its neighbour
    i, j, depth = _worst_overlap(centres, np.ones(n))
    assert (i, j) == (122, 123) and depth == pytest.approx(0.5, abs=1e-12)


def test_one_outsized_radius_costs_one_long_query():
    c = np.column_stack([np.arange(5000) * 3.0, np.zeros(5000)])
    r = np.ones(5000)
    r[10] = 1e4                                              # a hand-edited radius: covers them all
    i, j, depth = _worst_overlap(c, r)
    assert 10 in (i, j) and depth > 9000


def test_the_overlap_allowed_scales_down_with_small_particles():
    """0.05 mm is nothing on the paper's 2.4 mm discs but half of a 0.1 mm one: below 2.5 mm radius
    the bound is 2 % of the smallest radius."""
    assert overlap_tolerance([6.0, 2.4]) == pytest.approx(0.048)
    assert overlap_tolerance([0.1, 0.04]) == pytest.approx(0.0008)
    assert overlap_tolerance([1000.0]) == MAX_OVERLAP_MM
    c = np.array([[0.0, 0.0], [0.079, 0.0]])                 # two r = 0.04 mm discs 0.001 mm into each other
    assert _worst_overlap(c, [0.04, 0.04])[2] == pytest.approx(0.001)
