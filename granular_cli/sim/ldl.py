"""Sparse LDLᵀ by 2×2 blocks (one block per point: its x and y), with the ordering kept.

Every dof of the simulator belongs to a point with two dofs, and the two always share
their couplings.  So the factorisation works on the points' graph, a quarter of the
scalar one, with 2×2 blocks: one index for eight multiply–adds in the inner loop, where a
scalar LDLᵀ has one for one (measured on the full specimen's Hessians: ``benchmarks/
bench_ldl.py``).  D is block diagonal (2×2 pivots, no pivoting across points): the damped
Hessians factored here have a positive diagonal; a singular or non-finite pivot block is
reported and the caller damps more.

The fill-reducing ordering (AMD of the points' graph, from qdldl) is computed when asked
(``order``) and kept for the patterns that follow: a contact joins two points that were
near each other, so the ordering of a solve's first pattern stays a good one as contacts
close, and a new pattern costs only its elimination tree, column counts, the rows of L and a
map of the entries (``analyse``); the numeric factorisation then walks no tree (sixteenth
session: 8–16 % faster per factorisation, the solves bit for bit the same).

The algorithm is the up-looking one of Davis's LDL (T. A. Davis, "Algorithm 849: a
concise sparse Cholesky factorization package", ACM TOMS 31, 2005), by blocks: row k of L
has the nonzero pattern of the reach of row k of A in the elimination tree, and its values
come from one sparse triangular solve with those rows.

Input matrices are full symmetric CSC (both triangles, no duplicate entries) on a pattern
given to ``analyse``, in the points' own numbering (dofs 2p, 2p + 1); only the blocks of the
permuted upper triangle are read, so a matrix that is not symmetric is factored as the
symmetric one those blocks make — ``minimiser.Factor`` checks every solve's residual against
the matrix itself.
"""

from __future__ import annotations

import numpy as np
import qdldl
import scipy.sparse as sp
from numba import njit

__all__ = ["BlockLDL"]


@njit(cache=True)
def _point_graph(Ap, Ai, n_pts):
    """The points' adjacency (CSC, full, with the diagonal) of a scalar pattern."""
    mark = np.full(n_pts, -1, dtype=np.int64)
    Gp = np.zeros(n_pts + 1, dtype=np.int64)
    Gi = np.empty(Ai.shape[0] + n_pts, dtype=np.int32)    # every point's diagonal, even if not stored
    k = 0
    for J in range(n_pts):
        mark[J] = J
        Gi[k] = J
        k += 1
        for j in range(2 * J, 2 * J + 2):
            for s in range(Ap[j], Ap[j + 1]):
                I = Ai[s] // 2
                if mark[I] != J:
                    mark[I] = J
                    Gi[k] = I
                    k += 1
        Gp[J + 1] = k
    return Gp, Gi[:k].copy()


