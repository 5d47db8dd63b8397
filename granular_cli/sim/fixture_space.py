"""The fixture: a rectangular cavity [0, W0] × [0, H0] with no periodic images.

Stands where ``space.PeriodicCell`` stands for a unit cell, with the same interface,
so the contact pieces run unchanged: ``candidates`` is a plain (brute-force, numpy)
neighbour search with every image vector n = 0, ``shifts`` are zero and the contact
virial is zero (no contact crosses a cell boundary).  The loading enters through the
walls (``walls.Walls``): F̄ = diag(1, 1 + ε) (``applied_gradient(90°, ε)``) places the
top wall, the plate, at y = F̄₂₂ H0; the other three walls are fixed.  Then

    ∂W/∂F̄₂₂ = H0 ∂W/∂y_plate = −H0 f_plate,

f_plate the force per mm of thickness (N/mm) the specimen pushes the plate up with, and
P̄ = (1/A0) ∂W/∂F̄ with A0 = W0 H0 gives P̄₂₂ = −f_plate / W0 = σ_eng: the plate force per
unit thickness over the initial width (= plate force / (W0 T0)), negative in compression,
at ε_eng = plate displacement / H0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry.neighbours import close_pairs

__all__ = ["FixtureSpace"]


@dataclass(frozen=True)
class FixtureSpace:
    """width, height : W0, H0 (mm), the undeformed cavity; origin at its lower-left corner."""

    width: float
    height: float
    name = "walls"            # the effect whose time the candidate refresh and predictor count as
    periodic = False

    @property
    def area(self) -> float:
        """A0 = W0 H0 (mm²): P̄ = ∂W/∂F̄ / A0."""
        return self.width * self.height

    @property
    def L0(self) -> np.ndarray:
        """(2, 2) cavity sides as columns (for drawing; nothing is periodic)."""
        return np.diag([self.width, self.height])

    def plate(self, F: np.ndarray) -> float:
        """Current y of the top wall (mm)."""
        return float(F[1, 1]) * self.height

    def shifts(self, F: np.ndarray, n: np.ndarray) -> np.ndarray:
        return np.zeros((len(n), 2))

    def candidates(self, F: np.ndarray, ci: np.ndarray, ri: np.ndarray, cj: np.ndarray, rj: np.ndarray,
                   margin: float, same: bool, ordered: bool = False):
        """Pairs (i, j, 0) with |ci − cj| < ri + rj + margin (``space.PeriodicCell.candidates``
        without images): ``same`` drops i == j and, unless ``ordered``, keeps i < j."""
        I, J, _ = close_pairs(ci, ri, cj, rj, margin)
        if same:
            keep = (I != J) if ordered else (I < J)
            I, J = I[keep], J[keep]
        return I, J, np.zeros((len(I), 2), dtype=int)

    def virial(self, dE_ds: np.ndarray, n: np.ndarray) -> np.ndarray:
        return np.zeros((2, 2))

    def free_dofs(self, n_dof: int) -> np.ndarray:
        """(n_dof,) bool: nothing is pinned — the walls hold the specimen."""
        return np.ones(n_dof, dtype=bool)
