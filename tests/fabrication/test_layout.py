"""Specimen layout and trimming: the paper's parts list, area bookkeeping, hard cases."""

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from granular_cli.documents import Specimen
from granular_cli.errors import DesignError, InputError
from granular_cli.fabrication import (
    classify, disc_box_area, loading_frame, make_specimen, piece_outline, segment_area,
)
from granular_cli.fabrication.tessellation import outline_polygon, polygon_area
from granular_cli.fabrication.trimming import FULL, HALF, POLYGON
from granular_cli.geometry.design import make_design


@pytest.fixture(scope="module")
def design():
    return make_design()


@pytest.fixture(scope="module")
def paper(design):
    return make_specimen(design, (5, 3))


def _bom(s):
    return {(b.kind, b.shape): b for b in s.bill_of_materials}


def test_paper_parts_list(paper):
    bom = _bom(paper)
    assert set(bom) == {("hard", "full"), ("soft", "full"), ("soft", "half"), ("soft", "segment")}
    assert bom["hard", "full"].count == 66
    assert bom["soft", "full"].count == 27
    assert bom["soft", "half"].count == 12
    assert bom["soft", "segment"].count == 6
    assert bom["soft", "segment"].height_mm == pytest.approx(4.73, abs=0.01)
    R, r = 6.0, 2.4
    assert bom["soft", "segment"].height_mm == pytest.approx(2 * R - math.sqrt(3) * (R + r) / 2, abs=1e-12)
    assert bom["hard", "full"].material == "VeroWhite" and bom["soft", "full"].material == "DM60"


def test_paper_fixture_size(paper):
    assert paper.width_mm == pytest.approx(2 * 6 + 5 * math.sqrt(3) * 8.4, abs=1e-9)
    assert paper.width_mm == pytest.approx(84.746, abs=5e-4)
    assert paper.height_mm == pytest.approx(75.6, abs=1e-9)
    assert paper.cells == (5, 3)


def test_paper_dropped_slivers_are_hard(paper):
    assert {p.dropped for p in paper.dropped} == {"hard"}
    assert len(paper.dropped) == 12
    assert all(p.height_mm == pytest.approx(2.4 - (math.sqrt(3) * 8.4 / 2 - 6), abs=1e-9) for p in paper.dropped)


def test_paper_size_snaps(design):
    s = make_specimen(design, size_mm=(84.7, 75.6))
    assert s.cells == (5, 3)


def test_off_lattice_size_lists_nearest(design):
    with pytest.raises(InputError, match=r"70\.197 mm \(4 periods\), 84\.746 mm \(5 periods\)"):
        make_specimen(design, size_mm=(80.0, 75.6))


def test_smaller_than_one_cell(design):
    with pytest.raises(InputError, match="smaller than one period"):
        make_specimen(design, size_mm=(20.0, 20.0))


def test_loading_frame_paper(design):
    f = loading_frame(design)
    a = math.sqrt(3) * 8.4
    assert f.rotation_deg == pytest.approx(60.0)
    assert f.period == pytest.approx([a, math.sqrt(3) * a])
    assert f.cells_per_period == 2


def test_no_rectangular_period_is_design_error():
    d = make_design("P7'->P3'", 0.4)  # θ ≈ −18.54°: no lattice direction is vertical
    with pytest.raises(DesignError, match="no rectangular period"):
        make_specimen(d, (2, 2))


def test_json_round_trip(paper, tmp_path):
    from granular_cli.documents import load_document

    p = tmp_path / "s.json"
    p.write_text(paper.to_json())
    back = load_document(p, expect=("specimen",))
    assert isinstance(back, Specimen)
    assert back.bill_of_materials == paper.bill_of_materials
    assert len(back.parts) == len(paper.parts)


def _union_area(s):
    """Independent check with shapely: area of (union of all discs) ∩ cavity."""
    import shapely
    from shapely.geometry import box

    parts = list(s.parts) + list(s.dropped)
    circles = shapely.buffer(shapely.points([p.centre for p in parts]), [p.radius for p in parts], quad_segs=256)
    return shapely.union_all(circles).intersection(box(0, 0, s.width_mm, s.height_mm)).area


@pytest.mark.parametrize("cells", [(5, 3), (2, 1), (3, 4)])
def test_area_bookkeeping(design, cells):
    s = make_specimen(design, cells)
    kept = sum(p.area_mm2 for p in s.parts)
    assert kept / (s.width_mm * s.height_mm) == pytest.approx(s.covered_fraction, rel=1e-12)
    total = kept + sum(p.area_mm2 for p in s.dropped)
    assert total == pytest.approx(_union_area(s), rel=2e-4)  # quad_segs=256 polygon error


def test_covered_fraction_tends_to_density(design):
    s = make_specimen(design, (40, 40))
    # walls cut half a disc row; the fraction approaches ψ = 0.8144 as the border shrinks
    assert abs(s.covered_fraction - design.density_initial) < 0.01


def test_part_areas_match_outlines(paper):
    for p in list(paper.parts) + list(paper.dropped):
        poly = outline_polygon(p.outline, p.centre, p.radius, 4000)
        assert polygon_area(poly) == pytest.approx(p.area_mm2, rel=1e-5)


# --- hard cases ---------------------------------------------------------------
BOX = (0.0, 0.0, 100.0, 100.0)


def _one(cx, cy, r=6.0, hard=False, min_piece=1.5):
    res = classify(np.array([[cx, cy]]), np.array([r]), np.array([hard]), BOX, min_piece)
    return {k: v[0] for k, v in res.items()}


