"""Contacts with rigid hard discs: soft boundary node – hard circle, hard – hard.

Gap of a point p and a circle (c, r) seen through the image shift s:
g = |p − c − s| − r.  With u the unit normal and d = |p − c − s|:
∂g/∂p = u, ∂²g/∂p² = (I − u⊗u)/d, and ∂g/∂c = ∂g/∂s = −u.  The Hessian is exact:
e'' ∇g⊗∇g + e' ∇²g.
"""

from __future__ import annotations

import numpy as np

from .contact_laws import smooth_penalty
from .evaluation import Evaluation
from .friction import FrictionalContacts, perp
from .kernels import pair_loop
from .layout import Layout
from .space import PeriodicCell

__all__ = ["NodeCircleContact", "HardHardContact", "pair_terms"]


def pair_terms(x: np.ndarray, p: np.ndarray, q: np.ndarray, shift: np.ndarray, reach: np.ndarray,
               k: np.ndarray, width: float, n_dof: int, order: int):
    """Penalty between points p and circle centres q (images shifted) with gap |Δ| − reach.

    Returns energy, grad, hess triplets, ∂E/∂s (k, 2) and the gaps (k,) — compiled
    (``kernels.pair_loop``), one pair at a time.
    """
    E, grad, rows, cols, vals, dEds, g = pair_loop(np.ascontiguousarray(x, dtype=float), np.asarray(p, dtype=np.int64),
                                                   np.asarray(q, dtype=np.int64), np.ascontiguousarray(shift, dtype=float),
                                                   np.asarray(reach, dtype=float), np.asarray(k, dtype=float),
                                                   float(width), n_dof, order)
    hess = (rows, cols, vals) if order >= 2 and len(vals) else None
    return E, grad, hess, dEds, g


class NodeCircleContact:
    """Soft boundary nodes against rigid hard discs (effect ``contact``)."""

    name = "contact"

    def __init__(self, layout: Layout, space: PeriodicCell, k_node: np.ndarray, margin: float, width: float):
        self.layout, self.space, self.k_node, self.margin, self.width = layout, space, k_node, margin, width
        self.p = self.q = np.zeros(0, dtype=int)
        self.n = np.zeros((0, 2), dtype=int)
        self.reach = self.k = np.zeros(0)

    def refresh(self, x: np.ndarray, F_bar: np.ndarray) -> None:
        """Candidate (node, hard disc, image) triples near contact, once per increment."""
        L = self.layout
        if L.n_hard == 0 or L.n_soft == 0:
            return
        cs = x[L.centre_nodes()]
        ch = x[L.hard_points()]
        i, h, n = self.space.candidates(F_bar, cs, L.soft_radii * 1.05, ch, L.hard_radii, self.margin, same=False)
        bn = L.boundary_nodes()
        nb = bn.shape[1]
        self.p = bn[i].ravel()
        self.q = np.repeat(L.hard_points()[h], nb)
        self.n = np.repeat(n, nb, axis=0)
        self.reach = np.repeat(L.hard_radii[h], nb)
        self.k = np.tile(self.k_node, len(i))
        # keep the nodes that can reach the disc within this increment
        s = self.space.shifts(F_bar, self.n)
        g = np.linalg.norm(x[self.p] - x[self.q] - s, axis=1) - self.reach
        keep = g < self.margin
        self.p, self.q, self.n, self.reach, self.k = self.p[keep], self.q[keep], self.n[keep], self.reach[keep], self.k[keep]

    def evaluate(self, x: np.ndarray, F_bar: np.ndarray, order: int = 2) -> Evaluation:
        s = self.space.shifts(F_bar, self.n)
        E, grad, hess, dEds, _ = pair_terms(x, self.p, self.q, s, self.reach, self.k, self.width, 2 * len(x), order)
        return Evaluation(E, grad, hess, self.space.virial(dEds, self.n))

    def frictional_contacts(self, x: np.ndarray, F_bar: np.ndarray) -> FrictionalContacts:
        """Node p on disc q, u from c to p: slip of the node over the disc's material point
        under it, t·(Δp − Δc − Δs) − (d/r) Δ(rφ), t = perp(u), d = |p − c − s| (the lever is
        the node's own distance, so a rigid rotation of both does not slip even while the
        node is pressed in)."""
        lam, u, d, act = _normal_forces(x, self.p, self.q, self.space.shifts(F_bar, self.n), self.reach, self.k,
                                        self.width)
        rot = self.layout.rotation_points()[self.q[act] - self.layout.n_soft_nodes]
        return FrictionalContacts.build(lam, perp(u), [(self.p[act], 1.0), (self.q[act], -1.0)],
                                        [(rot, -d / self.reach[act])], self.n[act])


class HardHardContact:
    """Rigid hard disc against rigid hard disc (effect ``contact``)."""

    name = "contact"

    def __init__(self, layout: Layout, space: PeriodicCell, k: float, margin: float, width: float):
        self.layout, self.space, self.kk, self.margin, self.width = layout, space, k, margin, width
        self.p = self.q = np.zeros(0, dtype=int)
        self.n = np.zeros((0, 2), dtype=int)
        self.reach = np.zeros(0)

    def refresh(self, x: np.ndarray, F_bar: np.ndarray) -> None:
        L = self.layout
        if L.n_hard == 0:
            return
        ch = x[L.hard_points()]
        i, j, n = self.space.candidates(F_bar, ch, L.hard_radii, ch, L.hard_radii, self.margin, same=True)
        hp = L.hard_points()
        self.p, self.q, self.n = hp[i], hp[j], n
        self.reach = L.hard_radii[i] + L.hard_radii[j]

    def evaluate(self, x: np.ndarray, F_bar: np.ndarray, order: int = 2) -> Evaluation:
        s = self.space.shifts(F_bar, self.n)
        E, grad, hess, dEds, _ = pair_terms(x, self.p, self.q, s, self.reach,
                                            np.full(len(self.p), self.kk), self.width, 2 * len(x), order)
        return Evaluation(E, grad, hess, self.space.virial(dEds, self.n))

    def frictional_contacts(self, x: np.ndarray, F_bar: np.ndarray) -> FrictionalContacts:
        """Discs p and q (u from q to p, centres d apart): slip t·(Δc_p − Δc_q − Δs) −
        (d/(r_p + r_q)) (Δ(r_p φ_p) + Δ(r_q φ_q)) — the levers scaled to the centre distance,
        so a rigid rotation of the pair does not slip while they overlap."""
        lam, u, d, act = _normal_forces(x, self.p, self.q, self.space.shifts(F_bar, self.n), self.reach,
                                        np.full(len(self.p), self.kk), self.width)
        rot, ns = self.layout.rotation_points(), self.layout.n_soft_nodes
        lever = -d / self.reach[act]
        return FrictionalContacts.build(lam, perp(u), [(self.p[act], 1.0), (self.q[act], -1.0)],
                                        [(rot[self.p[act] - ns], lever), (rot[self.q[act] - ns], lever)], self.n[act])


def _normal_forces(x, p, q, shift, reach, k, width):
    """(λ (m,) N/mm, unit normals u (m, 2) from q to p, distances (m,), mask of the m pairs pressing)."""
    d = x[p] - x[q] - shift
    dist = np.linalg.norm(d, axis=1)
    _, de, _ = smooth_penalty(dist - reach, k, width)
    act = de < 0.0
    return -de[act], d[act] / np.maximum(dist[act], 1e-300)[:, None], dist[act], act
