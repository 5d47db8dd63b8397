"""Effect ``hold``: the FE decks' holding step, so that a scene and its deck load alike.

The CalculiX decks begin with a short step in which every part's centre node is held at its
affine position F̄ X while the plate moves (``decks.full_specimen.FULL_HOLD_STRAIN`` = 0.01 for
the full specimen): it lets the initially tangent contacts close before the parts are free.
A scene with ``loading.hold_strain`` > 0 does the same: in every increment to a strain with
|ε| ≤ hold_strain the centre point of every body — a meshed body's centre node, a rigid
disc's centre — is prescribed (taken out of Newton's unknowns) where the affine predictor
puts it, F̄(ε) X; after it they are free.  The turns of rigid discs stay free, as a held node
leaves a meshed disc free to turn.  σ_eng during the hold is the plate's, as in the deck's
result (there the held nodes carry load too).

On the paper's specimen (docs/sim.md, "Fourteenth session") it matters at the fine level (6 rings,
Δε = 0.005): held, σ_eng is within 10 % RMS of CalculiX's on six seeds of eight (median 8.2 %),
free on none (10–21 %, floppy to −0.04 on some); at the default 4 rings it changes the median
little (11.6 against 11.7 %).
"""

from __future__ import annotations

import numpy as np

from .layout import Layout

__all__ = ["Hold"]


class Hold:
    """``free_at(free, eps)``: Newton's unknowns for the increment to ``eps`` — ``free``
    with the held points' dofs removed while |ε| ≤ hold_strain."""

    name = "hold"

    def __init__(self, layout: Layout, hold_strain: float):
        self.hold_strain = float(hold_strain)
        points = np.concatenate([layout.centre_nodes(), layout.hard_points()]).astype(np.int64)
        self.dofs = np.concatenate([2 * points, 2 * points + 1])

    def holds(self, eps: float) -> bool:
        """Whether the increment to ``eps`` is part of the holding step (1e-12: the schedule's
        waypoint at −hold_strain may round)."""
        return abs(eps) <= self.hold_strain + 1e-12

    def free_at(self, free: np.ndarray, eps: float) -> np.ndarray:
        if not self.holds(eps):
            return free
        out = free.copy()
        out[self.dofs] = False
        return out
