"""Quad meshes of specimen parts: full discs, halves, segments and polygons (gmsh, recombined).

Every part is meshed from its exact outline (``SpecimenPart.outline``: vertices
``(x, y, bulge)`` counter-clockwise, straight cut edges and circular arcs; a full disc is two
half circles) with gmsh's built-in kernel, like ``mesh.mesh_disc`` with ``Mesh.Algorithm = 8``
and recombination (CalculiX reference sheet).  Arcs are split at the part's initial contact
points, so a node sits exactly on each, and into pieces of at most 90° (a ``Circle``
entity must be shorter than π).

Each distinct shape is meshed once in coordinates relative to its disc centre and copied by
translation.  Every outline face knows whether it lies on the arc (and its polar angle about
the centre, for the contact arcs facing a neighbour) or on a straight cut edge (and its
outward normal, for the contact with the wall that cut it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..errors import InputError, SolverError
from .mesh import gmsh_initialize

__all__ = ["PartMesh", "part_mesh", "mesh_piece", "arc_split_angles", "curve_edges", "part_size", "HARD_SIZE_FRACTION"]

#: hard discs are meshed at min(h, this × r): at the soft discs' size a hard disc of the
#: paper (r = 2.4 mm) would get 6–8 boundary edges, too coarse a polygon for its contacts
HARD_SIZE_FRACTION = 0.5

#: outline coordinates are rounded to this (mm) in the shape cache key
_KEY_DIGITS = 9


@dataclass(frozen=True)
class PartMesh:
    """One part's mesh, coordinates relative to its disc centre (mm).

    nodes : (n, 2) float; quads : (m, 4) int, 0-based, counter-clockwise;
    faces : (k, 2) int rows (element, face 1..4) on the outline;
    face_angle : (k,) float, rad, polar angle of each face's midpoint about the centre;
    face_normal : (k, 2) float, outward unit normal of each face (of the chord);
    on_arc : (k,) bool, the face lies on the circle (False: on a straight cut edge);
    hold_node, side_node : node nearest the part's centroid and one halfway to its rim
    (the holding step and the grounding springs).
    """

    radius: float
    nodes: np.ndarray
    quads: np.ndarray
    faces: np.ndarray
    face_angle: np.ndarray
    face_normal: np.ndarray
    on_arc: np.ndarray
    hold_node: int
    side_node: int

    def arc_faces(self, direction, half_angle_deg: float) -> np.ndarray:
        """Indices into ``faces`` of the arc faces within ±half_angle of ``direction``."""
        phi = math.atan2(direction[1], direction[0])
        dev = np.abs((self.face_angle - phi + math.pi) % (2 * math.pi) - math.pi)
        return np.flatnonzero(self.on_arc & (dev <= math.radians(half_angle_deg)))

    def flat_faces(self, normal, tol_deg: float = 1.0) -> np.ndarray:
        """Indices into ``faces`` of the straight-edge faces whose outward normal is ``normal``."""
        n = np.asarray(normal, float) / np.linalg.norm(normal)
        return np.flatnonzero(~self.on_arc & (self.face_normal @ n >= math.cos(math.radians(tol_deg))))


def _ccw_and_compact(nodes: np.ndarray, quads: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Quads made counter-clockwise (ccx and ABAQUS need positive area), unused nodes dropped."""
    x, y = nodes[quads, 0], nodes[quads, 1]
    area = 0.5 * (x * np.roll(y, -1, 1) - np.roll(x, -1, 1) * y).sum(1)
    quads = quads.copy()
    quads[area < 0] = quads[area < 0][:, ::-1]
    used = np.unique(quads)
    renum = -np.ones(len(nodes), int)
    renum[used] = np.arange(len(used))
    return nodes[used].copy(), renum[quads]


