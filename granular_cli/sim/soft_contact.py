"""Soft–soft contact: boundary node against the boundary polygon of another soft disc.

One pass over ordered body pairs (i, j, n) — nodes of i against segments of the image
of j, and nodes of j against segments of i through (j, i, −n) — so the law is
symmetric ("two-pass node-to-segment").  A node is in contact when it lies inside
the target polygon (crossing number) and less than ``depth`` from its boundary; its
gap is minus the distance to the nearest boundary point, which lies on a segment
(g = (q − a)·ν, ν the outward normal) or at a vertex (g = −|q − v|).  That gap is
continuous, so the penalty energy is C¹.

The Hessian is exact, e''∇g⊗∇g + e'∇²g: the curvature term carries the tangential
(sliding) stiffness f/h, of the order of the soft discs' own stiffness once the
contact pressure is of order G0, and Newton stalls without it.
"""

from __future__ import annotations

import numpy as np

from .contact_laws import smooth_penalty
from .evaluation import Evaluation, block_triplets, point_dofs
from .friction import FrictionalContacts
from .kernels import nearest_boundary_point, segment_contact_loop
from .layout import Layout
from .space import PeriodicCell

__all__ = ["NodeSegmentContact"]


class NodeSegmentContact:
    """Soft boundary nodes against other soft discs' boundaries (effect ``contact``).

    k_node : (nb,) stiffness per boundary node of the ring, the same in every body, or
    (n_soft, nb) per body and node (meshed hard discs: their own material's scale)."""

    name = "contact"
    hessian_with_gradient = True    # its Hessian costs next to nothing more: System keeps it with the gradient

    def __init__(self, layout: Layout, space: PeriodicCell, k_node: np.ndarray, margin: float, depth: float,
                 width: float):
        self.layout, self.space, self.k_node, self.width = layout, space, k_node, width
        self.margin, self.depth = margin, depth
        self.bn = layout.boundary_nodes()
        self.rows_p = np.zeros(0, dtype=int)
        self.rows_j = np.zeros(0, dtype=int)
        self.rows_n = np.zeros((0, 2), dtype=int)
        self.rows_k = np.zeros(0)

    def refresh(self, x: np.ndarray, F_bar: np.ndarray) -> None:
        L = self.layout
        if L.n_soft == 0:
            return
        cs = x[L.centre_nodes()]
        r = L.soft_radii * 1.05
        i, j, n = self.space.candidates(F_bar, cs, r, cs, r, self.margin, same=True, ordered=True)
        nb = self.bn.shape[1]
        p = self.bn[i].ravel()
        jj = np.repeat(j, nb)
        nn = np.repeat(n, nb, axis=0)
        kk = self.k_node[i].ravel() if np.ndim(self.k_node) == 2 else np.tile(self.k_node, len(i))
        s = self.space.shifts(F_bar, nn)
        dist = np.linalg.norm(x[p] - s - x[L.centre_nodes()[jj]], axis=1)
        keep = dist < L.soft_radii[jj] * 1.05 + self.margin
        self.rows_p, self.rows_j, self.rows_n, self.rows_k = p[keep], jj[keep], nn[keep], kk[keep]

    def _active(self, x: np.ndarray, F_bar: np.ndarray):
        """(in contact (R,), node in the target's frame q (R, 2), nearest segment's ends ia, ib
        and parameter t) of every candidate row — compiled (``kernels.nearest_boundary_point``)."""
        s = self.space.shifts(F_bar, self.rows_n)
        inside, q, ia, ib, t, dist = nearest_boundary_point(np.ascontiguousarray(x, dtype=float), self.rows_p,
                                                            np.ascontiguousarray(s, dtype=float), self.bn, self.rows_j)
        return inside & (dist < self.depth), q, ia, ib, t

    def frictional_contacts(self, x: np.ndarray, F_bar: np.ndarray) -> FrictionalContacts:
        """Node p on segment (a, b) at its nearest point a + t(b − a): slip along the segment,
        τ·(Δp − Δs − (1 − t)Δa − tΔb), τ = (b − a)/|b − a|."""
        if len(self.rows_p) == 0:
            return FrictionalContacts.empty()
        act, q, ia, ib, t = self._active(x, F_bar)
        q, ia, ib, t = q[act], ia[act], ib[act], t[act]
        a, b = x[ia], x[ib]
        e = b - a
        tau = e / np.linalg.norm(e, axis=1)[:, None]
        c = a + t[:, None] * e
        inside_gap = -np.linalg.norm(q - c, axis=1)            # the node is inside the target: g ≤ 0
        _, de, _ = smooth_penalty(inside_gap, self.rows_k[act], self.width)
        press = de < 0.0
        p, n = self.rows_p[act][press], self.rows_n[act][press]
        t = t[press]
        return FrictionalContacts.build(-de[press], tau[press], [(p, 1.0), (ia[press], -(1.0 - t)), (ib[press], -t)],
                                        [], n)

    def evaluate(self, x: np.ndarray, F_bar: np.ndarray, order: int = 2) -> Evaluation:
        """The compiled loop over the candidate rows (``kernels.segment_contact_loop``)."""
        n_dof = 2 * len(x)
        if len(self.rows_p) == 0:
            return Evaluation(0.0, np.zeros(n_dof), None, np.zeros((2, 2)))
        s = self.space.shifts(F_bar, self.rows_n)
        E, grad, hr, hc, hv, dEds, act = segment_contact_loop(
            np.ascontiguousarray(x, dtype=float), self.rows_p, np.ascontiguousarray(s, dtype=float), self.bn,
            self.rows_j, np.ascontiguousarray(self.rows_k, dtype=float), float(self.depth), float(self.width), n_dof,
            order)
        hess = (hr, hc, hv) if order >= 2 and len(act) else None
        return Evaluation(float(E), grad, hess, self.space.virial(dEds, self.rows_n[act]) if len(act) else np.zeros((2, 2)))

    def reference_evaluate(self, x: np.ndarray, F_bar: np.ndarray, order: int = 2) -> Evaluation:
        """``evaluate`` with numpy over all rows at once: the compiled loop's reference."""
        n_dof = 2 * len(x)
        grad = np.zeros(n_dof)
        if len(self.rows_p) == 0:
            return Evaluation(0.0, grad, None, np.zeros((2, 2)))
        act, q, ia, ib, t = self._active(x, F_bar)
        if not act.any():
            return Evaluation(0.0, grad, None, np.zeros((2, 2)))
        q, ia, ib, t = q[act], ia[act], ib[act], t[act]
        p, kp, n = self.rows_p[act], self.rows_k[act], self.rows_n[act]
        a, b = x[ia], x[ib]
        m = len(p)
        dg = np.zeros((m, 3, 2))                                # ∂g/∂(p, a, b)
        g = np.zeros(m)
        edge = (t > 0.0) & (t < 1.0)
        # on a segment: g = (q − a)·ν, ν = (e_y, −e_x)/l (outward for a CCW boundary)
        e = b[edge] - a[edge]
        l = np.linalg.norm(e, axis=1)
        nu = np.column_stack([e[:, 1], -e[:, 0]]) / l[:, None]
        wv = q[edge] - a[edge]
        ge = np.einsum("ki,ki->k", wv, nu)
        dge = np.column_stack([-wv[:, 1], wv[:, 0]]) / l[:, None] - (ge / l**2)[:, None] * e
        g[edge] = ge
        dg[edge, 0] = nu
        dg[edge, 1] = -nu - dge
        dg[edge, 2] = dge
        # at a vertex: g = −|q − v|
        vert = ~edge
        if vert.any():
            v = np.where((t[vert] <= 0.0)[:, None], a[vert], b[vert])
            dv = q[vert] - v
            dl = np.maximum(np.linalg.norm(dv, axis=1), 1e-300)
            u = dv / dl[:, None]
            g[vert] = -dl
            dg[vert, 0] = -u
            at_a = t[vert] <= 0.0
            dg[np.flatnonzero(vert)[at_a], 1] = u[at_a]
            dg[np.flatnonzero(vert)[~at_a], 2] = u[~at_a]
        en, de, d2e = smooth_penalty(g, kp, self.width)
        d2g = _gap_curvature(m, edge, vert, t, wv, e, l, nu, ge, dge, q, a, b) if order >= 2 else None
        dofs = point_dofs(np.column_stack([p, ia, ib]))         # (m, 6)
        ge6 = de[:, None] * dg.reshape(m, 6)
        grad = np.bincount(dofs.ravel(), weights=ge6.ravel(), minlength=n_dof)
        hess = None
        if order >= 2:
            d6 = dg.reshape(m, 6)
            K = d2e[:, None, None] * np.einsum("ki,kj->kij", d6, d6) + de[:, None, None] * d2g
            hess = block_triplets(dofs, K)
        dEds = -ge6[:, :2]                                      # q = x_p − s
        return Evaluation(float(en.sum()), grad, hess, self.space.virial(dEds, n))


