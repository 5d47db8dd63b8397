"""Effect ``hold``: the FE decks' holding step, so that a scene and its deck load alike.

The CalculiX decks begin with a short step in which every part's centre node is held at its
affine position F̄ X while the plate moves (``decks.full_specimen.FULL_HOLD_STRAIN`` = 0.01 for
the full specimen): it lets the initially tangent contacts close before the parts are free.
A scene with ``loading.hold_strain`` > 0 does the same: in the first leg's increments up to
ε = −hold_strain (``path.strain_schedule`` ends one there) the centre point of every body — a
meshed body's centre node, a rigid disc's centre — is prescribed (taken out of Newton's
unknowns) where the affine predictor puts it, F̄(ε) X; after them they are free, also when an
unloading path comes back through |ε| ≤ hold_strain.  The turns of rigid discs stay free, as a held node
leaves a meshed disc free to turn.  σ_eng during the hold is the plate's, as in the deck's
result (there the held nodes carry load too).

On the paper's specimen (docs/sim-history.md, "Fourteenth session") it matters at the fourteenth session's fine level (6 rings,
Δε = 0.005): held, σ_eng is within 10 % RMS of CalculiX's on six seeds of eight (median 8.2 %),
free on none of seeds 0–4 (10–21 %, floppy to −0.04 on some); at the default 4 rings it changes the median
little (11.6 against 11.7 %).
"""

from __future__ import annotations

import numpy as np

from .layout import Layout

__all__ = ["Hold"]


class Hold:
    """``free_at(free, k)``: Newton's unknowns for increment ``k`` of the schedule — ``free``
    with the held points' dofs removed in the increments of the holding step, those of the
    first (loading) leg up to −hold_strain (``last_increment``); a path that comes back
    through |ε| ≤ hold_strain is not held again."""

    name = "hold"

    def __init__(self, layout: Layout, hold_strain: float, schedule: np.ndarray):
        self.hold_strain = float(hold_strain)
        points = np.concatenate([layout.centre_nodes(), layout.hard_points()]).astype(np.int64)
        self.dofs = np.concatenate([2 * points, 2 * points + 1])
        self.last = self.last_increment(schedule, self.hold_strain)

    @staticmethod
    def last_increment(schedule: np.ndarray, hold_strain: float) -> int:
        """Index of the schedule's increment that ends the hold (``path.strain_schedule`` puts
        −hold_strain in the first leg; 1e-12: its rounding)."""
        hit = np.flatnonzero(np.abs(np.asarray(schedule) + hold_strain) < 1e-12)
        if not len(hit):
            raise ValueError(f"the schedule has no increment ending on the hold, ε = {-hold_strain:g}")
        return int(hit[0])

    def holds(self, k: int) -> bool:
        """Whether increment ``k`` (and every cut-back part of it) is part of the holding step."""
        return k <= self.last

    def free_at(self, free: np.ndarray, k: int) -> np.ndarray:
        if not self.holds(k):
            return free
        out = free.copy()
        out[self.dofs] = False
        return out
