"""Degrees of freedom of a scene: soft-disc nodes, then hard-disc centres (mm, current).

Soft discs are FE meshes (2 dof per node); hard discs are rigid and, frictionless,
need only their centre (2 dof) — their rotation does no work.  With friction
(``rotations``) each hard disc also turns: one more point per disc, after all the
centres, whose x is the arc length r·φ (mm) its rim has turned through and whose y is
pinned — the positions stay an (n_points, 2) array and rotations never map affinely.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .mesh import DiscMesh

__all__ = ["Layout"]


@dataclass(frozen=True)
class Layout:
    """mesh : the reference disc mesh (unit-free, one per soft radius class, here one);
    soft_centres : (ns, 2) mm; soft_radii : (ns,) mm; hard_centres : (nh, 2) mm;
    hard_radii : (nh,) mm.  Node q of soft body b is global node b·n_mesh + q; hard disc
    h is global point n_soft_nodes + h.  Per-body meshes are the reference mesh scaled
    by the body's radius (so radius scatter keeps the topology), unless ``soft_reference``
    (n_soft_nodes, 2) mm gives every soft node's reference position (trimmed pieces of a
    fixture, ``piece_mesh``: same topology, node 0 the piece centroid); then
    ``soft_centres`` are the node-0 positions and ``soft_radii`` each body's bounding
    radius about node 0 (what the contact candidate searches need)."""

    mesh: DiscMesh
    soft_centres: np.ndarray
    soft_radii: np.ndarray
    hard_centres: np.ndarray
    hard_radii: np.ndarray
    soft_reference: np.ndarray | None = None
    rotations: bool = False
    hard_bodies: int = 0

    # ``hard_bodies`` > 0 (effect ``deformable-hard``): the hard discs are meshed — the last
    # ``hard_bodies`` soft bodies, with ``hard_centres`` / ``hard_radii`` empty.  The
    # observables read the hard discs through ``hard_disc_points`` / ``hard_disc_radii``
    # either way.

    def __post_init__(self):
        if self.hard_bodies and len(self.hard_centres):
            raise ValueError("a layout's hard discs are rigid or meshed, not both")

    @property
    def n_mesh(self) -> int:
        return len(self.mesh.nodes)

    @property
    def n_soft(self) -> int:
        return len(self.soft_centres)

    @property
    def n_hard(self) -> int:
        return len(self.hard_centres)

    @property
    def n_soft_nodes(self) -> int:
        return self.n_soft * self.n_mesh

    @property
    def n_rot(self) -> int:
        return self.n_hard if self.rotations else 0

    @property
    def n_geometric(self) -> int:
        """Points that are positions (soft nodes and hard centres): the ones F̄ maps."""
        return self.n_soft_nodes + self.n_hard

    @property
    def n_points(self) -> int:
        return self.n_soft_nodes + self.n_hard + self.n_rot

    @property
    def n_dof(self) -> int:
        return 2 * self.n_points

    def reference_points(self) -> np.ndarray:
        """(n_points, 2) undeformed positions, mm."""
        rot = np.zeros((self.n_rot, 2))
        if self.soft_reference is not None:
            return np.vstack([self.soft_reference, self.hard_centres, rot])
        unit = self.mesh.nodes / np.linalg.norm(self.mesh.nodes[self.mesh.boundary[0]])
        soft = (self.soft_centres[:, None, :] + self.soft_radii[:, None, None] * unit[None]).reshape(-1, 2)
        return np.vstack([soft, self.hard_centres, rot])

    def body_nodes(self, b: int) -> np.ndarray:
        return b * self.n_mesh + np.arange(self.n_mesh)

    def boundary_nodes(self) -> np.ndarray:
        """(ns, nb) global indices of each soft body's boundary ring (CCW)."""
        return np.arange(self.n_soft)[:, None] * self.n_mesh + self.mesh.boundary[None, :]

    def centre_nodes(self) -> np.ndarray:
        """(ns,) global index of each soft body's centre node (node 0 of the mesh)."""
        return np.arange(self.n_soft) * self.n_mesh

    def hard_points(self) -> np.ndarray:
        """(n_hard,) global point index of each rigid hard disc's centre."""
        return self.n_soft_nodes + np.arange(self.n_hard)

    @property
    def n_hard_discs(self) -> int:
        """Hard discs, rigid or meshed."""
        return self.hard_bodies or self.n_hard

    def hard_disc_points(self) -> np.ndarray:
        """(n_hard_discs,) the point that stands for each hard disc's centre: a rigid disc's
        centre, or a meshed one's centre node."""
        if self.hard_bodies:
            return self.centre_nodes()[self.n_soft - self.hard_bodies:]
        return self.hard_points()

    @property
    def hard_disc_radii(self) -> np.ndarray:
        """(n_hard_discs,) mm, rigid or meshed."""
        return self.soft_radii[self.n_soft - self.hard_bodies:] if self.hard_bodies else self.hard_radii

    @property
    def n_soft_bodies(self) -> int:
        """Meshed bodies of the soft material (the meshed hard discs are the others)."""
        return self.n_soft - self.hard_bodies

    def rotation_points(self) -> np.ndarray:
        """(n_hard,) global point index of each hard disc's rotation (−1 without ``rotations``)."""
        if not self.rotations:
            return np.full(self.n_hard, -1, dtype=np.int64)
        return self.n_soft_nodes + self.n_hard + np.arange(self.n_hard)
