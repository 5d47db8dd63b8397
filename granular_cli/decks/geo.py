"""The gmsh ``.geo`` script of a model's geometry, to open and mesh in gmsh's GUI.

Same discs, size and recombination as the deck's mesh.  Each ghost's circle is declared
``Periodic Curve`` of its original's translate, so the boundary nodes match exactly as in
the deck (the deck itself copies whole particle meshes by translation).
"""

from __future__ import annotations

from .cards import fmt
from .deck import render_deck
from .layout import DEFAULT_CONTACT_MARGIN, unit_cell_layout
from .mesh import DEFAULT_MESH_MM
from .unit_cell import check_cell_budget, design_about

__all__ = ["unit_cell_geo", "specimen_geo"]

_GROUPS = {("L", False): "SOFT", ("S", False): "HARD", ("L", True): "GHOST_SOFT", ("S", True): "GHOST_HARD"}


def unit_cell_geo(design, *, cells: tuple[int, int] = (1, 1), mesh_mm: float = DEFAULT_MESH_MM,
                  strain: float | None = None, margin: float = DEFAULT_CONTACT_MARGIN) -> str:
    """The ``.geo`` text of the unit-cell model (particles and ghost layer)."""
    from ..errors import InputError

    if not mesh_mm > 0:
        raise InputError(f"mesh size = {mesh_mm} mm must be positive")
    check_cell_budget(design, cells, mesh_mm)     # gmsh would mesh it when the script is opened
    layout = unit_cell_layout(design, cells, strain=strain, margin=margin)
    discs, groups = [], {}
    for p in layout.particles:
        tag = p.index + 1
        label = f"{'soft' if p.kind == 'L' else 'hard'}{' ghost of ' + str(p.original + 1) if p.ghost else ''}"
        discs.append({"id": tag, "x": fmt(p.centre[0]), "y": fmt(p.centre[1]), "r": fmt(p.radius), "label": label})
        groups.setdefault(_GROUPS[(p.kind, p.ghost)], []).append(tag)
    periodic = []
    for p in layout.ghosts:
        o = layout.particles[p.original]
        periodic.append({"ghost": p.index + 1, "original": o.index + 1,
                         "dx": fmt(p.centre[0] - o.centre[0]), "dy": fmt(p.centre[1] - o.centre[1])})
    context = {"title": f"granular unit cell {cells[0]}x{cells[1]} of {design.pair}, chi = {design.chi:g}",
               "about": design_about(design, cells, mesh_mm), "size": fmt(mesh_mm), "discs": discs,
               "periodic": periodic, "groups": [{"name": k, "ids": v} for k, v in groups.items()]}
    return render_deck("particles.geo.j2", context, {"model": "unit-cell-geo"})


def specimen_geo(specimen, *, mesh_mm: float = 1.0, strain: float | None = None,
                 margin: float = DEFAULT_CONTACT_MARGIN) -> str:
    """The ``.geo`` text of the full-size model: every part from its exact outline (arcs split at
    its initial contact points, as the deck's mesh) and the four wall strips."""
    import math

    from .fixture import wall_box
    from .full_specimen import check_specimen_deck, specimen_about
    from .part_mesh import arc_split_angles, curve_edges, part_size
    from .specimen_layout import specimen_layout

    check_specimen_deck(specimen, mesh_mm, 0.02)
    layout = specimen_layout(specimen, strain=strain, margin=margin)
    surfaces, groups = [], {}
    next_point, next_curve = [1], [1]

    def point(x, y):
        p = {"id": next_point[0], "x": fmt(x, 15), "y": fmt(y, 15)}
        next_point[0] += 1
        return p

    def curve(a, b, n, centre=None):
        c = {"id": next_curve[0], "a": a["id"], "b": b["id"], "n": n, "centre": centre["id"] if centre else None}
        next_curve[0] += 1
        return c

    for body in layout.bodies:
        part, h = body.part, part_size(body.part, mesh_mm)
        cx, cy = body.centre
        r = body.radius
        outline = ((cx + r, cy, 1.0), (cx - r, cy, 1.0)) if part.shape == "full" else part.outline
        marks = tuple(a % (2 * math.pi) for a in layout.contact_angles(body.index))
        centre = point(cx, cy)
        corners = [point(x, y) for x, y, _ in outline]
        points, curves = [centre] + corners, []
        for i, (x, y, bulge) in enumerate(outline):
            end = corners[(i + 1) % len(outline)]
            if bulge == 0.0:
                curves.append(curve(corners[i], end, curve_edges(math.dist((x, y), outline[(i + 1) % len(outline)][:2]), h)))
                continue
            angles = arc_split_angles(math.atan2(y - cy, x - cx), 4.0 * math.atan(bulge), marks, 0.25 * h / r)
            prev = corners[i]
            for a, b in zip(angles, angles[1:]):
                nxt = end if b == angles[-1] else point(cx + r * math.cos(b), cy + r * math.sin(b))
                if nxt is not end:
                    points.append(nxt)
                curves.append(curve(prev, nxt, curve_edges(r * (b - a), h), centre))
                prev = nxt
        sid = len(surfaces) + 1
        surfaces.append({"id": sid, "label": f"part {body.part_id}: {part.kind} {part.shape}, r = {r:g} mm",
                         "points": points, "curves": curves})
        groups.setdefault("SOFT" if body.kind == "L" else "HARD", []).append(sid)
    for w in layout.walls:
        x0, y0, x1, y1 = wall_box(w, layout.width, layout.height, mesh_mm)
        pts = [point(x0, y0), point(x1, y0), point(x1, y1), point(x0, y1)]
        lengths = (x1 - x0, y1 - y0, x1 - x0, y1 - y0)
        curves = [curve(pts[k], pts[(k + 1) % 4], curve_edges(lengths[k], mesh_mm)) for k in range(4)]
        sid = len(surfaces) + 1
        surfaces.append({"id": sid, "label": f"wall {w.name} ({'moves down' if w.moving else 'fixed'})",
                         "points": pts, "curves": curves})
        groups[f"WALL_{w.name}"] = [sid]
    d = specimen.design
    context = {"title": f"granular full specimen of {d.pair}, chi = {d.chi:g}, "
                        f"{specimen.cells[0]}x{specimen.cells[1]} periods",
               "about": specimen_about(specimen, mesh_mm), "size2": fmt(2 * mesh_mm), "surfaces": surfaces,
               "groups": [{"name": k, "ids": v} for k, v in groups.items()]}
    return render_deck("full_specimen.geo.j2", context, {"model": "full-geo"})
