"""The fixture's walls (effect ``walls``): four planes, penalty in the gap.

Left x = 0, right x = W0 and bottom y = 0 are fixed; the top wall (the plate) is at
y_p = F̄₂₂ H0 (``fixture_space.FixtureSpace.plate``), moved down by displacement control.
Gaps, positive when free:

    soft boundary node p:  g = p_x,  W0 − p_x,  p_y,  y_p − p_y
    hard disc (c, r):      the same with c, minus r

Each gap is linear in the positions, so E = Σ e(g) (``contact_laws.smooth_penalty``)
has ∂E/∂x = e'(g) ν and ∂²E/∂x² = e''(g) ν⊗ν (ν the wall's inward normal) — exact,
no curvature term.  The plate's share of ∂W/∂F̄: ∂E/∂F̄₂₂ = H0 Σ_top e'(g), which the
fixture space turns into σ_eng (its module docstring).  Wall friction (μ_wall > 0) is the
``friction`` piece's, through ``frictional_contacts``.
"""

from __future__ import annotations

import numpy as np

from .contact_laws import smooth_penalty
from .evaluation import Evaluation
from .friction import FrictionalContacts
from .fixture_space import FixtureSpace
from .kernels import wall_loop
from .layout import Layout

__all__ = ["Walls", "WALLS"]

#: wall order: (axis of the gap, sign of the inward normal); the plate is the last one
WALLS = (("left", 0, +1.0), ("right", 0, -1.0), ("bottom", 1, +1.0), ("top", 1, -1.0))


class Walls:
    """Soft boundary nodes and hard discs against the four walls of ``space``.

    k_soft : (n_soft, nb) or scalar, N/mm per mm (per boundary node); k_hard : scalar;
    width : the smoothing width of the law (mm)."""

    name = "walls"
    hessian_with_gradient = True    # its Hessian costs next to nothing more: System keeps it with the gradient

    def __init__(self, layout: Layout, space: FixtureSpace, k_soft, k_hard: float, width: float):
        self.layout, self.space, self.width = layout, space, width
        bn = layout.boundary_nodes()
        hp = layout.hard_points()
        self.points = np.concatenate([bn.ravel(), hp])
        self.reach = np.concatenate([np.zeros(bn.size), layout.hard_radii])
        self.k = np.concatenate([np.broadcast_to(np.asarray(k_soft, dtype=float), bn.shape).ravel(),
                                 np.full(len(hp), float(k_hard))])
        rot = layout.rotation_points()
        self.rot = np.concatenate([np.full(bn.size, -1, dtype=np.int64), rot])   # −1: a soft node, no rotation

    def gaps(self, x: np.ndarray, F_bar: np.ndarray) -> np.ndarray:
        """(4, k) gaps (mm) of every boundary node and hard disc to each wall (``WALLS`` order)."""
        p = x[self.points]
        W, top = self.space.width, self.space.plate(F_bar)
        return np.stack([p[:, 0], W - p[:, 0], p[:, 1], top - p[:, 1]]) - self.reach[None, :]

    def normal_forces(self, x: np.ndarray, F_bar: np.ndarray) -> np.ndarray:
        """(4, k) normal force (N/mm of thickness, ≥ 0) of every boundary node and hard disc on
        each wall (``WALLS`` order): −e'(gap) of the contact law."""
        _, de, _ = smooth_penalty(self.gaps(x, F_bar).ravel(), np.tile(self.k, 4), self.width)
        return -de.reshape(4, -1)

    def plate_force(self, x: np.ndarray, F_bar: np.ndarray) -> float:
        """f_plate (N/mm of thickness): the force the specimen pushes the plate up with (≥ 0)."""
        return float(self.normal_forces(x, F_bar)[3].sum())

    def frictional_contacts(self, x: np.ndarray, F_bar: np.ndarray) -> FrictionalContacts:
        """Slip along the wall, t = perp(ν) (ν its inward normal): t·Δp for a soft node,
        t·Δc − Δ(rφ) for a hard disc (its rim point on the wall turns with it)."""
        lam = self.normal_forces(x, F_bar)
        sets = []
        for w, (_, axis, sign) in enumerate(WALLS):
            act = lam[w] > 0.0
            nu = np.zeros(2)
            nu[axis] = sign
            t = np.broadcast_to(np.array([-nu[1], nu[0]]), (int(act.sum()), 2))
            rot = self.rot[act]
            sets.append(FrictionalContacts.build(lam[w, act], t, [(self.points[act], 1.0)],
                                                 [(rot, -1.0)],          # a soft node's −1 slot is empty
                                                 np.zeros((int(act.sum()), 2), dtype=np.int64)))
        return FrictionalContacts.concat(sets)

    def evaluate(self, x: np.ndarray, F_bar: np.ndarray, order: int = 2) -> Evaluation:
        """Compiled (``kernels.wall_loop``); ``reference_evaluate`` is the numpy form."""
        E, grad, r, v, plate = wall_loop(np.ascontiguousarray(x, dtype=float), self.points, self.reach, self.k,
                                         float(self.width), float(self.space.width), float(self.space.plate(F_bar)),
                                         2 * len(x), order)
        dW_dF = np.zeros((2, 2))
        dW_dF[1, 1] = self.space.height * plate                # ∂g_top/∂F̄₂₂ = H0
        return Evaluation(E, grad, (r, r, v) if order >= 2 and len(r) else None, dW_dF)

    def reference_evaluate(self, x: np.ndarray, F_bar: np.ndarray, order: int = 2) -> Evaluation:
        n_dof = 2 * len(x)
        g = self.gaps(x, F_bar)
        e, de, d2e = smooth_penalty(g.ravel(), np.tile(self.k, 4), self.width)
        e, de, d2e = e.reshape(4, -1), de.reshape(4, -1), d2e.reshape(4, -1)
        grad = np.zeros(n_dof)
        rows, vals = [], []
        for w, (_, axis, sign) in enumerate(WALLS):
            act = de[w] != 0.0
            if not act.any():
                continue
            dof = 2 * self.points[act] + axis
            np.add.at(grad, dof, sign * de[w, act])
            if order >= 2:
                rows.append(dof)
                vals.append(d2e[w, act])         # ν⊗ν has the single entry sign² = 1
        hess = None
        if order >= 2 and rows:
            r = np.concatenate(rows)
            hess = (r, r, np.concatenate(vals))
        dW_dF = np.zeros((2, 2))
        dW_dF[1, 1] = self.space.height * float(de[3].sum())   # ∂g_top/∂F̄₂₂ = H0
        return Evaluation(float(e.sum()), grad, hess, dW_dF)