_J = np.array([[0.0, 1.0], [-1.0, 0.0]])
# (w, e) = T (p, a, b) with w = p − a, e = b − a
_T = np.array([[1, 0, -1, 0, 0, 0], [0, 1, 0, -1, 0, 0], [0, 0, -1, 0, 1, 0], [0, 0, 0, -1, 0, 1]], dtype=float)
_TV = np.array([[1, 0, -1, 0], [0, 1, 0, -1]], dtype=float)     # d = p − v


def _gap_curvature(m, edge, vert, t, wv, e, l, nu, g, gam, q, a, b):
    """∇²g (m, 6, 6) over (p, a, b).  On a segment, with ê = e/l, γ = ∂g/∂e:
    ∂²g/∂w∂e = (J − ν⊗ê)/l,  ∂²g/∂e² = −(γ⊗ê + ê⊗γ)/l − g(I − ê⊗ê)/l²;  at a vertex
    g = −|d|: ∂²g/∂d² = −(I − u⊗u)/|d|."""
    H = np.zeros((m, 6, 6))
    if edge.any():
        eh = e / l[:, None]
        Mwe = (_J[None] - np.einsum("ki,kj->kij", nu, eh)) / l[:, None, None]
        Mee = (-(np.einsum("ki,kj->kij", gam, eh) + np.einsum("ki,kj->kij", eh, gam)) / l[:, None, None]
               - (g / l**2)[:, None, None] * (np.eye(2)[None] - np.einsum("ki,kj->kij", eh, eh)))
        Hwe = np.zeros((len(l), 4, 4))
        Hwe[:, :2, 2:] = Mwe
        Hwe[:, 2:, :2] = np.swapaxes(Mwe, 1, 2)
        Hwe[:, 2:, 2:] = Mee
        H[edge] = _T.T @ Hwe @ _T
    if vert.any():
        iv = np.flatnonzero(vert)
        at_a = t[vert] <= 0.0
        v = np.where(at_a[:, None], a[vert], b[vert])
        d = q[vert] - v
        dl = np.maximum(np.linalg.norm(d, axis=1), 1e-300)
        u = d / dl[:, None]
        Hd = -(np.eye(2)[None] - np.einsum("ki,kj->kij", u, u)) / dl[:, None, None]
        H4 = _TV.T @ Hd @ _TV                                    # over (p, v)
        for sel, col in ((at_a, 2), (~at_a, 4)):
            k = iv[sel]
            idx = np.array([0, 1, col, col + 1])
            H[np.ix_(k, idx, idx)] = H4[sel]
    return H