def _special_nodes(nodes: np.ndarray, quads: np.ndarray) -> tuple[int, int]:
    x, y = nodes[quads, 0], nodes[quads, 1]
    cross = x * np.roll(y, -1, 1) - np.roll(x, -1, 1) * y
    a = 0.5 * cross.sum(1)
    c = np.stack([((x + np.roll(x, -1, 1)) * cross).sum(1), ((y + np.roll(y, -1, 1)) * cross).sum(1)], 1) / 6
    centroid = c.sum(0) / a.sum()
    d = np.linalg.norm(nodes - centroid, axis=1)
    hold = int(np.argmin(d))
    far = nodes[int(np.argmax(d))]
    side = int(np.argmin(np.linalg.norm(nodes - 0.5 * (centroid + far), axis=1)))
    if side == hold:  # pragma: no cover - only for a part of one or two elements
        side = int(np.argsort(d)[1])
    return hold, side


def curve_edges(length: float, size: float) -> int:
    """Edges on a boundary curve of ``length`` mm at element ``size``: even (full-quad
    recombination splits each element of a mesh made at twice the size), at least 2."""
    return 2 * max(1, round(length / (2 * size)))


def arc_split_angles(t0: float, delta: float, marks: tuple[float, ...], min_step: float) -> list[float]:
    """Angles (rad, increasing from t0 to t0 + delta) at which an arc is split: the ``marks``
    inside it (nodes exactly at the contact points), then halves until no piece exceeds 90°."""
    inside = sorted({t0 + (m - t0) % (2 * math.pi) for m in marks})
    cuts = [t for t in inside if min_step < t - t0 < delta - min_step]
    pts, kept = [t0], []
    for t in cuts:
        if t - pts[-1] > min_step:
            pts.append(t)
    pts.append(t0 + delta)
    for a, b in zip(pts, pts[1:]):
        m = max(1, math.ceil((b - a) / (0.5 * math.pi) - 1e-9))
        kept += [a + (b - a) * j / m for j in range(m)]
    return kept + [t0 + delta]


