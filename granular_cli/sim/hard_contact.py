"""Contacts with rigid hard discs: soft boundary node – hard circle, hard – hard.

Between two boundary nodes a hard circle would sink into the soft polygon by
r − √(r² − h²/4) (0.13 mm at 4 rings), and the polygon's chords lie inside the disc
by its sagitta (0.05 mm): a soft–hard contact that starts on a node is a hill-top the
hard disc rolls off, and a column of a dozen of them gives the packing millimetres of
travel at no load.  So the soft boundary also presses through ``samples`` points per
segment on the arc through its two nodes (``arc_samples``): each linear in the two
nodes and exactly on the disc's circle while the disc moves rigidly, sharing the
nodes' stiffness so the contact's stiffness per length is unchanged.

Gap of a point p and a circle (c, r) seen through the image shift s:
g = |p − c − s| − r.  With u the unit normal and d = |p − c − s|:
∂g/∂p = u, ∂²g/∂p² = (I − u⊗u)/d, and ∂g/∂c = ∂g/∂s = −u.  The Hessian is exact:
e'' ∇g⊗∇g + e' ∇²g.
"""

from __future__ import annotations

import numpy as np

from .contact_laws import smooth_penalty
from .evaluation import Evaluation, group_pattern
from .friction import FrictionalContacts, perp
from .kernels import pair_loop, sample_pair_loop
from .layout import Layout
from .space import PeriodicCell

__all__ = ["NodeCircleContact", "HardHardContact", "pair_terms", "arc_samples"]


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


_J = np.array([[0.0, -1.0], [1.0, 0.0]])      # a quarter turn counter-clockwise


def arc_samples(ring: np.ndarray, samples: int, rel_tol: float = 1e-6, box=None):
    """Sample points of a closed boundary ring (nb, 2) (reference, counter-clockwise):
    ``samples`` per segment at even steps of angle on the arc through its two nodes when the
    segment and its neighbours lie on one circle (a disc's rim) and, with ``box`` (x0, y0, x1,
    y1: a fixture's cavity), that arc lies inside it; at even steps along the chord otherwise
    (a trimmed piece's cut — also one spanned by a single segment, whose nodes and neighbours
    are all on the rim — and the segments next to its corners).
    Returns (segment start (k,), end (k,), Ma (k, 2, 2), Mb (k, 2, 2), chord weight of the
    end (k,)) with sample = Ma·A + Mb·B for the segment's nodes A, B in any configuration —
    exactly the arc point while the ring moves rigidly."""
    nb = len(ring)
    seg = np.arange(nb)
    A, B = ring, ring[(seg + 1) % nb]
    P, N = ring[(seg - 1) % nb], ring[(seg + 2) % nb]
    O, rho = _circumcircle(P, A, B)
    on = np.isfinite(rho) & (np.abs(np.linalg.norm(N - O, axis=1) - rho) <= rel_tol * np.where(np.isfinite(rho), rho, 1.0))
    t = np.arange(1, samples + 1) / (samples + 1)
    e = B - A
    l2 = np.einsum("ki,ki->k", e, e)
    thA = np.arctan2(A[:, 1] - O[:, 1], A[:, 0] - O[:, 0])
    dth = (np.arctan2(B[:, 1] - O[:, 1], B[:, 0] - O[:, 0]) - thA + np.pi) % (2 * np.pi) - np.pi
    ang = thA[:, None] + t[None, :] * dth[:, None]
    arc = O[:, None, :] + rho[:, None, None] * np.stack([np.cos(ang), np.sin(ang)], axis=-1)
    if box is not None:                                  # an arc beyond a wall is a cut
        x0, y0, x1, y1 = box
        tol = 1e-9 * max(x1 - x0, y1 - y0)
        inside = ((arc[..., 0] >= x0 - tol) & (arc[..., 0] <= x1 + tol)
                  & (arc[..., 1] >= y0 - tol) & (arc[..., 1] <= y1 + tol)).all(axis=1)
        on &= inside
    chord = A[:, None, :] + t[None, :, None] * e[:, None, :]
    S = np.where(on[:, None, None], arc, chord)                        # (nb, samples, 2)
    d = S - A[:, None, :]
    alpha = np.einsum("kti,ki->kt", d, e) / l2[:, None]
    beta = np.einsum("kti,ki->kt", d, e @ _J.T) / l2[:, None]
    I2 = np.eye(2)
    Ma = (1 - alpha)[..., None, None] * I2 - beta[..., None, None] * _J
    Mb = alpha[..., None, None] * I2 + beta[..., None, None] * _J
    a, b = np.repeat(seg, samples), np.repeat((seg + 1) % nb, samples)
    return a, b, Ma.reshape(-1, 2, 2), Mb.reshape(-1, 2, 2), alpha.ravel()


