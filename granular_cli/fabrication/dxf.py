"""DXF fixture drawing (ezdxf): cavity, outer plate, bolt holes, particle jig, ids, title block.

Units are mm (``$INSUNITS`` = 4).  Particle outlines are exact: full discs are
CIRCLEs, trimmed pieces LWPOLYLINEs whose arcs are bulges (the Specimen's own
outline representation), so a laser cutter gets true arcs, not facets.

Layers: ``CAVITY`` (inner outline = the fixture's wall faces), ``PLATE`` (outer
outline), ``BOLTS``, ``IDS``, ``TITLE`` and one per material and shape, e.g.
``PART_DM60_SEGMENT`` (for a positioning jig).
"""

from __future__ import annotations

import math

from ..documents import Specimen
from ..errors import InputError

__all__ = ["DEFAULT_WALL_MM", "DEFAULT_BOLT_DIAMETER_MM", "to_dxf", "dxf_text", "drawing_text", "part_layer",
           "entity_counts", "bolt_centres", "label_point", "id_text_height"]

#: Default wall thickness of the fixture frame around the cavity (mm).
DEFAULT_WALL_MM = 15.0
#: Default bolt-hole diameter (mm): M5 clearance.
DEFAULT_BOLT_DIAMETER_MM = 5.5

_COLOURS = {"soft": 1, "hard": 5}  # ACI: red soft, blue hard


def part_layer(material: str, shape: str) -> str:
    """Layer name of a particle outline, e.g. ``PART_DM60_FULL``."""
    clean = "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in material.upper())
    return f"PART_{clean}_{shape.upper()}"


def _rect(msp, x0, y0, x1, y1, layer):
    return msp.add_lwpolyline([(x0, y0), (x1, y0), (x1, y1), (x0, y1)], close=True,
                              dxfattribs={"layer": layer})


def to_dxf(specimen: Specimen, *, wall_mm: float = DEFAULT_WALL_MM, bolt_holes: bool = True,
           bolt_diameter_mm: float = DEFAULT_BOLT_DIAMETER_MM, ids: bool = True, parts: bool = True):
    """The fixture drawing of ``specimen`` as an ``ezdxf`` Drawing (not written anywhere).

    Bolt holes sit on the wall's centre line at the four corners and, on long
    sides, about every 60 mm between them.  ``parts=False`` leaves out the
    particle outlines and ids (the skeleton ``dxf_text`` fills in fast).
    """
    import ezdxf

    if not math.isfinite(wall_mm) or wall_mm <= 0:
        raise InputError(f"wall thickness = {wall_mm:g} mm must be a positive length (default {DEFAULT_WALL_MM:g})")
    if bolt_holes and not (0 < bolt_diameter_mm < wall_mm):
        raise InputError(f"bolt holes of {bolt_diameter_mm:g} mm do not fit a {wall_mm:g} mm wall; valid: a bolt "
                         f"diameter in (0, {wall_mm:g}) mm (--bolt-diameter), a wall thicker than "
                         f"{bolt_diameter_mm:g} mm (--wall), or --no-bolts")
    doc = ezdxf.new("R2010", setup=True)
    doc.units = ezdxf.units.MM
    doc.header["$INSUNITS"] = 4
    doc.header["$MEASUREMENT"] = 1
    layers = {"CAVITY": 7, "PLATE": 7, "BOLTS": 3, "IDS": 8, "TITLE": 7}
    for p in specimen.bill_of_materials:
        layers.setdefault(part_layer(p.material, p.shape), _COLOURS[p.kind])
    for name, colour in layers.items():
        doc.layers.add(name, color=colour)
    msp = doc.modelspace()
    w, h = specimen.width_mm, specimen.height_mm
    _rect(msp, 0.0, 0.0, w, h, "CAVITY")
    _rect(msp, -wall_mm, -wall_mm, w + wall_mm, h + wall_mm, "PLATE")
    if bolt_holes:
        for x, y in bolt_centres(w, h, wall_mm):
            msp.add_circle((x, y), bolt_diameter_mm / 2.0, dxfattribs={"layer": "BOLTS"})
    if parts:
        text_h = id_text_height(specimen)
        for p in specimen.parts:
            layer = part_layer(p.material, p.shape)
            if p.shape == "full":
                msp.add_circle(p.centre, p.radius, dxfattribs={"layer": layer})
            else:
                msp.add_lwpolyline([(x, y, 0.0, 0.0, b) for x, y, b in p.outline], format="xyseb",
                                   close=True, dxfattribs={"layer": layer})
            if ids:
                msp.add_text(str(p.id), height=text_h, dxfattribs={"layer": "IDS"}).set_placement(
                    label_point(p), align=ezdxf.enums.TextEntityAlignment.MIDDLE_CENTER)
    _title_block(msp, specimen, -wall_mm, -wall_mm - 5.0)
    return doc


def id_text_height(specimen: Specimen) -> float:
    """Height of the id labels (mm): 0.3 × the smallest radius."""
    return 0.3 * min(p.radius for p in specimen.parts)


def label_point(part) -> tuple[float, float]:
    """Where a part's id goes: its centre when full, else the mean of a coarse outline (inside: convex)."""
    if part.shape == "full":
        return part.centre
    from .tessellation import outline_polygon

    pts = outline_polygon(part.outline, part.centre, part.radius, 24)
    return float(pts[:, 0].mean()), float(pts[:, 1].mean())


