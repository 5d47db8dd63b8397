"""Quad meshes of the particles (gmsh, recombined), copied by translation.

Each distinct disc (kind, radius) is meshed once with gmsh's frontal-Delaunay-for-quads
algorithm and recombination (``Mesh.Algorithm = 8``, ``Mesh.RecombineAll = 1``: all quads,
see the CalculiX reference sheet); every particle is a translated copy.  A ghost's nodes
are therefore the exact translates of its original's, in the same order, so the periodic
node pairs match to round-off (|X_β − X_α − shift| ~ 1e-15 mm).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..errors import InputError, SolverError


def gmsh_initialize() -> None:
    """``gmsh.initialize``, with this process's SIGTERM / SIGHUP / SIGINT handlers put back after
    it: gmsh installs its own at the C level, and a ``kill`` of a command that had meshed then ended
    it at once — its CalculiX run left going, its folders behind (``cli.app``'s handlers unwind
    instead).  Python's record of the handlers is unchanged by gmsh, so installing them again is
    enough; only the main thread may (a worker thread leaves them)."""
    import signal
    import threading

    import gmsh

    saved = {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGHUP, signal.SIGINT)}
    gmsh.initialize(interruptible=False)
    if threading.current_thread() is threading.main_thread():
        for s, handler in saved.items():
            if handler is not None:
                signal.signal(s, handler)

__all__ = ["DiscMesh", "ParticleMesh", "mesh_disc", "mesh_particles", "DEFAULT_MESH_MM", "PAPER_MESH_MM",
           "MAX_ELEMENTS", "check_element_budget"]

#: the paper's converged sweeping mesh size (section 3)
PAPER_MESH_MM = 0.3
#: default: coarser for speed (1.0 mm gives ~0.2 % error in the plate test of the reference sheet)
DEFAULT_MESH_MM = 1.0
#: the most quads the real particles of a deck may need (a unit cell's ghosts add up to 2x more):
#: 5e5 already make a deck of some 100–250 MB and hours of CalculiX; the paper's specimen at its
#: 0.3 mm mesh needs about 6e4, a 5x5 unit cell 4e4
MAX_ELEMENTS = 500_000


def check_element_budget(area_mm2: float, size: float, what: str) -> float:
    """The estimated quad count of meshing ``area_mm2`` of particles at ``size`` mm (one quad
    per size², the real particles only), checked before any meshing: ``InputError`` naming the
    size, the estimate and ``MAX_ELEMENTS`` above it.  ``what`` names the model ("unit cell 5x5")."""
    if not (math.isfinite(size) and size > 0):
        raise InputError(f"mesh size = {size} mm must be a positive number (paper: {PAPER_MESH_MM} mm)")
    n = area_mm2 / size ** 2
    if not n <= MAX_ELEMENTS:
        finest = math.sqrt(area_mm2 / MAX_ELEMENTS)
        raise InputError(f"mesh size = {size:g} mm would mesh the {what} ({area_mm2:.4g} mm² of particles) into "
                         f"about {n:.3g} elements, above the limit of {MAX_ELEMENTS:,}; valid: a mesh size of at "
                         f"least {finest:.3g} mm for this model (or a smaller model)")
    return n


@dataclass(frozen=True)
class DiscMesh:
    """A disc of radius ``radius`` centred at the origin.

    nodes : (n, 2) float, mm; quads : (m, 4) int, 0-based, counter-clockwise;
    boundary : (k, 3) int rows (element, face 1..4, -) of faces on the circle, and
    boundary_angle : (k,) float, rad, the polar angle of each face's midpoint;
    centre_node, side_node : node nearest (0, 0) and (r/2, 0) (holding and grounding).
    """

    radius: float
    nodes: np.ndarray
    quads: np.ndarray
    boundary: np.ndarray
    boundary_angle: np.ndarray
    centre_node: int
    side_node: int


@dataclass(frozen=True)
class ParticleMesh:
    """All particles: nodes (N, 2) mm, quads (M, 4) 0-based, and for particle p the node
    range ``node_start[p]: node_start[p + 1]`` and element range likewise; ``discs[p]``
    is the template it was copied from."""

    nodes: np.ndarray
    quads: np.ndarray
    node_start: np.ndarray
    elem_start: np.ndarray
    discs: tuple[DiscMesh, ...]

    def particle_nodes(self, p: int) -> np.ndarray:
        return np.arange(self.node_start[p], self.node_start[p + 1])

    def particle_elements(self, p: int) -> np.ndarray:
        return np.arange(self.elem_start[p], self.elem_start[p + 1])

    def arc_faces(self, p: int, direction, half_angle_deg: float) -> list[tuple[int, int]]:
        """(element, face) of particle p's boundary within ±half_angle of ``direction``."""
        d = self.discs[p]
        phi = math.atan2(direction[1], direction[0])
        dev = np.abs((d.boundary_angle - phi + math.pi) % (2 * math.pi) - math.pi)
        keep = dev <= math.radians(half_angle_deg)
        return [(int(self.elem_start[p] + e), int(f)) for e, f, _ in d.boundary[keep]]