@njit(cache=True)
def _analyse(Ap, Ai, Gp, Gi, perm, pinv):
    """For the ordering perm (new → old point) and the scalar pattern (Ap, Ai) with its
    point graph (Gp, Gi): the permuted upper block pattern (Cp, Ci), the map of every scalar
    entry to its slot in the blocks' values (−1: in the lower triangle, not read), L's column
    pointers, and L's rows (Rp, Ri: each row's columns in topological order; Rs: each entry's
    slot in its column; Li: the columns' row indices), found on the elimination tree, which is
    not returned: the numeric factorisation needs only the rows."""
    n = perm.shape[0]
    Cp = np.zeros(n + 1, dtype=np.int64)
    Ci = np.empty(Gi.shape[0], dtype=np.int32)
    slot = np.full(n, -1, dtype=np.int64)
    dest = np.full(Ai.shape[0], -1, dtype=np.int64)
    parent = np.empty(n, dtype=np.int32)
    flag = np.empty(n, dtype=np.int32)
    lnz = np.zeros(n, dtype=np.int64)
    k = 0
    for b in range(n):
        J = perm[b]
        for s in range(Gp[J], Gp[J + 1]):
            a = pinv[Gi[s]]
            if a <= b:
                Ci[k] = a
                slot[a] = k
                k += 1
        Cp[b + 1] = k
        for j in range(2 * J, 2 * J + 2):
            for s in range(Ap[j], Ap[j + 1]):
                i = Ai[s]
                a = pinv[i // 2]
                if a <= b:
                    dest[s] = 4 * slot[a] + 2 * (i % 2) + (j % 2)
        parent[b] = -1                      # the elimination tree and column counts
        flag[b] = b
        for p in range(Cp[b], Cp[b + 1]):
            i = Ci[p]
            while i != b and flag[i] != b:
                if parent[i] == -1:
                    parent[i] = b
                lnz[i] += 1
                flag[i] = b
                i = parent[i]
    Lp = np.zeros(n + 1, dtype=np.int64)
    for i in range(n):
        Lp[i + 1] = Lp[i] + lnz[i]
    # the rows of L: row b's columns (the reach of A's row b in the tree) in the topological
    # order the up-looking solve needs (each path up the tree stacked in reverse, Davis's
    # ereach), and each entry's slot in its column's storage (columns fill in row order) —
    # so the numeric factorisation walks no tree
    Rp = np.zeros(n + 1, dtype=np.int64)
    Ri = np.empty(Lp[n], dtype=np.int32)
    Rs = np.empty(Lp[n], dtype=np.int64)
    Li = np.empty(Lp[n], dtype=np.int32)
    nxt = Lp[:n].copy()
    stack = np.empty(n, dtype=np.int32)
    t = 0
    for b in range(n):
        mark = -1 - b                       # the first pass's marks are ≥ 0
        flag[b] = mark
        top = n
        for p in range(Cp[b], Cp[b + 1]):
            i = Ci[p]
            length = 0
            while flag[i] != mark:
                stack[length] = i
                length += 1
                flag[i] = mark
                i = parent[i]
            while length > 0:
                top -= 1
                length -= 1
                stack[top] = stack[length]
        for q in range(top, n):
            i = stack[q]
            Ri[t] = i
            Rs[t] = nxt[i]
            Li[nxt[i]] = b
            nxt[i] += 1
            t += 1
        Rp[b + 1] = t
    return Cp, Ci[:k].copy(), dest, Lp, Rp, Ri, Rs, Li


@njit(cache=True, error_model="numpy")
def _numeric(Cp, Ci, dest, data, Rp, Ri, Rs, Lp, Li, Lx, Dinv):
    """L (unit block lower, (nnz, 4) row-major blocks in Lp/Li/Lx; Li given by ``_analyse``)
    and D⁻¹ ((n, 4)) of the permuted matrix, in place, row by row: row k of L is one sparse
    triangular solve over its columns Ri[Rp[k]:Rp[k + 1]] (in topological order), each entry
    written at its slot Rs.  Returns −1, or the first point whose pivot block is singular or not finite."""
    n = Cp.shape[0] - 1
    Cx = np.zeros((Ci.shape[0], 4))
    for s in range(data.shape[0]):
        d = dest[s]
        if d >= 0:
            Cx[d // 4, d % 4] = data[s]
    Y = np.zeros((n, 4))
    for k in range(n):
        for p in range(Cp[k], Cp[k + 1]):
            i = Ci[p]
            for q in range(4):
                Y[i, q] += Cx[p, q]
        d0, d1, d2, d3 = Y[k, 0], Y[k, 1], Y[k, 2], Y[k, 3]
        Y[k, 0] = Y[k, 1] = Y[k, 2] = Y[k, 3] = 0.0
        for t in range(Rp[k], Rp[k + 1]):   # row k of L: z_i = D_i L_kiᵀ, solved in order
            i = Ri[t]
            z0, z1, z2, z3 = Y[i, 0], Y[i, 1], Y[i, 2], Y[i, 3]
            Y[i, 0] = Y[i, 1] = Y[i, 2] = Y[i, 3] = 0.0
            p1 = Rs[t]
            for p in range(Lp[i], p1):      # z_j −= L_ji z_i over column i's rows above k
                j = Li[p]
                l0, l1, l2, l3 = Lx[p, 0], Lx[p, 1], Lx[p, 2], Lx[p, 3]
                Y[j, 0] -= l0 * z0 + l1 * z2
                Y[j, 1] -= l0 * z1 + l1 * z3
                Y[j, 2] -= l2 * z0 + l3 * z2
                Y[j, 3] -= l2 * z1 + l3 * z3
            e0, e1, e2, e3 = Dinv[i, 0], Dinv[i, 1], Dinv[i, 2], Dinv[i, 3]
            m0 = z0 * e0 + z2 * e2          # L_ki = z_iᵀ D_i⁻¹
            m1 = z0 * e1 + z2 * e3
            m2 = z1 * e0 + z3 * e2
            m3 = z1 * e1 + z3 * e3
            d0 -= m0 * z0 + m1 * z2         # D_k −= L_ki z_i
            d1 -= m0 * z1 + m1 * z3
            d2 -= m2 * z0 + m3 * z2
            d3 -= m2 * z1 + m3 * z3
            Lx[p1, 0], Lx[p1, 1], Lx[p1, 2], Lx[p1, 3] = m0, m1, m2, m3
        det = d0 * d3 - d1 * d2
        if det == 0.0 or not np.isfinite(det):
            return k
        Dinv[k, 0], Dinv[k, 1], Dinv[k, 2], Dinv[k, 3] = d3 / det, -d1 / det, -d2 / det, d0 / det
    return -1


@njit(cache=True)
def _solve(Lp, Li, Lx, Dinv, perm, b):
    """x with A x = b from the factor of the permuted A."""
    n = perm.shape[0]
    y = np.empty((n, 2))
    for k in range(n):
        y[k, 0] = b[2 * perm[k]]
        y[k, 1] = b[2 * perm[k] + 1]
    for j in range(n):                      # L y = b
        y0, y1 = y[j, 0], y[j, 1]
        for p in range(Lp[j], Lp[j + 1]):
            i = Li[p]
            y[i, 0] -= Lx[p, 0] * y0 + Lx[p, 1] * y1
            y[i, 1] -= Lx[p, 2] * y0 + Lx[p, 3] * y1
    for j in range(n):                      # D y = y
        y0, y1 = y[j, 0], y[j, 1]
        y[j, 0] = Dinv[j, 0] * y0 + Dinv[j, 1] * y1
        y[j, 1] = Dinv[j, 2] * y0 + Dinv[j, 3] * y1
    for j in range(n - 1, -1, -1):          # Lᵀ x = y
        s0, s1 = y[j, 0], y[j, 1]
        for p in range(Lp[j], Lp[j + 1]):
            i = Li[p]
            s0 -= Lx[p, 0] * y[i, 0] + Lx[p, 2] * y[i, 1]
            s1 -= Lx[p, 1] * y[i, 0] + Lx[p, 3] * y[i, 1]
        y[j, 0], y[j, 1] = s0, s1
    x = np.empty(2 * n)
    for k in range(n):
        x[2 * perm[k]] = y[k, 0]
        x[2 * perm[k] + 1] = y[k, 1]
    return x


class BlockLDL:
    """LDLᵀ by points of the full symmetric CSC matrices on one pattern at a time.

    ``analyse(indptr, indices)`` takes a pattern (ordering it first if no ordering is
    kept, or ``reorder=True``); ``factor(data)`` factors a matrix on it and returns False on
    a singular pivot block; ``solve(b)``.  ``fill`` is nnz(L) in blocks, ``ordered_fill``
    the same at the pattern the ordering was computed for."""

    def __init__(self, n: int):
        if n % 2:
            raise ValueError(f"BlockLDL needs two dofs per point, got {n} dofs")
        self.n_pts = n // 2
        self.perm = self.pinv = None
        self.fill = self.ordered_fill = 0
        self._sym = None
        self._L = None
        self._factored = False          # L and D hold the factor of the analysed pattern

    def order(self, Gp: np.ndarray, Gi: np.ndarray) -> None:
        """AMD of the point graph, as qdldl computes it for a diagonally dominant (so
        factorable) matrix on that graph."""
        n = self.n_pts
        cols = np.repeat(np.arange(n), np.diff(Gp))
        vals = np.where(Gi == cols, np.diff(Gp)[cols] + 1.0, -1.0)
        M = sp.csc_matrix((vals, Gi, Gp), shape=(n, n))
        perm = qdldl.Solver(sp.triu(M, format="csc"), upper=True).factors()[2].astype(np.int32)
        pinv = np.empty_like(perm)
        pinv[perm] = np.arange(n, dtype=np.int32)
        self.perm, self.pinv = perm, pinv

    def analyse(self, indptr: np.ndarray, indices: np.ndarray, reorder: bool = False) -> None:
        Gp, Gi = _point_graph(indptr, indices, self.n_pts)
        fresh = reorder or self.perm is None
        if fresh:
            self.order(Gp, Gi)
        Cp, Ci, dest, Lp, Rp, Ri, Rs, Li = _analyse(indptr, indices, Gp, Gi, self.perm, self.pinv)
        self._sym = (Cp, Ci, dest, Rp, Ri, Rs, Lp)
        self.fill = int(Lp[-1])
        if fresh:
            self.ordered_fill = self.fill
        self._L = (Li, np.empty((self.fill, 4)), np.empty((self.n_pts, 4)))
        self._factored = False

    def factor(self, data: np.ndarray) -> bool:
        Cp, Ci, dest, Rp, Ri, Rs, Lp = self._sym
        if data.shape[0] != dest.shape[0]:
            raise ValueError(f"BlockLDL.factor: {data.shape[0]} values for a pattern of {dest.shape[0]}")
        Li, Lx, Dinv = self._L
        self._factored = _numeric(Cp, Ci, dest, data, Rp, Ri, Rs, Lp, Li, Lx, Dinv) < 0
        return self._factored

    def solve(self, b: np.ndarray) -> np.ndarray:
        if b.shape != (2 * self.n_pts,):
            raise ValueError(f"BlockLDL.solve: b of shape {b.shape} for {2 * self.n_pts} dofs")
        if not self._factored:
            raise RuntimeError("BlockLDL.solve: no factor (analyse and factor first)")
        Li, Lx, Dinv = self._L
        return _solve(self._sym[6], Li, Lx, Dinv, self.perm, b)