def bolt_centres(width: float, height: float, wall_mm: float) -> list[tuple[float, float]]:
    """Bolt-hole centres on the wall's centre line: corners and about every 60 mm between."""
    c = wall_mm / 2.0
    xs, ys = _stations(-c, width + c), _stations(-c, height + c)
    pts = [(x, y) for x in xs for y in (ys[0], ys[-1])] + [(x, y) for x in (xs[0], xs[-1]) for y in ys[1:-1]]
    return pts


def _stations(a: float, b: float, pitch: float = 60.0) -> list[float]:
    n = max(1, math.ceil((b - a) / pitch))
    return [a + (b - a) * i / n for i in range(n + 1)]


def _title_block(msp, specimen: Specimen, x: float, top: float) -> None:
    d = specimen.design
    bom = ", ".join(f"{b.count} {b.material} {b.shape}" + (f" h={b.height_mm:.2f}" if b.shape == "segment" else "")
                    for b in specimen.bill_of_materials)
    lines = [
        f"granular {specimen.tool_version} - specimen fixture (mm)",
        f"{d.pair}  chi={d.chi:g}  R={d.radius_mm:g}  r={d.small_radius_mm:g}  T={d.thickness_mm:g}  "
        f"theta={d.theta_deg:.4g} deg (vertical)",
        f"cavity {specimen.width_mm:.3f} x {specimen.height_mm:.3f}  cells {specimen.cells[0]}x{specimen.cells[1]}"
        f"  soft {specimen.soft_material}  hard {specimen.hard_material}",
        f"parts: {bom}",
    ]
    size = 3.0
    height = (len(lines) + 1) * 1.6 * size
    width = max(120.0, 0.75 * size * max(len(t) for t in lines))
    _rect(msp, x, top - height, x + width, top, "TITLE")
    for i, t in enumerate(lines):
        msp.add_text(t, height=size, dxfattribs={"layer": "TITLE"}).set_placement((x + size, top - 1.6 * size * (i + 1)))


def drawing_text(doc) -> str:
    """An ezdxf Drawing as DXF text."""
    import io

    stream = io.StringIO()
    doc.write(stream)
    return stream.getvalue()


_CIRCLE = ("  0\nCIRCLE\n  5\n{:X}\n330\n{}\n100\nAcDbEntity\n  8\n{}\n100\nAcDbCircle\n"
           " 10\n{!r}\n 20\n{!r}\n 30\n0.0\n 40\n{!r}\n")
_TEXT = ("  0\nTEXT\n  5\n{:X}\n330\n{}\n100\nAcDbEntity\n  8\nIDS\n100\nAcDbText\n"
         " 10\n{!r}\n 20\n{!r}\n 30\n0.0\n 40\n{!r}\n  1\n{}\n 72\n1\n 11\n{!r}\n 21\n{!r}\n 31\n0.0\n"
         "100\nAcDbText\n 73\n2\n")
_LWPOLY = "  0\nLWPOLYLINE\n  5\n{:X}\n330\n{}\n100\nAcDbEntity\n  8\n{}\n100\nAcDbPolyline\n 90\n{}\n 70\n1\n"


def dxf_text(specimen: Specimen, *, ids: bool = True, **options) -> str:
    """The fixture drawing as DXF text: the same entities as ``to_dxf``, written fast.

    ezdxf builds and writes the skeleton (header, layers, cavity, plate, bolts,
    title); the particle outlines and ids — one or two entities per part, so the
    bulk of a large specimen — are formatted straight into its ENTITIES section
    with fresh handles, in exactly the group codes ezdxf writes for them.  The
    tests read the result back with ezdxf, audit it and compare it with
    ``to_dxf``.
    """
    doc = to_dxf(specimen, ids=ids, parts=False, **options)
    owner = doc.modelspace().layout_key
    text = drawing_text(doc)
    key = "$HANDSEED\n  5\n"
    k = text.index(key) + len(key)
    seed_end = text.index("\n", k)
    handle = int(text[k:seed_end], 16)
    th = id_text_height(specimen)
    out = []
    for p in specimen.parts:
        layer = part_layer(p.material, p.shape)
        if p.shape == "full":
            out.append(_CIRCLE.format(handle, owner, layer, p.centre[0], p.centre[1], p.radius))
        else:
            out.append(_LWPOLY.format(handle, owner, layer, len(p.outline)))
            for x, y, b in p.outline:
                out.append(f" 10\n{x!r}\n 20\n{y!r}\n" + (f" 42\n{b!r}\n" if b else ""))
        handle += 1
        if ids:
            x, y = label_point(p)
            out.append(_TEXT.format(handle, owner, x, y, th, p.id, x, y))
            handle += 1
    start = text.index("\nENTITIES\n")
    end = text.index("  0\nENDSEC\n", start)
    return text[:k] + f"{handle:X}" + text[seed_end:end] + "".join(out) + text[end:]


def entity_counts(doc) -> dict[tuple[str, str], int]:
    """Model-space entity counts by (layer, type), for round-trip checks."""
    out: dict[tuple[str, str], int] = {}
    for e in doc.modelspace():
        key = (e.dxf.layer, e.dxftype())
        out[key] = out.get(key, 0) + 1
    return out
