"""Coulomb friction as an incremental potential (effect ``friction``, only where μ > 0).

Quasi-static friction is path dependent, so it cannot be an energy of the positions
alone; over one increment it can.  The normal force λ, the tangent t and the material
points of every pressing contact are *lagged*: taken from the converged state x⁰ at the
start of the increment (``anchor``).  The slip of contact k over the increment is then
linear in the positions,

    u_k = t_k · (Σ_j w_kj Δx_{P_kj} − Δs_k) + Σ_j v_kj Δ(rφ)_{R_kj},    Δ = (·) − (·)⁰,

(``FrictionalContacts``: up to three translating points P with weights w — node, disc
centre, segment ends —, up to two rotating hard discs R with weights v, and the image
shift s = F̄ L0 n of a periodic neighbour), and the frictional work is

    D = Σ_k μ_k λ_k H_ε(u_k),   H_ε(u) = u²/(2ε) for |u| ≤ ε,  |u| − ε/2 beyond

— a convex (Huber) regularisation of μλ|u|: slip below ε is elastic stick with stiffness
μλ/ε, larger slip costs the Coulomb force μλ.  D is added to the energy Newton
minimises, its gradient is the friction force (|f_t| ≤ μλ exactly), its Hessian
μλ H_ε'' ∇u⊗∇u is exact and positive semi-definite.  ε = h / penalty, the penetration
a soft node takes under a force G0·h (the soft contact's onset width at smoothing 1).  Limits, stated: λ and t are those of the increment's start (a
contact that closes within an increment gets its friction from the next one, unless the
scene asks for friction passes, below), and a
stuck contact carries over no tangential spring from one increment to the next — under
a steady tangential load it creeps by at most ε per increment.  The contacts are read
through the pieces' candidate lists as they stand (``System.anchor``).  The first
increment, from the stress-free start whose contacts are tangent, has none (``at_rest``):
reading them there gives contacts with jitter-level λ (≈ 1e-4–1e-2 N/mm: the seeded
jitter pushes a body into its neighbour or a wall by ~1e-3 mm) that moved the RMS error
against CalculiX's unit cell by 0.1 point (10.0 against 9.9 %) but cost the first
increment 40–190 Newton iterations; on the specimen, whose walls read their gaps
directly (no candidate list), they cost 87–174 iterations against 40–46 (seventh
session).  Hard discs turn when there is friction
(``Layout.rotations``).

Friction passes (ninth session; ``SceneResolution.friction_passes``): a converged increment
x⁰ → x¹ is solved again from x¹ with λ, t and the contacts lagged from x¹ and the slip still
from x⁰ — one step of the fixed point whose limit is friction with the normal forces of the
increment's end (implicit Coulomb friction; incremental-potential contact codes lag it the
same way).  A rearranging specimen closes many contacts within one increment whatever its
size (a snap), and the start's lag leaves them frictionless there; a pass gives them their
friction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .evaluation import Evaluation, block_triplets, group_pattern
from .kernels import friction_loop, friction_slip, turn_sweeps

__all__ = ["Friction", "FrictionalContacts", "huber", "perp"]


def perp(u: np.ndarray) -> np.ndarray:
    """(k, 2) vectors turned by +90°: ẑ × u."""
    return np.column_stack([-u[:, 1], u[:, 0]])


def huber(u: np.ndarray, eps: float):
    """H_ε(u), H', H'' for arrays u (mm); ε > 0."""
    a = np.abs(u)
    stick = a <= eps
    H = np.where(stick, 0.5 * u * u / eps, a - 0.5 * eps)
    dH = np.clip(u / eps, -1.0, 1.0)
    return H, dH, np.where(stick, 1.0 / eps, 0.0)


