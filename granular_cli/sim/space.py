"""The periodic cell: lattice under F̄, image shifts, neighbour candidates, virial.

Bodies are stored with absolute coordinates and are never wrapped: an element always
lies inside its own disc, so only interactions see the periodicity.  An interaction
between body i and the image of body j shifted by n = (n1, n2) lattice vectors uses
s = F̄ L0 n, with L0 = [A1 A2] the undeformed supercell.  With positions held fixed
the energy depends on F̄ only through these shifts, so at equilibrium (envelope
theorem) the macroscopic first Piola stress is the virial of the cross-cell forces

    P̄ = (1/A0) ∂W/∂F̄ = (1/A0) Σ_c (∂E_c/∂s_c) ⊗ (L0 n_c)        (per unit thickness)

— the discrete counterpart of the paper's "forces at the virtual nodes" (§3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["PeriodicCell", "close_pairs", "DENSE_PAIRS"]

#: image shifts searched: |n_i| ≤ 2 covers bodies that drift up to a cell away.
_REACH = 2


@dataclass(frozen=True)
class PeriodicCell:
    """L0 : (2, 2) float, mm, supercell vectors as columns (A1 = m1 a1, A2 = m2 a2)."""

    L0: np.ndarray
    name = "periodic-cell"    # the effect whose time the candidate refresh and predictor count as
    periodic = True

    @property
    def area(self) -> float:
        return float(abs(np.linalg.det(self.L0)))

    def lattice(self, F: np.ndarray) -> np.ndarray:
        return F @ self.L0

    def shifts(self, F: np.ndarray, n: np.ndarray) -> np.ndarray:
        """(k, 2) current image shifts for integer vectors n (k, 2)."""
        return n @ self.lattice(F).T

    def candidates(self, F: np.ndarray, ci: np.ndarray, ri: np.ndarray, cj: np.ndarray, rj: np.ndarray,
                   margin: float, same: bool, ordered: bool = False):
        """Pairs (i, j, n) with |ci − cj − s(n)| < ri + rj + margin.

        ``same`` : the two sets are the same bodies; then (i, i, 0) is dropped and,
        unless ``ordered`` (for one-pass node-to-segment laws, which need both (i, j, n)
        and (j, i, −n)), each unordered pair is kept once (i < j, or i == j with n > 0
        lexicographically).  Returns i (k,), j (k,), n (k, 2) int.
        """
        rng = np.arange(-_REACH, _REACH + 1)
        nn = np.array([(a, b) for a in rng for b in rng])
        s = self.shifts(F, nn)
        I, J, K = close_pairs(ci, ri, cj, rj, margin, s)
        n = nn[K]
        if same and ordered:
            keep = ~((I == J) & (n[:, 0] == 0) & (n[:, 1] == 0))
            I, J, n = I[keep], J[keep], n[keep]
        elif same:
            keep = (I < J) | ((I == J) & ((n[:, 0] > 0) | ((n[:, 0] == 0) & (n[:, 1] > 0))))
            I, J, n = I[keep], J[keep], n[keep]
        return I, J, n

    def free_dofs(self, n_dof: int) -> np.ndarray:
        """(n_dof,) bool: node 0 of soft body 0 pinned — the periodic energy is translation
        invariant; this removes that null mode and nothing else."""
        free = np.ones(n_dof, dtype=bool)
        free[:2] = False
        return free

    def virial(self, dE_ds: np.ndarray, n: np.ndarray) -> np.ndarray:
        """∂W/∂F̄ (2, 2) from per-pair ∂E/∂s (k, 2) and their lattice vectors n (k, 2)."""
        if len(n) == 0:
            return np.zeros((2, 2))
        return dE_ds.T @ (n @ self.L0.T)


#: above this many (i, j, shift) distances a candidate search asks a k-d tree instead of measuring
#: them all (a 1 × 3000 cell's 9000 discs and 25 shifts made 2·10⁹ of them: 24 GB); below it the
#: dense search is the faster, and the paper's scenes keep it
DENSE_PAIRS = 400_000


def close_pairs(ci: np.ndarray, ri: np.ndarray, cj: np.ndarray, rj: np.ndarray, margin: float,
                shifts: np.ndarray | None = None):
    """(I, J, K): every i, j and shift k with |ci − cj − shifts[k]| < ri + rj + margin, in the
    order np.nonzero gives on the dense (i, j, k) array (I, then J, then K) — the same pairs in
    the same order whichever way they are found (a test holds the two equal).  ``shifts`` None:
    one zero shift."""
    s = np.zeros((1, 2)) if shifts is None else np.asarray(shifts, dtype=float)
    if len(ci) * len(cj) * len(s) <= DENSE_PAIRS or not len(ci) or not len(cj):
        d = ci[:, None, None, :] - cj[None, :, None, :] - s[None, None, :, :]
        ok = np.linalg.norm(d, axis=-1) < (ri[:, None, None] + rj[None, :, None] + margin)
        return np.nonzero(ok)
    from scipy.spatial import cKDTree

    tree = cKDTree(cj)
    reach = ri + float(rj.max()) + margin           # no pair beyond it can qualify
    parts = []
    for k, sk in enumerate(s):                      # ci − s_k near cj
        near = tree.query_ball_point(ci - sk, reach, return_sorted=False)
        counts = np.fromiter((len(v) for v in near), dtype=np.intp, count=len(near))
        if not counts.sum():
            continue
        I = np.repeat(np.arange(len(ci)), counts)
        J = np.concatenate([np.asarray(v, dtype=np.intp) for v in near])
        d = ci[I] - cj[J] - sk                      # the dense test, on the same numbers
        keep = np.linalg.norm(d, axis=-1) < (ri[I] + rj[J] + margin)
        parts.append((I[keep], J[keep], np.full(int(keep.sum()), k, dtype=np.intp)))
    if not parts:
        z = np.zeros(0, dtype=np.intp)
        return z, z, z
    I, J, K = (np.concatenate(v) for v in zip(*parts))
    order = np.lexsort((K, J, I))
    return I[order], J[order], K[order]