@lru_cache(maxsize=256)
def mesh_piece(outline: tuple[tuple[float, float, float], ...], radius: float, size: float,
               marks: tuple[float, ...] = ()) -> PartMesh:
    """Mesh a part from its outline relative to the disc centre, (x, y, bulge) CCW (mm).

    ``marks`` (rad): polar angles where the boundary must have a node — the initial contact
    points.  A tangent contact between two inscribed polygons otherwise starts with a gap of
    up to the two sagittas (~0.1 mm at 2 mm elements), and the particles float until it closes.
    """
    if not (math.isfinite(size) and size > 0):
        raise InputError(f"mesh size = {size} mm must be a positive number")
    if len(outline) < 2:
        raise InputError(f"a part outline needs at least 2 vertices, got {len(outline)}")
    import gmsh

    started = gmsh.isInitialized()
    if not started:
        gmsh_initialize()
    recombination = gmsh.option.getNumber("Mesh.RecombinationAlgorithm")
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add(f"piece_{radius}_{size}")
        geo = gmsh.model.geo
        centre = geo.addPoint(0.0, 0.0, 0.0)
        corners = [geo.addPoint(x, y, 0.0) for x, y, _ in outline]
        curves, arc_curves, lengths = [], set(), {}
        for i, (x, y, bulge) in enumerate(outline):
            end = corners[(i + 1) % len(outline)]
            if bulge == 0.0:
                curves.append(geo.addLine(corners[i], end))
                lengths[curves[-1]] = math.dist((x, y), outline[(i + 1) % len(outline)][:2])
                continue
            delta = 4.0 * math.atan(bulge)
            angles = arc_split_angles(math.atan2(y, x), delta, marks, 0.25 * size / radius)
            prev = corners[i]
            for a, b in zip(angles, angles[1:]):
                nxt = geo.addPoint(radius * math.cos(b), radius * math.sin(b), 0.0) if b != angles[-1] else end
                curves.append(geo.addCircleArc(prev, centre, nxt))
                arc_curves.add(curves[-1])
                lengths[curves[-1]] = radius * (b - a)
                prev = nxt
        # an even number of edges per curve, about length / size: gmsh's full-quad recombination
        # (RecombinationAlgorithm 2) meshes at twice the size and splits every element, so the
        # result is all quads for any outline (blossom recombination left triangles in some
        # halves once their arcs were split at the contact points)
        for c, length in lengths.items():
            geo.mesh.setTransfiniteCurve(c, curve_edges(length, size) + 1)
        loop = geo.addCurveLoop(curves)
        geo.addPlaneSurface([loop])
        geo.synchronize()
        gmsh.option.setNumber("Mesh.RecombineAll", 1)
        gmsh.option.setNumber("Mesh.Algorithm", 8)
        gmsh.option.setNumber("Mesh.RecombinationAlgorithm", 2)
        gmsh.option.setNumber("Mesh.MeshSizeMin", 2 * size)
        gmsh.option.setNumber("Mesh.MeshSizeMax", 2 * size)
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
        gmsh.model.mesh.generate(2)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        types, _, conn = gmsh.model.mesh.getElements(2)
        edge_on_arc: dict[frozenset, bool] = {}
        for c in curves:
            _, _, econn = gmsh.model.mesh.getElements(1, c)
            pairs = np.asarray(econn[0], int).reshape(-1, 2)
            for a, b in pairs:
                edge_on_arc[frozenset((int(a), int(b)))] = c in arc_curves
        gmsh.model.remove()
    finally:
        if started:  # leave a caller's gmsh session as it was (mesh_disc uses the default)
            gmsh.option.setNumber("Mesh.RecombinationAlgorithm", recombination)
        else:
            gmsh.finalize()
    if list(types) != [3]:
        raise SolverError(f"gmsh left non-quad elements (types {list(types)}) in a piece of radius "
                          f"{radius:g} mm at mesh size {size:g} mm; try another size")
    index = {int(t): k for k, t in enumerate(tags)}
    nodes = np.asarray(coords).reshape(-1, 3)[:, :2]
    quads = np.array([index[int(t)] for t in conn[0]]).reshape(-1, 4)
    tag_of = np.asarray(tags, int)
    nodes_c, quads_c = _ccw_and_compact(nodes, quads)
    used = np.unique(quads)  # the compacted node k is the original node used[k]
    rows, angles, normals, arc = [], [], [], []
    for e, q in enumerate(quads_c):
        for f in range(4):
            a, b = q[f], q[(f + 1) % 4]
            key = frozenset((int(tag_of[used[a]]), int(tag_of[used[b]])))
            if key not in edge_on_arc:
                continue
            pa, pb = nodes_c[a], nodes_c[b]
            mid, t = 0.5 * (pa + pb), pb - pa
            rows.append((e, f + 1))
            angles.append(math.atan2(mid[1], mid[0]))
            normals.append(np.array([t[1], -t[0]]) / np.linalg.norm(t))  # CCW boundary: outward
            arc.append(edge_on_arc[key])
    hold, side = _special_nodes(nodes_c, quads_c)
    return PartMesh(float(radius), nodes_c, quads_c, np.array(rows, int).reshape(-1, 2), np.array(angles),
                    np.array(normals).reshape(-1, 2), np.array(arc, bool), hold, side)


def part_size(part, size: float) -> float:
    """The element size of one part: ``size``, and at most ``HARD_SIZE_FRACTION`` r for hard parts."""
    return min(size, HARD_SIZE_FRACTION * part.radius) if part.kind == "hard" else min(size, part.radius)


def part_mesh(part, size: float, contact_angles=()) -> PartMesh:
    """The mesh of a ``SpecimenPart`` relative to its centre, with boundary nodes at the polar
    angles ``contact_angles`` (rad) of its initial contacts."""
    h = part_size(part, size)
    cx, cy = part.centre
    r = float(part.radius)
    if part.shape == "full":
        rel = ((r, 0.0, 1.0), (-r, 0.0, 1.0))
    else:
        rel = tuple((round(x - cx, _KEY_DIGITS), round(y - cy, _KEY_DIGITS), round(b, 12)) for x, y, b in part.outline)
    marks = tuple(sorted({round(a % (2 * math.pi), 9) for a in contact_angles}))
    return mesh_piece(rel, r, float(h), marks)