def _circumcircle(P, A, B):
    """Centres (k, 2) and radii (k,) of the circles through P, A, B (inf for collinear points)."""
    ax, ay = A[:, 0] - P[:, 0], A[:, 1] - P[:, 1]
    bx, by = B[:, 0] - P[:, 0], B[:, 1] - P[:, 1]
    den = 2.0 * (ax * by - ay * bx)
    scale = np.maximum(ax * ax + ay * ay, bx * bx + by * by)
    ok = np.abs(den) > 1e-9 * scale
    den = np.where(ok, den, 1.0)
    a2, b2 = ax * ax + ay * ay, bx * bx + by * by
    ux, uy = (by * a2 - ay * b2) / den, (ax * b2 - bx * a2) / den
    O = P + np.stack([ux, uy], axis=1)
    return O, np.where(ok, np.hypot(ux, uy), np.inf)


class NodeCircleContact:
    """Soft boundary nodes, and ``samples`` arc points per boundary segment, against rigid
    hard discs (effect ``contact``).  The stiffness ``k_node`` of a node is shared evenly by
    it and the samples of the segment after it."""

    name = "contact"
    hessian_with_gradient = True    # its Hessian costs next to nothing more: System keeps it with the gradient

    def __init__(self, layout: Layout, space: PeriodicCell, k_node: np.ndarray, margin: float, width: float,
                 samples: int = 0):
        self.layout, self.space, self.margin, self.width = layout, space, margin, width
        self.samples = samples if layout.n_soft and layout.n_hard else 0
        self.k_node = np.asarray(k_node, dtype=float) / (self.samples + 1)     # (nb,): one ring for all bodies
        self.p = self.q = np.zeros(0, dtype=int)
        self.n = np.zeros((0, 2), dtype=int)
        self.reach = self.k = np.zeros(0)
        # per soft body: its samples' segment nodes (global) and maps, from its reference ring
        self.sa = self.sb = self.sq = np.zeros(0, dtype=np.int64)
        self.sMa = self.sMb = np.zeros((0, 2, 2))
        self.sn = np.zeros((0, 2), dtype=int)
        self.sreach = self.sk = self.salpha = np.zeros(0)
        if self.samples:
            bn = layout.boundary_nodes()
            ref = layout.reference_points()
            box = (0.0, 0.0, space.width, space.height) if hasattr(space, "width") else None   # a fixture's cavity
            per = [arc_samples(ref[bn[b]], self.samples, box=box) for b in range(layout.n_soft)]
            self._body_a = np.array([bn[b][s[0]] for b, s in enumerate(per)])
            self._body_b = np.array([bn[b][s[1]] for b, s in enumerate(per)])
            self._body_Ma = np.array([s[2] for s in per])
            self._body_Mb = np.array([s[3] for s in per])
            self._body_alpha = np.array([s[4] for s in per])
            self._sample_k = np.repeat(self.k_node, self.samples)      # its segment's first node's share

    def refresh(self, x: np.ndarray, F_bar: np.ndarray) -> None:
        """Candidate (node or sample, hard disc, image) triples near contact, once per increment."""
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
        if not self.samples:
            return
        m = self._body_a.shape[1]
        self.sa, self.sb = self._body_a[i].ravel(), self._body_b[i].ravel()
        self.sMa, self.sMb = self._body_Ma[i].reshape(-1, 2, 2), self._body_Mb[i].reshape(-1, 2, 2)
        self.salpha = self._body_alpha[i].ravel()
        self.sq = np.repeat(L.hard_points()[h], m)
        self.sn = np.repeat(n, m, axis=0)
        self.sreach = np.repeat(L.hard_radii[h], m)
        self.sk = np.tile(self._sample_k, len(i))
        g = np.linalg.norm(self.sample_points(x) - x[self.sq] - self.space.shifts(F_bar, self.sn), axis=1) - self.sreach
        keep = g < self.margin
        for name in ("sa", "sb", "sMa", "sMb", "salpha", "sq", "sn", "sreach", "sk"):
            setattr(self, name, getattr(self, name)[keep])

    def hessian_hint(self):
        """(rows, cols): every Hessian entry the candidates can give until the next refresh
        (``System``'s pattern hint): a node's or sample's block with its disc."""
        r, c = group_pattern(np.column_stack([self.p, self.q]))
        if len(self.sa):
            rs, cs = group_pattern(np.column_stack([self.sa, self.sb, self.sq]))
            r, c = np.concatenate([r, rs]), np.concatenate([c, cs])
        return r, c

    def sample_points(self, x: np.ndarray) -> np.ndarray:
        """(k, 2) the current positions of the candidate samples."""
        return np.einsum("kij,kj->ki", self.sMa, x[self.sa]) + np.einsum("kij,kj->ki", self.sMb, x[self.sb])

    def evaluate(self, x: np.ndarray, F_bar: np.ndarray, order: int = 2) -> Evaluation:
        s = self.space.shifts(F_bar, self.n)
        E, grad, hess, dEds, _ = pair_terms(x, self.p, self.q, s, self.reach, self.k, self.width, 2 * len(x), order)
        virial = self.space.virial(dEds, self.n)
        if len(self.sa):
            xs = np.ascontiguousarray(x, dtype=float)
            Es, gs, rs, cs, vs, dEds_s, _ = sample_pair_loop(xs, self.sa, self.sb, self.sMa, self.sMb, self.sq,
                                                             np.ascontiguousarray(self.space.shifts(F_bar, self.sn), dtype=float),
                                                             self.sreach, self.sk, float(self.width), 2 * len(x), order)
            E, grad = E + Es, grad + gs
            if order >= 2 and len(vs):
                hess = (rs, cs, vs) if hess is None else tuple(np.concatenate(pair) for pair in zip(hess, (rs, cs, vs)))
            virial = virial + self.space.virial(dEds_s, self.sn)
        return Evaluation(E, grad, hess, virial)

    def frictional_contacts(self, x: np.ndarray, F_bar: np.ndarray) -> FrictionalContacts:
        """Node p on disc q, u from c to p: slip of the node over the disc's material point
        under it, t·(Δp − Δc − Δs) − (d/r) Δ(rφ), t = perp(u), d = |p − c − s| (the lever is
        the node's own distance, so a rigid rotation of both does not slip even while the
        node is pressed in).  A sample slips as the chord point under it, (1 − α)Δa + αΔb
        for Δp, with that point's lever (chord − c)·u, so rigid motions still slip nothing; the
        arc's bulge (≤ the sagitta h²/8R) is left out of its slip when the soft disc turns alone."""
        lam, u, d, act = _normal_forces(x, self.p, self.q, self.space.shifts(F_bar, self.n), self.reach, self.k,
                                        self.width)
        m = int(act.sum())
        # per pressing contact: (λ, u, lever, first point, its weight, second point (−1: none), its weight, disc, image, r)
        parts = [(lam, u, d, self.p[act], np.ones(m), np.full(m, -1), np.zeros(m), self.q[act], self.n[act],
                  self.reach[act])]
        if len(self.sa):
            shift = self.space.shifts(F_bar, self.sn)
            ls, us, _, acts = _normal_forces_at(self.sample_points(x), x, self.sq, shift, self.sreach, self.sk,
                                                self.width)
            al = self.salpha[acts]
            chord = (1.0 - al)[:, None] * x[self.sa[acts]] + al[:, None] * x[self.sb[acts]]
            ds = np.einsum("ki,ki->k", chord - x[self.sq[acts]] - shift[acts], us)   # the chord point's lever
            parts.append((ls, us, ds, self.sa[acts], 1.0 - al, self.sb[acts], al, self.sq[acts], self.sn[acts],
                          self.sreach[acts]))
        lam, u, d, pa, wa, pb, wb, qq, nn, reach = (np.concatenate(c) for c in zip(*parts))
        rot = self.layout.rotation_points()[qq - self.layout.n_soft_nodes]
        return FrictionalContacts.build(lam, perp(u), [(pa, wa), (pb, wb), (qq, -1.0)], [(rot, -d / reach)], nn)


class HardHardContact:
    """Rigid hard disc against rigid hard disc (effect ``contact``)."""

    name = "contact"
    hessian_with_gradient = True    # its Hessian costs next to nothing more: System keeps it with the gradient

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

    def hessian_hint(self):
        """(rows, cols): the candidate pairs' blocks (``System``'s pattern hint)."""
        return group_pattern(np.column_stack([self.p, self.q]))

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
    return _normal_forces_at(x[p], x, q, shift, reach, k, width)


def _normal_forces_at(xp, x, q, shift, reach, k, width):
    """``_normal_forces`` for points at xp (m, 2)."""
    d = xp - x[q] - shift
    dist = np.linalg.norm(d, axis=1)
    _, de, _ = smooth_penalty(dist - reach, k, width)
    act = de < 0.0
    return -de[act], d[act] / np.maximum(dist[act], 1e-300)[:, None], dist[act], act
