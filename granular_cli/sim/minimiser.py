"""Newton's method with an analytic sparse Hessian and a backtracking line search.

``init(x, energy_fn, free)`` -> NewtonState; ``step(state, energy_fn, max_step)`` ->
NewtonState (one iteration).  ``energy_fn(x, order)`` returns (energy, gradient (n,),
Hessian csc with sorted rows and the whole diagonal present, or None); pinned dofs come
with zero gradient and a unit diagonal.

The Hessian may be indefinite (buckling, contact switching) or singular (a rattling
hard disc, the translation mode): we solve (H + μ D) d = −g with D = diag(H) floored,
raising μ until the step is acceptable — Armijo, and no point moved further than
``max_step`` — and lowering μ after a good full step (Levenberg–Marquardt damping).
Points flagged ``local`` (``init``: a hard disc's turn) are the exception: an over-long
local step is cut to ``max_step`` on its own, or, if the cut step no longer descends,
damped on its own (a boost of its μD), before μ is raised for all.
Every accepted step lowers the energy, so the energy is non-increasing within an
increment by construction.  A d with d·g > 0 (the damped matrix still indefinite) is
reversed: it leans on a direction of negative curvature, and −d goes down it.  A damped
or reversed step that succeeds at once is extended (α = 2, 4, … up to ``max_step``)
while the energy keeps falling: near a saddle (a symmetric state the pattern must
leave) this escapes in a few steps instead of creeping out by a damped step each
iteration.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import scipy.sparse as sp

from .kernels import csc_embed, csc_slots, csc_union_map
from .ldl import BlockLDL

__all__ = ["NewtonState", "init", "step"]

_ARMIJO = 1e-4
_MU_MIN = 1e-10
_MU_MAX = 1e6
_MU_JUMP = 1e-4
_MAX_BOOSTS = 8     # rounds of damping the local points alone before μ is raised for all
_FLOOR = 1e-3      # damping weight of a dof without stiffness, in units of the mean diagonal


@dataclass(frozen=True)
class NewtonState:
    x: np.ndarray            # (n,) current iterate
    energy: float
    grad: np.ndarray          # (n,) gradient at x (pinned dofs zeroed)
    free: np.ndarray          # (n,) bool, the dofs being solved for
    mu: float = _MU_MIN       # damping
    iterations: int = 0
    step_norm: float = np.inf
    failed: bool = False      # no descent step could be found
    hess: sp.csc_matrix | None = field(default=None, repr=False)   # Hessian at x, if already known
    full: bool = True         # the last step was a full one (α ≥ 1) — a record (benchmarks/iterations.py)
    factor: "Factor | None" = field(default=None, repr=False)   # kept across iterations (its pattern)
    local: np.ndarray | None = field(default=None, repr=False)  # (n,) bool: dofs cut alone when too long
    relax: object = field(default=None, repr=False)  # x -> a point of no higher energy or None (init)


def init(x: np.ndarray, energy_fn, free: np.ndarray, local: np.ndarray | None = None, relax=None) -> NewtonState:
    """``local`` (n,) bool: dofs (whole points, x and y) whose over-long step is cut to
    max_step on its own instead of raising μ for all (``step``) — a hard disc's turn: in
    slip its friction has no curvature, so its Newton turn is unbounded, and the turn moves
    no contact geometry.  ``relax(x)``: a point of no higher energy (a block of dofs
    minimised exactly with the rest held: the turns) or None — applied to the start and to
    every trial point of the line search (``_trial``)."""
    x = _relaxed(x, relax)
    E, g, _ = energy_fn(x, 1)
    g = np.where(free, g, 0.0)
    return NewtonState(x=x, energy=E, grad=g, free=free, local=local, relax=relax)


def _dot(a: np.ndarray, b: np.ndarray) -> float:
    """a·b by numpy's own loop, not BLAS: above 10 000 entries OpenBLAS hands a dot to a
    worker thread, and on a machine whose other cores are busy each hand-off waits for the
    scheduler — milliseconds per call (measured: the 6-ring specimen's first increment
    6.2 s against 3.6 s with one BLAS thread, beside a busy core)."""
    return float(np.einsum("i,i->", a, b))


class Factor:
    """LDLᵀ of the damped Hessians by 2×2 blocks (``ldl.BlockLDL``: AMD ordering of the
    points' graph, kept; no pivoting — the damped matrices here have a positive diagonal; a
    singular pivot block, or a solve whose residual check fails, raises RuntimeError and
    the caller damps more).  The pattern changes with the contacts: the factor keeps a
    growing pattern — the union of those it has seen — and puts each new matrix on it with
    explicit zeros, so the symbolic work (elimination tree, counts; never the ordering,
    unless the fill has grown by ``REORDER``) is redone only when a contact outside it
    appears, and every other factorisation is numeric only.  One per Newton solve
    (``NewtonState.factor``): each solve orders its first pattern afresh (seventeenth session:
    a friction pass given its increment's solve's factor factorised 9 % slower on the union of
    the two patterns than on a fresh ordering of its own — more than the saved orderings).

    Until the eighth session this was qdldl, which orders every new pattern afresh: its AMD
    and symbolic work were 3–4 ms of a 5 ms factorisation on the full specimen, and 487
    of 1355 factorisations in a run needed it (``benchmarks/bench_ldl.py`` times both)."""

    REORDER = 1.25      # reorder when nnz(L) has grown by this factor over the ordered pattern's

    def __init__(self):
        self._ldl = None
        self._pattern = None            # (indptr, indices) of the full pattern factored on

    def solve(self, A: sp.csc_matrix, b: np.ndarray) -> np.ndarray:
        n = A.shape[0]
        if self._ldl is None:
            self._ldl = BlockLDL(n)
        data, fits = A.data, False
        if self._pattern is not None:
            pp, pi = self._pattern
            if len(pi) == len(A.indices) and np.array_equal(A.indptr, pp) and np.array_equal(A.indices, pi):
                fits = True                                     # the same pattern (System keeps one per increment)
            else:
                data, fits = csc_embed(pp, pi, A.indptr, A.indices, A.data, n)
            if not fits:                                        # grow the pattern: symbolic work again
                pp, pi, _ = csc_union_map(pp, pi, A.indptr, A.indices, n)
                if len(pi) == len(A.indices):                   # A's pattern holds ours: take it as it is
                    pp, pi, data = A.indptr, A.indices, A.data
                else:
                    data, _ = csc_embed(pp, pi, A.indptr, A.indices, A.data, n)
        else:
            pp, pi = A.indptr, A.indices
        if not fits:
            self._pattern = None                                # until the analysis exists
            self._ldl.analyse(pp, pi)
            if self._ldl.fill > self.REORDER * self._ldl.ordered_fill:
                self._ldl.analyse(pp, pi, reorder=True)
            self._pattern = (pp, pi)
        if not self._ldl.factor(data):
            raise RuntimeError("LDLᵀ: singular pivot block")
        return self._checked(A, b, self._ldl.solve(b))

    def _checked(self, A: sp.csc_matrix, b: np.ndarray, d: np.ndarray) -> np.ndarray:
        """d, or RuntimeError when A d = b does not hold to 1e-8 of |b| after one step of
        iterative refinement (a tiny pivot can spoil the solve without being singular) — the
        caller then damps more, as for a singular pivot."""
        for refine in (True, False):
            r = A @ d - b
            if np.all(np.isfinite(d)) and _dot(r, r) <= 1e-16 * max(_dot(b, b), 1e-300):
                return d
            if not refine or not np.all(np.isfinite(r)):
                break
            d = d - self._ldl.solve(r)
        raise RuntimeError("LDLᵀ solve inaccurate (tiny pivot)")


def step(state: NewtonState, energy_fn, max_step: float = np.inf) -> NewtonState:
    """One damped Newton iteration.  Its Hessian is asked for (order 2) at the point the last
    line search accepted, whose energy and gradient that search evaluated: the pieces that keep
    what an evaluation leaves complete it there (``SoftElasticity``: the stiffness alone) instead
    of evaluating the point again.  No point moves more than ``max_step`` (mm)
    in one iteration: a contact penalty only sees bodies that overlap, so a longer jump
    could carry a rigid disc clean through a soft one.  A disc's turn (its point's x = r·φ)
    is limited like a translation — an unlimited turn in slip flips sign every iteration —
    but on its own (``init``'s ``local``): its step is cut, or if the cut step does not
    descend, it alone is damped more (up to ``_MAX_BOOSTS`` numeric refactors), before μ
    is raised for the whole step."""
    x, free = state.x, state.free
    H = state.hess if state.hess is not None else energy_fn(x, 2)[2]
    g = np.where(free, state.grad, 0.0)
    diag_ij = np.arange(H.shape[0])
    dpos = csc_slots(H.indptr, H.indices, diag_ij, diag_ij)          # H: sorted rows, full diagonal
    h0 = H.data[dpos]
    diag = np.abs(h0)
    floor = max(float(diag[free].mean()), 1e-30)
    D = np.maximum(diag, _FLOOR * floor)
    mu = state.mu
    factor = state.factor if state.factor is not None else Factor()
    boost = np.ones_like(h0)          # extra damping of the local points, this iteration
    local = np.zeros(len(h0) // 2, dtype=bool) if state.local is None else state.local[0::2]
    boosts = 0
    try:
        while mu <= _MU_MAX:
            H.data[dpos] = h0 + mu * D * boost        # damped in place, put back in the finally: no copy
            try:
                d = factor.solve(H, -g)
            except RuntimeError:                                # a zero or tiny pivot: damp more
                d = None
            if d is not None:                                   # finite: Factor checked its residual
                d = np.where(free, d, 0.0)
                slope = _dot(d, g)
                # d·g > 0: H + μD is indefinite and d leans on a direction of negative
                # curvature, uphill; −d goes down it, and the extension follows it out of
                # the saddle in a few doublings (instead of many damped steps)
                d = d if slope < 0 else -d
                move = np.hypot(d[0::2], d[1::2])                  # how far each point moves
                longest = float(move.max())
                far_pts = (move > max_step) & local
                if far_pts.any():
                    # a local point (a slipping disc's turn) too long: cut its step to max_step
                    # alone — raising μ for all would hold every other dof back for as long as
                    # it slips (200-iteration stalls); if the cut step no longer descends, damp
                    # those points alone (a numeric refactor: the pattern is unchanged)
                    scale = np.where(far_pts, max_step / np.maximum(move, 1e-300), 1.0)
                    cut = d * np.repeat(scale, 2)
                    if _dot(cut, g) < 0:
                        # exactly max_step (move·max_step/move can round one ulp above it,
                        # and the step would then be refused and μ raised for all)
                        d, move, far_pts = cut, np.where(far_pts, max_step, move), np.zeros_like(far_pts)
                        longest = float(move.max())
                if far_pts.any() and boosts < _MAX_BOOSTS and not np.any((move > max_step) & ~local):
                    # (a non-local point too long as well: μ must rise for all anyway)
                    boosts += 1
                    far = np.repeat(far_pts, 2)
                    boost[far] *= np.repeat(2.0 * move / max_step, 2)[far]
                    continue
                trial = None if longest > max_step else _line_search(
                    state, d, energy_fn, extend=mu > _MU_MIN or slope > 0, max_alpha=max_step / max(longest, 1e-300))
                if trial is not None:
                    xt, Et, gt, alpha, step_norm = trial
                    new_mu = max(mu / (10.0 * alpha), _MU_MIN) if alpha >= 1.0 else mu
                    return replace(state, x=xt, energy=Et, grad=np.where(free, gt, 0.0), mu=new_mu,
                                   iterations=state.iterations + 1, step_norm=step_norm, hess=None, full=alpha >= 1.0,
                                   factor=factor)
            # no acceptable step (negative curvature: a node pressed on a convex
            # hard disc, a buckling mode): damp hard at once rather than a decade at a time
            mu = max(mu * 10.0, _MU_JUMP)
        return replace(state, failed=True, iterations=state.iterations + 1, hess=H, factor=factor)
    finally:
        H.data[dpos] = h0     # the diagonal put back, on every way out: H is the point's Hessian


def _relaxed(x, relax):
    """x after ``relax`` (``NewtonState.relax``), if there is one and it moves anything."""
    xr = None if relax is None else relax(x)
    return x if xr is None else xr


def _trial(x, alpha, d, relax):
    """The trial point x + α d, relaxed: the line search then walks a curved path of no higher
    energy than the straight one."""
    return _relaxed(x + alpha * d, relax)


def _line_search(state: NewtonState, d: np.ndarray, energy_fn, extend: bool, max_alpha: float = np.inf):
    """Armijo backtracking along the descent direction d from α = 1, extended (α = 2, 4, …)
    when ``extend``, the full step is accepted and the energy still falls along d there
    (d·g(1) < 0: otherwise α = 2 would climb, and its evaluation is saved — ninth session:
    3.3–3.5 instead of 3.4–3.7 evaluations per iteration on the specimen; seventeenth session:
    a tighter bound, d·g(1) < 0.2 d·g(0), saved 3 % of the fine level's time but moved the
    defaults' path to −0.3 onto a branch that stiffens 2.7× instead of the test's 3× — not
    kept).  Every trial is evaluated without its Hessian (order 1): the next step asks for it
    at the accepted point, and the elements complete it from this evaluation (eighteenth
    session; until then the full step after a full step was evaluated with its Hessian, which
    4 times in 10 was refused and wasted — the same path, 2–4 % slower on the fine level).
    Returns (x, E, g, α, max |x_new − x|) or None."""
    x, slope = state.x, _dot(d, state.grad)
    alpha = 1.0
    for _ in range(12):
        xt = _trial(x, alpha, d, state.relax)
        try:
            Et, gt, _ = energy_fn(xt, 1)
        except FloatingPointError:  # an element inverted: shorten the step
            alpha *= 0.5
            continue
        if Et <= state.energy + _ARMIJO * alpha * slope:
            if alpha == 1.0 and extend and _dot(d, np.where(state.free, gt, 0.0)) < 0:
                xt, Et, gt, alpha = _expand(x, d, xt, Et, gt, energy_fn, max_alpha, state.relax)
            return xt, Et, gt, alpha, float(np.max(np.abs(xt - x)))     # the move (relaxed turns too)
        alpha *= 0.5
    return None


def _expand(x, d, x1, E1, g1, energy_fn, max_alpha: float = np.inf, relax=None, max_doublings: int = 8):
    """Try α = 2, 4, … ≤ max_alpha along d (x1: the accepted full step's point); returns
    (x, E, g, α)."""
    best = (x1, E1, g1, 1.0)
    alpha = 1.0
    for _ in range(max_doublings):
        alpha *= 2.0
        if alpha > max_alpha:
            break
        xt = _trial(x, alpha, d, relax)
        try:
            Et, gt, _ = energy_fn(xt, 1)
        except FloatingPointError:
            break
        if Et >= best[1]:
            break
        best = (xt, Et, gt, alpha)
    return best