@lru_cache(maxsize=32)
def mesh_disc(radius: float, size: float) -> DiscMesh:
    """Mesh one disc with gmsh: all quads of about ``size`` mm (cached per radius and size)."""
    if not (math.isfinite(size) and size > 0):
        raise InputError(f"mesh size = {size} mm must be a positive number (paper: {PAPER_MESH_MM} mm)")
    if size > radius:
        raise InputError(f"mesh size = {size:g} mm is larger than the particle radius {radius:g} mm; "
                         f"valid: 0 < size <= {radius:g}")
    import gmsh

    started = gmsh.isInitialized()
    if not started:
        gmsh_initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add(f"disc_{radius}_{size}")
        gmsh.model.occ.addDisk(0.0, 0.0, 0.0, radius, radius)
        gmsh.model.occ.synchronize()
        gmsh.option.setNumber("Mesh.RecombineAll", 1)
        gmsh.option.setNumber("Mesh.Algorithm", 8)
        gmsh.option.setNumber("Mesh.MeshSizeMin", size)
        gmsh.option.setNumber("Mesh.MeshSizeMax", size)
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
        gmsh.model.mesh.generate(2)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        types, _, conn = gmsh.model.mesh.getElements(2)
        gmsh.model.remove()
    finally:
        if not started:
            gmsh.finalize()
    if list(types) != [3]:
        raise SolverError(f"gmsh left non-quad elements (types {list(types)}) in a disc of radius "
                          f"{radius:g} mm at mesh size {size:g} mm; try another size")
    index = {int(t): k for k, t in enumerate(tags)}
    nodes = np.asarray(coords).reshape(-1, 3)[:, :2].copy()
    quads = np.array([index[int(t)] for t in conn[0]]).reshape(-1, 4)
    # counter-clockwise (positive area), which ccx and ABAQUS need
    x, y = nodes[quads, 0], nodes[quads, 1]
    area = 0.5 * (x * np.roll(y, -1, 1) - np.roll(x, -1, 1) * y).sum(1)
    quads[area < 0] = quads[area < 0][:, ::-1]
    # drop unused nodes (gmsh keeps geometry points)
    used = np.unique(quads)
    renum = -np.ones(len(nodes), int)
    renum[used] = np.arange(len(used))
    nodes, quads = nodes[used], renum[quads]
    # boundary faces: edges (face f joins local corners f-1, f) with both ends on the circle
    on = np.abs(np.hypot(nodes[:, 0], nodes[:, 1]) - radius) < 1e-6 * radius
    rows, angles = [], []
    for e, q in enumerate(quads):
        for f in range(4):
            a, b = q[f], q[(f + 1) % 4]
            if on[a] and on[b]:
                mid = 0.5 * (nodes[a] + nodes[b])
                rows.append((e, f + 1, 0))
                angles.append(math.atan2(mid[1], mid[0]))
    centre = int(np.argmin(np.hypot(nodes[:, 0], nodes[:, 1])))
    side = int(np.argmin(np.hypot(nodes[:, 0] - radius / 2, nodes[:, 1])))
    return DiscMesh(radius, nodes, quads, np.array(rows, int).reshape(-1, 3), np.array(angles), centre, side)


def mesh_particles(particles, size: float) -> ParticleMesh:
    """Translated copies of the disc templates, one per particle (``Particle`` sequence)."""
    discs = tuple(mesh_disc(float(p.radius), float(size)) for p in particles)
    nodes, quads, ns, es = [], [], [0], [0]
    for p, d in zip(particles, discs):
        quads.append(d.quads + ns[-1])
        nodes.append(d.nodes + np.asarray(p.centre))
        ns.append(ns[-1] + len(d.nodes))
        es.append(es[-1] + len(d.quads))
    return ParticleMesh(np.vstack(nodes), np.vstack(quads), np.array(ns), np.array(es), discs)
