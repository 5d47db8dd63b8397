"""STL print sets, tessellation bound, DXF audit and round trip, preview."""

import io
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from granular_cli.fabrication import make_specimen, print_set, segments_for, to_stl
from granular_cli.fabrication.dxf import drawing_text, dxf_text, entity_counts, to_dxf
from granular_cli.fabrication.shapes import part_polygon
from granular_cli.fabrication.stl import assembled_instances, assembled_mesh, layout_plates, plate_mesh, prism
from granular_cli.fabrication.tessellation import polygon_area
from granular_cli.geometry.design import make_design


@pytest.fixture(scope="module")
def paper():
    return make_specimen(make_design(), (5, 3))


@pytest.fixture(scope="module")
def pset(paper):
    return print_set(paper)


def test_segment_count_formula():
    assert segments_for(6.0, 0.016) == 44
    assert segments_for(2.4, 0.016) == 28
    assert segments_for(6.0, 0.001) > segments_for(6.0, 0.016)


@settings(max_examples=300, deadline=None)
@given(st.floats(0.2, 50), st.floats(1e-4, 0.1))
def test_tessellation_error_bound(r, e):
    n = segments_for(r, e)
    assert r * (1 - math.cos(math.pi / n)) <= e * (1 + 1e-12)
    if n > 3:  # and it is the smallest such n
        assert r * (1 - math.cos(math.pi / (n - 1))) > e


def test_trimmed_outline_chord_error(paper):
    e = 0.016
    for p in paper.parts:
        if p.shape == "full":
            continue
        poly = part_polygon(p, e)
        mids = 0.5 * (poly + np.roll(poly, -1, axis=0))
        dist = np.hypot(*(mids - p.centre).T)
        on_arc = np.hypot(*(poly - p.centre).T)
        arc_edges = (np.abs(on_arc - p.radius) < 1e-9) & (np.abs(np.roll(on_arc, -1) - p.radius) < 1e-9)
        chord = np.linalg.norm(np.roll(poly, -1, axis=0) - poly, axis=1)
        arc_edges &= chord < p.radius  # the straight cut edge is not an arc chord
        assert np.all(p.radius - dist[arc_edges] <= e * (1 + 1e-9))


def test_templates_watertight_volume(pset, paper):
    assert [s.count for s in pset.shapes] == [66, 27, 12, 6]
    assert pset.segments == {"VeroWhite": 28, "DM60": 44}
    for s, m in zip(pset.shapes, pset.templates):
        assert m.is_watertight and m.is_winding_consistent
        assert m.volume > 0  # outward normals
        assert m.volume == pytest.approx(s.area * paper.thickness_mm, rel=1e-6)
        # an inscribed outline loses at most chord error × perimeter of area
        exact = paper.parts[s.members[0]].area_mm2
        assert 0 < exact - s.area <= 0.016 * 2 * math.pi * s.radius


def test_plates_hold_every_part(pset, paper):
    total = sum(len(p.placements) for p in pset.plates)
    assert total == len(paper.parts)
    for p in pset.plates:
        m = plate_mesh(pset, p)
        assert m.is_watertight
        lo, hi = m.bounds
        assert lo[0] >= 0 and lo[1] >= 0 and hi[0] <= 255 and hi[1] <= 252


def test_several_plates_when_full(paper):
    from granular_cli.fabrication.shapes import part_shapes

    plates = layout_plates(part_shapes(paper), tray_mm=(60, 60), spacing_mm=3)
    assert len([p for p in plates if p.material == "DM60"]) > 1
    assert sum(len(p.placements) for p in plates) == len(paper.parts)
    for p in plates:  # no two parts overlap on a plate
        xy = p.placements[:, 1:]
        d = np.abs(xy[:, None, :] - xy[None, :, :]).max(axis=2)
        np.fill_diagonal(d, np.inf)
        assert d.min() >= 3.0 - 1e-9 or len(xy) == 1


def test_assembled_watertight_volume(paper):
    m = assembled_mesh(paper)
    assert m.is_watertight and m.volume > 0
    expected = sum(polygon_area(part_polygon(p)) for p in paper.parts) * paper.thickness_mm
    assert m.volume == pytest.approx(expected, rel=1e-6)


def test_fast_stl_equals_trimesh(paper):
    from trimesh.exchange.stl import export_stl

    fast = to_stl(assembled_instances(paper))
    ref = export_stl(assembled_mesh(paper))
    assert fast[80:] == ref[80:]


def test_stl_files_round_trip(pset):
    import trimesh

    files = {name: bytes(data) for name, data in pset.files()}
    assert list(files) == pset.file_names()
    m = trimesh.load(io.BytesIO(files["DM60/DM60_segment_r6_h4.725.stl"]), file_type="stl")
    assert m.is_watertight and m.volume == pytest.approx(pset.templates[3].volume, rel=1e-6)


def test_dxf_audit_units_and_round_trip(paper):
    import ezdxf

    doc = to_dxf(paper)
    assert doc.header["$INSUNITS"] == 4
    assert not doc.audit().has_errors
    counts = entity_counts(doc)
    assert counts[("PART_VEROWHITE_FULL", "CIRCLE")] == 66
    assert counts[("PART_DM60_FULL", "CIRCLE")] == 27
    assert counts[("PART_DM60_HALF", "LWPOLYLINE")] == 12
    assert counts[("PART_DM60_SEGMENT", "LWPOLYLINE")] == 6
    assert counts[("IDS", "TEXT")] == 111
    back = ezdxf.read(io.StringIO(drawing_text(doc)))
    assert entity_counts(back) == counts


def test_fast_dxf_equals_ezdxf(paper):
    import ezdxf

    ref = to_dxf(paper)
    fast = ezdxf.read(io.StringIO(dxf_text(paper)))
    auditor = fast.audit()
    assert not auditor.has_errors and not auditor.fixes
    assert fast.header["$INSUNITS"] == 4
    assert entity_counts(fast) == entity_counts(ref)
    handles = [e.dxf.handle for e in fast.modelspace()]
    assert len(set(handles)) == len(handles)
    a = sorted((round(e.dxf.center.x, 9), round(e.dxf.center.y, 9), e.dxf.radius)
               for e in ref.modelspace().query("CIRCLE"))
    b = sorted((round(e.dxf.center.x, 9), round(e.dxf.center.y, 9), e.dxf.radius)
               for e in fast.modelspace().query("CIRCLE"))
    assert a == b


def test_dxf_segment_is_exact_arc(paper):
    """The segment outline in the DXF is a true arc: bulge ↔ height 4.73 mm."""
    doc = to_dxf(paper)
    seg = doc.modelspace().query('LWPOLYLINE[layer=="PART_DM60_SEGMENT"]').first
    pts = list(seg.get_points("xyb"))
    bulge = max(abs(p[2]) for p in pts)
    chord = math.dist(pts[0][:2], pts[1][:2])
    sagitta = bulge * chord / 2
    assert sagitta == pytest.approx(12 - math.sqrt(3) * 8.4 / 2, abs=1e-9)


def test_preview_png_svg(paper):
    from granular_cli.fabrication import to_png, to_svg

    png = to_png(paper, dpi=60)
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    svg = to_svg(paper)
    assert b"<svg" in svg[:500]


def test_prism_volume_exact():
    poly = np.array([[0, 0], [2, 0], [2, 1], [0, 1]], float)
    m = prism(poly, 3.0)
    assert m.is_watertight and m.volume == pytest.approx(6.0, rel=1e-12)
