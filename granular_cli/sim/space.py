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

from ..geometry.neighbours import close_pairs

__all__ = ["PeriodicCell"]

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
