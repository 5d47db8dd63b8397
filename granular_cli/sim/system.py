"""A scene's total energy: the sum of the pieces its effects brought in.

``System.energy(x, order)`` adds the pieces' energies, gradients and Hessian
triplets (assembled once into CSC, ready for the factorisation) and keeps the wall
time spent in each effect.  ``pinned`` dofs get a unit row and column (zero gradient),
so the solver works on the whole matrix instead of slicing out the free block.

``auto_refresh`` (Verlet-list rule, set by the fixture builder): the candidate lists are
rebuilt before any evaluation at a point that moved more than half the smallest piece
margin from where they were built, so no contact is missed however far a body travels
within an increment — a floppy finite specimen moves bodies by more than the margin in
one increment; a periodic cell does not, and keeps the once-per-increment lists.
Every list then holds every pair in contact at the evaluated point, so energies stay
exact and a refresh never changes the energy of a point already evaluated.
"""

from __future__ import annotations

import time
from collections import defaultdict
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from .kernels import csc_from_triplets, csc_scatter, csc_slots, csc_union_map, pinned_slots
from .layout import Layout
from .space import PeriodicCell  # or fixture_space.FixtureSpace (same interface)

__all__ = ["System", "step_limit"]

#: a point moves at most this fraction of min(node spacing, smallest hard radius) per Newton iteration
STEP_FRACTION = 0.25


def step_limit(layout: Layout, h: float) -> float:
    """``System.max_step`` (mm): STEP_FRACTION of the smaller of the boundary node spacing h and
    the smallest hard radius.  A penalty only sees bodies that overlap, so a longer jump could
    carry a rigid disc through a soft one; and a shorter step keeps Newton's quadratic model
    of the contacts valid over it — a quarter rather than a half cut the iterations by 7–22 %
    (the specimen at 4 rings, μ = 0 and 0.1 over three seeds; the unit cell 224 → 192,
    178 → 173) with σ_eng unchanged to the run-to-run scatter (docs/sim.md)."""
    if layout.hard_bodies:                # meshed hard discs: their own (finer) node spacing
        return STEP_FRACTION * min(h, 2.0 * np.pi * float(layout.hard_disc_radii.min()) / len(layout.mesh.boundary))
    return STEP_FRACTION * min(h, float(layout.hard_radii.min()) if layout.n_hard else h)