def test_tangent_to_wall_is_full():
    inside = _one(6.0, 50.0)
    assert inside["shape"] == FULL and inside["kept"]
    outside = _one(-6.0, 50.0)
    assert not outside["present"]


def test_cut_through_centre_is_exact_half():
    res = _one(0.0, 50.0)
    assert res["shape"] == HALF and res["kept"]
    assert res["height"] == 6.0
    assert res["area"] == pytest.approx(math.pi * 18.0, rel=1e-14)


def test_sub_minimum_sliver_dropped():
    thin = _one(-6.0 + 1.0, 50.0)  # 1 mm reaches into the cavity
    assert thin["present"] and not thin["kept"] and thin["reason"] == "thin"
    assert thin["height"] == pytest.approx(1.0)
    assert _one(-6.0 + 1.0, 50.0, min_piece=0.5)["kept"]
    zero = _one(-6.0 + 1e-9, 50.0)  # zero-height sliver: not a piece at all
    assert not zero["present"]


def test_hard_never_trimmed():
    res = _one(1.0, 50.0, r=2.4, hard=True)
    assert res["present"] and not res["kept"] and res["reason"] == "hard"


def test_corner_piece_is_polygon():
    res = _one(2.0, 3.0)
    assert res["shape"] == POLYGON and res["kept"]
    poly = outline_polygon(piece_outline((2.0, 3.0), 6.0, BOX), (2.0, 3.0), 6.0, 20000)
    assert polygon_area(poly) == pytest.approx(res["area"], rel=1e-6)


@settings(max_examples=200, deadline=None)
@given(st.floats(-7, 7), st.floats(0.5, 8))
@example(4.999999999999999, 5.0)      # a disc 1e-15 mm inside the wall: arcsin(x/r) lost 1e-9 of πr² there
def test_segment_area_closed_form(offset, r):
    """Disc cut by the left wall: exact integral = segment formula = shapely."""
    from shapely.geometry import Point, box

    cx = offset
    area = disc_box_area(np.array([[cx, 50.0]]), np.array([r]), BOX)[0]
    h = min(max(cx + r, 0.0), 2 * r)
    assert area == pytest.approx(segment_area(r, h), rel=1e-9, abs=1e-12)
    ref = Point(cx, 50.0).buffer(r, quad_segs=512).intersection(box(*BOX)).area
    assert area == pytest.approx(ref, rel=1e-4, abs=1e-5 * r)  # shapely: 2048-gon


@settings(max_examples=200, deadline=None)
@given(st.floats(-8, 12), st.floats(-8, 12), st.floats(0.5, 6))
def test_outline_is_the_piece(cx, cy, r):
    """Tessellated exact outline has the exact area and lies inside the box and the disc."""
    box = (0.0, 0.0, 10.0, 10.0)
    area = disc_box_area(np.array([[cx, cy]]), np.array([r]), box)[0]
    if area < 1e-6:
        return
    res = classify(np.array([[cx, cy]]), np.array([r]), np.array([False]), box, 0.0)
    if not res["present"][0]:
        return
    poly = outline_polygon(piece_outline((cx, cy), r, box), (cx, cy), r, 3000)
    assert polygon_area(poly) == pytest.approx(area, rel=1e-4, abs=1e-5)
    assert poly.min() >= -1e-9 and poly.max() <= 10 + 1e-9
    assert np.all(np.hypot(poly[:, 0] - cx, poly[:, 1] - cy) <= r + 1e-9)


def test_perturbed_specimen_moves_full_parts_rigidly_and_keeps_the_cuts():
    """A seeded jitter moves each full part's centre and outline by one vector (the outline's
    arcs keep their bulges, so the part is the same disc), leaves the trimmed parts on their
    walls, repeats with the seed, and scatters with about the std asked for (186 normal
    draws: the sample std is within 25 % of σ with probability > 0.999)."""
    from granular_cli.fabrication import perturbed_specimen
    from granular_cli.geometry.design import make_design

    spec = make_specimen(make_design(), (5, 3))
    out = perturbed_specimen(spec, 1e-3, seed=4)
    moves = []
    for a, b in zip(spec.parts, out.parts):
        d = np.subtract(b.centre, a.centre)
        if a.shape != "full":
            assert b == a
            continue
        moves.append(d)
        for (x0, y0, b0), (x1, y1, b1) in zip(a.outline, b.outline):
            assert (x1 - x0, y1 - y0) == pytest.approx(tuple(d), abs=1e-12) and b1 == b0
        assert (b.radius, b.area_mm2, b.kind) == (a.radius, a.area_mm2, a.kind)
    moves = np.array(moves)
    assert len(moves) == sum(p.shape == "full" for p in spec.parts) > 50
    assert 0.75e-3 < moves.std() < 1.25e-3
    assert perturbed_specimen(spec, 1e-3, seed=4) == out and perturbed_specimen(spec, 1e-3, seed=5) != out
    assert perturbed_specimen(spec, 0.0) is spec
    assert out.warnings[-1].endswith("jitter of 0.001 mm (seed 4)") and not spec.warnings


@pytest.mark.parametrize("bad, seed", [(-1e-3, 0), (float("nan"), 0), (float("inf"), 0), (0.01, 0), (1e-3, -1)])
def test_perturbed_specimen_refuses_a_bad_jitter(bad, seed):
    from granular_cli.errors import InputError
    from granular_cli.fabrication import perturbed_specimen
    from granular_cli.geometry.design import make_design

    with pytest.raises(InputError, match="jitter"):
        perturbed_specimen(make_specimen(make_design(), (5, 3)), bad, seed)