@dataclass(frozen=True)
class FrictionalContacts:
    """k pressing contacts: λ (k,) N/mm; t (k, 2); pts (k, 3) point indices with weights
    w (k, 3); rot (k, 2) rotation points with weights v (k, 2) (unused slots weight 0);
    n (k, 2) image lattice vectors; mu (k,) friction coefficients."""

    lam: np.ndarray
    t: np.ndarray
    pts: np.ndarray
    w: np.ndarray
    rot: np.ndarray
    v: np.ndarray
    n: np.ndarray
    mu: np.ndarray

    @staticmethod
    def empty() -> "FrictionalContacts":
        z = np.zeros
        return FrictionalContacts(z(0), z((0, 2)), z((0, 3), dtype=np.int64), z((0, 3)), z((0, 2), dtype=np.int64),
                                  z((0, 2)), z((0, 2), dtype=np.int64), z(0))

    @staticmethod
    def build(lam, t, points, rotations, n) -> "FrictionalContacts":
        """``points`` / ``rotations``: lists of (indices (k,), weight scalar or (k,)); an index
        < 0 is an empty slot."""
        k = len(lam)

        def slots(entries, m):
            idx, wt = np.zeros((k, m), dtype=np.int64), np.zeros((k, m))
            for j, (i, wj) in enumerate(entries):
                i = np.asarray(i, dtype=np.int64)
                wj = np.broadcast_to(np.asarray(wj, dtype=float), (k,))
                idx[:, j] = np.where(i >= 0, i, 0)
                wt[:, j] = np.where(i >= 0, wj, 0.0)
            return idx, wt

        pts, w = slots(points, 3)
        rot, v = slots(rotations, 2)
        return FrictionalContacts(np.asarray(lam, dtype=float), np.asarray(t, dtype=float).reshape(k, 2), pts, w,
                                  rot, v, np.asarray(n, dtype=np.int64).reshape(k, 2), np.zeros(k))

    @staticmethod
    def concat(sets) -> "FrictionalContacts":
        sets = [s for s in sets if len(s.lam)] or [FrictionalContacts.empty()]
        return FrictionalContacts(*(np.concatenate([getattr(s, f) for s in sets])
                                    for f in ("lam", "t", "pts", "w", "rot", "v", "n", "mu")))

    def with_mu(self, mu: float) -> "FrictionalContacts":
        return FrictionalContacts(self.lam, self.t, self.pts, self.w, self.rot, self.v, self.n,
                                  np.full(len(self.lam), float(mu)))