@dataclass
class System:
    layout: Layout
    space: PeriodicCell
    pieces: list
    F_bar: np.ndarray = field(default_factory=lambda: np.eye(2))
    timings: dict = field(default_factory=lambda: defaultdict(float))
    auto_refresh: bool = False
    max_step: float = np.inf          # mm a point may move per Newton iteration (minimiser.step)
    pinned: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    _x_ref: np.ndarray | None = field(default=None, repr=False)
    _base: "_HessianPattern | None" = field(default=None, repr=False)     # the fixed triplets' pattern
    _pattern: "_HessianPattern | None" = field(default=None, repr=False)  # this increment's (grown by contacts)
    _hint_due: bool = field(default=True, repr=False)   # the pieces' hints are not yet in the pattern
    _recent: list = field(default_factory=list, repr=False)   # the last two points' kept Evaluations (evaluate)
    _generation: int = field(default=0, repr=False)     # raised by refresh, anchor, hints_changed

    def refresh(self, x: np.ndarray) -> None:
        """Rebuild contact candidate lists at positions x (n_points, 2), once per increment."""
        t0 = time.perf_counter()
        for p in self.pieces:
            if hasattr(p, "refresh"):
                p.refresh(x, self.F_bar)
        self._x_ref = np.array(x, dtype=float, copy=True)
        self._hint_due = True                            # new candidates: their entries join the pattern
        self._generation += 1
        self.timings[self.space.name] += time.perf_counter() - t0

    def anchor(self, x_start: np.ndarray, F_start: np.ndarray, at_rest: bool = False) -> None:
        """Pieces that lag the increment's start (``anchor``: friction) read the converged
        state (x_start, F_start) through the candidate lists as they stand — built at the
        last prediction, or by the Verlet rule during the last solve, so they hold the
        contacts of x_start unless a body moved further than the list margin since.
        ``at_rest``: x_start is the scene's stress-free start (no increment solved yet),
        whose contacts are tangent and carry no normal force.  Once per increment, before
        the lists are rebuilt for it; the Hessian's pattern starts again from the fixed one."""
        self._pattern, self._hint_due = None, True
        self._generation += 1
        for p in self.pieces:
            if hasattr(p, "anchor"):
                t0 = time.perf_counter()
                p.anchor(x_start, F_start, at_rest)
                self.timings[p.name] += time.perf_counter() - t0

    def _keep_lists_valid(self, x: np.ndarray) -> None:
        margins = [p.margin for p in self.pieces if hasattr(p, "refresh") and hasattr(p, "margin")]
        if not margins or self._x_ref is None or self._x_ref.shape != x.shape:
            return
        n = self.layout.n_geometric                      # rotations move no contact
        if np.max(np.abs(x[:n] - self._x_ref[:n])) > 0.5 * min(margins) / np.sqrt(2.0):
            self.refresh(x)

    def evaluate(self, x: np.ndarray, order: int = 2, sink: dict | None = None):
        """Per-piece Evaluations at positions x (n_points, 2); ``sink`` {piece index: (data,
        slots)}: those pieces add their Hessian blocks into data (``_sink``).

        Pieces marked ``hessian_with_gradient`` (contacts, walls, friction: their Hessian costs
        next to nothing beyond their gradient) are evaluated with it at either order, and their
        Evaluations at the last two points are kept: asked for order 2 at one of those points —
        a line search's accepted one, whose Hessian the next Newton step needs — they are not
        evaluated again, unless something changed since (``_key``).  The elements keep what
        they need themselves (``SoftElasticity``)."""
        if self.auto_refresh:
            self._keep_lists_valid(x)
        key = self._key()
        known = None
        if order >= 2:
            known = next((evs for k, xk, evs in reversed(self._recent) if k == key and np.array_equal(xk, x)), None)
        out, kept = [], []
        for i, p in enumerate(self.pieces):
            t0 = time.perf_counter()
            keep = getattr(p, "hessian_with_gradient", False)
            if known is not None and known[i] is not None:
                out.append(known[i])
            elif sink is not None and i in sink:
                out.append(p.evaluate(x, self.F_bar, order, out=sink[i]))
            else:
                out.append(p.evaluate(x, self.F_bar, max(order, 2) if keep else order))
            kept.append(out[-1] if keep else None)
            self.timings[p.name] += time.perf_counter() - t0
        if known is None:
            self._recent = self._recent[-1:] + [(key, np.array(x, dtype=float, copy=True), kept)]
        return out

    def _key(self) -> tuple:
        """What a kept Evaluation depends on besides x: F̄, the lists and lags as they stand
        (``_generation``), and the pieces' own ``version`` (a friction lag set or restored)."""
        return (self._generation, self.F_bar.tobytes(), tuple(getattr(p, "version", 0) for p in self.pieces))

    def energy(self, xflat: np.ndarray, order: int = 2):
        """(energy, gradient (n_dof,), Hessian csc (n_dof, n_dof) or None); pinned dofs have
        zero gradient and a unit diagonal."""
        sink, pat, data = self._sink() if order >= 2 else (None, None, None)
        evs = self.evaluate(xflat.reshape(-1, 2), order, sink)
        E = sum(e.energy for e in evs)
        g = evs[0].grad.copy()
        for e in evs[1:]:
            g += e.grad
        g[self.pinned] = 0.0
        H = None
        if order >= 2:
            t0 = time.perf_counter()
            H = self._assemble([(getattr(p, "fixed_pattern", False), e.hess)
                                for p, e in zip(self.pieces, evs) if e.hess is not None], pat, data)
            self.timings["solver"] += time.perf_counter() - t0
        return E, g, H

    def _sink(self):
        """({piece index: (data, slots)}, the pattern, data) for the pieces that add their fixed
        Hessian blocks straight into the CSC values (``accumulates``: the elements) — the same
        sums in the same order as a scatter of their blocks, without the blocks — or (None,
        None, None) before the fixed pattern exists or when a fixed piece cannot (then
        ``_assemble`` scatters the blocks)."""
        base = self._base
        fixed = [i for i, p in enumerate(self.pieces) if getattr(p, "fixed_pattern", False)]
        if (base is None or len(fixed) != len(base.key)
                or not all(getattr(self.pieces[i], "accumulates", False) for i in fixed)
                or any(getattr(self.pieces[i], "_rows", None) is not k for i, k in zip(fixed, base.key))):
            return None, None, None
        pat = self._current()
        data = np.zeros(len(pat.indices))
        sink, off = {}, 0
        for i, n in zip(fixed, base.counts):
            sink[i] = (data, pat.fixed_slots[off:off + n])
            off += n
        return sink, pat, data

    def _assemble(self, trip, pat_in=None, data_in=None) -> sp.csc_matrix:
        """(fixed, triplets) of every piece -> CSC with sorted rows, the whole diagonal present
        and the pinned rows and columns unit.  The values go straight onto the increment's
        pattern (``_HessianPattern``): the fixed triplets (the elements, whose connectivity
        never changes) at slots found once, the rest (contacts) by a search in their column;
        a contact outside it grows the pattern (kept until the next increment, ``anchor``), so
        Newton's factor (``minimiser.Factor``) meets the same pattern again and refactors it
        numerically.  Entries of contacts that have opened stay as explicit zeros.  ``pat_in``,
        ``data_in``: the pattern and values the fixed pieces have already added their blocks to
        (``_sink``; their triplets then carry no values)."""
        n = self.layout.n_dof
        fixed = [t for f, t in trip if f]             # the elements (soft and, meshed, hard): one cached pattern
        dynamic = [t for f, t in trip if not f]
        key = tuple(t[0] for t in fixed)               # the pieces' own (persistent) index arrays
        base = self._base
        if base is None or len(base.key) != len(key) or any(a is not b for a, b in zip(base.key, key)):
            rows, cols = (_stack([t[k] for t in fixed], np.int64) for k in (0, 1))
            assert data_in is None, "fixed values were added on a pattern of other pieces"
            base = self._base = _HessianPattern.of_triplets(key, rows, cols, n, tuple(len(t[0]) for t in fixed))
            self._pattern, self._hint_due = None, True
        pat = pat_in if data_in is not None else self._current()    # (pat_in: _sink's, which the fixed values are on)
        dr, dc, dv = (_stack([t[k] for t in dynamic], dtype) for k, dtype in ((0, np.int64), (1, np.int64), (2, float)))
        if data_in is None:
            fv, slots, data = _stack([t[2] for t in fixed], float), pat.fixed_slots, np.zeros(len(pat.indices))
        else:
            fv, slots, data = np.zeros(0), pat.fixed_slots[:0], data_in
        data, missing = csc_scatter(pat.indptr, pat.indices, slots, fv, dr, dc, dv, data)
        if len(missing):                              # a new contact: grow the pattern, move the values onto it
            gr, gc = dr[missing], dc[missing]
            if self._hint_due:                        # a refresh since _sink: its hint in the same growth
                hr, hc = self._hint_entries(pat)
                gr, gc, self._hint_due = np.concatenate([gr, hr]), np.concatenate([gc, hc]), False
            pat, where = pat.grown(gr, gc, n)
            moved = np.zeros(len(pat.indices))
            moved[where] = data
            data, still = csc_scatter(pat.indptr, pat.indices, where[:0], data[:0],
                                      dr[missing], dc[missing], dv[missing], np.zeros(len(pat.indices)))
            assert not len(still)
            data += moved
        self._pattern = pat
        off, diag = pat.pinned(self.pinned, n)
        data[off] = 0.0
        data[diag] = 1.0
        H = sp.csc_matrix((data, pat.indices, pat.indptr), shape=(n, n))
        H.has_sorted_indices = True
        return H

    def _current(self) -> "_HessianPattern":
        """The increment's pattern, with the entries the pieces' ``hessian_hint`` names added
        once after every anchor and refresh: the friction's lagged contacts and the contact
        candidates' blocks, which come and go as contacts press, open, stick and slip.  Without
        the hint each new one grew the pattern and redid the factor's symbolic work: 425 times in
        the defaults' 804 iterations (seed 0), 128 in 781 with it (sixteenth session).  Soft–soft
        contacts still grow it as a node slides onto another segment: a hint of the segments
        near each candidate node doubled L's fill (60 000 blocks against 30 000) and the
        factorisations' time with it, so it was not kept."""
        pat = self._pattern if self._pattern is not None else self._base
        if self._hint_due:
            self._hint_due = False
            rows, cols = self._hint_entries(pat)
            if len(rows):
                pat = pat.grown(rows, cols, self.layout.n_dof)[0]
            self._pattern = pat
        return pat

    def _hint_entries(self, pat: "_HessianPattern"):
        """(rows, cols) of the pieces' hints that ``pat`` lacks."""
        hints = [p.hessian_hint() for p in self.pieces if hasattr(p, "hessian_hint")]
        if not hints:
            return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
        rows, cols = (np.concatenate([h[k] for h in hints]).astype(np.int64, copy=False) for k in (0, 1))
        _, missing = csc_scatter(pat.indptr, pat.indices, pat.fixed_slots[:0], np.zeros(0), rows, cols,
                                 np.zeros(len(rows)), np.zeros(len(pat.indices)))
        return rows[missing], cols[missing]

    def hints_changed(self) -> None:
        """A piece's hint changed outside ``anchor`` and ``refresh`` (a friction pass re-lags the
        friction): the next Hessian's pattern takes it in."""
        self._hint_due = True
        self._generation += 1

    def relax_turns(self, xflat: np.ndarray) -> np.ndarray | None:
        """The positions (n_dof,) with the hard discs' turns at the friction work's minimum
        for the rest held (``Friction.relax_turns``), or None when nothing moves or the scene
        has no friction: ``minimiser.init``'s ``relax``."""
        for p in self.pieces:
            if hasattr(p, "relax_turns"):
                t0 = time.perf_counter()
                out = p.relax_turns(xflat.reshape(-1, 2), self.F_bar)
                self.timings[p.name] += time.perf_counter() - t0
                return None if out is None else out.ravel()
        return None

    def dW_dF(self, x: np.ndarray) -> np.ndarray:
        """∂W/∂F̄ (2, 2) at fixed positions (N·mm/mm): the virial of the cross-cell forces."""
        return np.sum([e.dW_dF for e in self.evaluate(x, order=1)], axis=0)


def _stack(arrays, dtype) -> np.ndarray:
    if not arrays:
        return np.zeros(0, dtype=dtype)
    return arrays[0].astype(dtype, copy=False) if len(arrays) == 1 else np.concatenate(arrays).astype(dtype, copy=False)


@dataclass(frozen=True)
class _HessianPattern:
    """A CSC pattern (sorted rows, whole diagonal) holding the fixed triplets, their slots in
    it, and the slots of the pinned rows and columns (cached for one ``pinned``)."""

    key: tuple
    indptr: np.ndarray
    indices: np.ndarray
    fixed_slots: np.ndarray
    counts: tuple = ()                 # the fixed triplets of each piece, in key order
    _pins: dict = field(default_factory=dict, compare=False)

    @classmethod
    def of_triplets(cls, key, rows, cols, n, counts=()):
        _, indices, indptr = csc_from_triplets(rows, cols, np.zeros(len(rows)), n)
        return cls(key, indptr, indices, csc_slots(indptr, indices, rows, cols), counts)

    def grown(self, rows, cols, n) -> tuple["_HessianPattern", np.ndarray]:
        """This pattern with the entries (rows, cols) added, and where its entries went."""
        _, bi, bp = csc_from_triplets(rows, cols, np.zeros(len(rows)), n)
        indptr, indices, where = csc_union_map(self.indptr, self.indices, bp, bi, n)
        return _HessianPattern(self.key, indptr, indices, where[self.fixed_slots], self.counts), where

    def pinned(self, pinned: np.ndarray, n: int):
        """(off-diagonal, diagonal) slots in the rows and columns of the dofs ``pinned``."""
        k = pinned.tobytes()
        if k not in self._pins:
            mask = np.zeros(n, dtype=np.bool_)
            mask[pinned] = True
            self._pins.clear()
            self._pins[k] = pinned_slots(self.indptr, self.indices, n, mask)
        return self._pins[k]