class Friction:
    """The lagged Coulomb potential D over the contacts of ``sources``: a list of
    (contact piece, μ) — each piece has ``frictional_contacts(x, F̄)``."""

    name = "friction"
    hessian_with_gradient = True    # its Hessian costs next to nothing more: System keeps it with the gradient

    def __init__(self, space, sources, eps: float):
        self.space, self.sources, self.eps = space, [(p, float(mu)) for p, mu in sources if mu > 0], float(eps)
        self.c = FrictionalContacts.empty()
        self.x0 = None
        self.s0 = np.zeros((0, 2))
        self.version = 0          # raised by anchor and restore: the energy changed (System's kept Evaluations)

    def anchor(self, x0: np.ndarray, F0: np.ndarray, at_rest: bool = False, contacts_at=None) -> None:
        """Lag λ, t and the material points at the increment's start x0 (n_points, 2);
        ``at_rest`` (the stress-free start): no contacts — see the module docstring.
        ``contacts_at`` = (x1, F1): take the contacts, λ and t there instead (the increment's
        own solution: a friction pass), the slip still counted from x0."""
        if contacts_at is None:
            self.c = FrictionalContacts.empty() if at_rest else FrictionalContacts.concat(
                [p.frictional_contacts(x0, F0).with_mu(mu) for p, mu in self.sources])
        else:
            self.c = FrictionalContacts.concat([p.frictional_contacts(*contacts_at).with_mu(mu)
                                                for p, mu in self.sources])
        self.x0 = np.array(x0, dtype=float, copy=True)
        self.s0 = self.space.shifts(F0, self.c.n)
        self.version += 1

    def lagged(self):
        """The lag as it stands (contacts, x0, their shifts), for ``restore``."""
        return self.c, self.x0, self.s0

    def restore(self, lag) -> None:
        self.c, self.x0, self.s0 = lag
        self.version += 1

    def slip(self, x: np.ndarray, F_bar: np.ndarray) -> np.ndarray:
        """(k,) u_k, mm (compiled: ``kernels.friction_slip``; ``reference_slip`` is numpy)."""
        c = self.c
        return friction_slip(np.ascontiguousarray(x, dtype=float), self.x0, c.pts, c.w, c.rot, c.v, c.t,
                             self.space.shifts(F_bar, c.n) - self.s0)

    def reference_slip(self, x: np.ndarray, F_bar: np.ndarray) -> np.ndarray:
        """``slip`` with numpy: the reference the compiled one is tested against."""
        c = self.c
        dx = x - self.x0
        trans = np.einsum("kj,kji->ki", c.w, dx[c.pts]) - (self.space.shifts(F_bar, c.n) - self.s0)
        return np.einsum("ki,ki->k", c.t, trans) + np.einsum("kj,kj->k", c.v, dx[c.rot, 0])

    def relax_turns(self, x: np.ndarray, F_bar: np.ndarray, sweeps: int = 4) -> np.ndarray | None:
        """x (n_points, 2) with every hard disc's turn set to the minimiser of D, the others
        held (``kernels.turn_sweeps``: exact per turn, Gauss–Seidel over the discs, which
        couple through their hard–hard contacts), or None when no turn moves.  Only D depends
        on the turns, so the total energy does not rise.  Why: a slipping disc's turn has no
        curvature, so Newton's turn is unbounded and, cut to the step limit, reverses its
        slip from one iteration to the next — in the specimen such a pair of turns held whole
        solves at a damped crawl (docs/sim-history.md, "Sixth session")."""
        c = self.c
        if self.x0 is None or len(c.lam) == 0 or not np.any(c.v):
            return None
        tol = 1e-3 * self.eps
        delta = turn_sweeps(self.slip(x, F_bar), c.rot, c.v, c.mu * c.lam, self.eps, len(x), sweeps, tol)
        if not np.any(np.abs(delta) > tol):
            return None
        out = x.copy()
        out[:, 0] += delta
        return out

    def hessian_hint(self):
        """(rows, cols): every Hessian entry the lagged contacts can give until the next anchor
        (``System``'s pattern hint) — a contact sticks or slips from one trial to the next,
        and its block comes and goes with it."""
        c = self.c
        used = np.concatenate([np.repeat(c.w != 0.0, 2, axis=1),
                               np.stack([c.v != 0.0, np.zeros_like(c.v, dtype=bool)], axis=-1).reshape(-1, 4)], axis=1)
        return group_pattern(np.concatenate([c.pts, c.rot], axis=1), used)

    def evaluate(self, x: np.ndarray, F_bar: np.ndarray, order: int = 2) -> Evaluation:
        """The compiled loop over the contacts (``kernels.friction_loop``)."""
        n_dof = 2 * len(x)
        c = self.c
        if self.x0 is None or len(c.lam) == 0:
            return Evaluation(0.0, np.zeros(n_dof), None, np.zeros((2, 2)))
        E, grad, rows, cols, vals, f = friction_loop(
            np.ascontiguousarray(x, dtype=float), self.x0, c.pts, c.w, c.rot, c.v, c.t,
            self.space.shifts(F_bar, c.n) - self.s0, c.mu * c.lam, self.eps, order, n_dof)
        hess = (rows, cols, vals) if order >= 2 and len(rows) else None
        return Evaluation(float(E), grad, hess, self.space.virial(-f[:, None] * c.t, c.n))

    def reference_evaluate(self, x: np.ndarray, F_bar: np.ndarray, order: int = 2) -> Evaluation:
        """``evaluate`` with numpy over all contacts at once: the compiled loop's reference."""
        n_dof = 2 * len(x)
        c = self.c
        if self.x0 is None or len(c.lam) == 0:
            return Evaluation(0.0, np.zeros(n_dof), None, np.zeros((2, 2)))
        H, dH, d2H = huber(self.reference_slip(x, F_bar), self.eps)
        scale = c.mu * c.lam
        # ∇u over 8 dofs: (x, y) of the 3 translating points, x of the 2 rotations
        dofs = np.concatenate([np.stack([2 * c.pts, 2 * c.pts + 1], axis=-1).reshape(-1, 6), 2 * c.rot], axis=1)
        du = np.concatenate([(c.w[:, :, None] * c.t[:, None, :]).reshape(-1, 6), c.v], axis=1)
        f = scale * dH
        grad = np.bincount(dofs.ravel(), weights=(f[:, None] * du).ravel(), minlength=n_dof)
        hess = None
        if order >= 2:
            stick = d2H > 0
            if stick.any():
                K = (scale * d2H)[stick, None, None] * np.einsum("ki,kj->kij", du[stick], du[stick])
                hess = block_triplets(dofs[stick], K)
        dEds = -f[:, None] * c.t                                     # ∂u/∂s = −t
        return Evaluation(float(scale @ H), grad, hess, self.space.virial(dEds, c.n))
