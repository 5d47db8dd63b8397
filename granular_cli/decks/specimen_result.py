"""From a finished (or stopped) full-specimen run to σ_eng(ε_eng), the wall forces and centroids.

The paper's engineering measures of the specimen test (section 3):
ε_eng = u_plate / H0 and σ_eng = F_plate / (W0 T0), with F_plate the y-reaction of the top
plate (summed RF over the plate's node set, which belongs to elements: ccx reports zero RF
elsewhere), W0 the cavity width and T0 the thickness.  Compression is negative for both.
The deck moves the plate linearly over total time 1, so ε_eng(t) = t ε_target.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import OutputError
from .cell_result import frd_fields, stress_at
from .deck import read_meta
from .results import read_dat_totals

__all__ = ["SpecimenResult", "read_specimen_result", "engineering_stress"]


def engineering_stress(plate_force_N, width_mm: float, thickness_mm: float) -> np.ndarray:
    """σ_eng = F / (W0 T0), MPa, for plate y-forces F (N) (paper, section 3)."""
    return np.asarray(plate_force_N, float) / (float(width_mm) * float(thickness_mm))


@dataclass(frozen=True)
class SpecimenResult:
    """Response of the full specimen in its fixture.

    strain : (k,) ε_eng = u_plate / H0;  stress_MPa : (k,) σ_eng = F_plate / (W0 T0);
    plate_force_N : (k,) y-reaction of the plate (negative: it pushes down);
    wall_forces_N : {wall: (k, 2)} summed reactions of BOTTOM, LEFT, RIGHT, PLATE;
    converged, message, wall_s : as ``CellResult``;
    centroid_strain : (j,), centroids : (j, n_parts, 2) mm deformed part centroids, kinds (n_parts,);
    contact_pressure_MPa : (j,) the largest contact pressure of each frd increment;
    hold_strain : the first step held the part centres up to this ε (≤ 0; 0 without a hold):
    σ_eng there is carried partly by the held nodes, the specimen's curve starts after it.
    """

    strain: np.ndarray
    stress_MPa: np.ndarray
    plate_force_N: np.ndarray
    wall_forces_N: dict
    converged: bool
    message: str
    centroid_strain: np.ndarray
    centroids: np.ndarray
    kinds: tuple[str, ...]
    wall_s: float = float("nan")
    contact_pressure_MPa: np.ndarray = field(default_factory=lambda: np.zeros(0))
    hold_strain: float = 0.0

    @property
    def released(self) -> np.ndarray:
        """(k,) bool: the points after the holding step (the specimen's own response)."""
        return self.strain < self.hold_strain - 1e-12 if self.hold_strain < 0 else np.ones(len(self.strain), bool)

    def at(self, strain: float) -> float:
        """σ_eng interpolated at ``strain`` (NaN outside the range reached)."""
        return stress_at(self.strain, self.stress_MPa, strain)

    def to_dict(self) -> dict:
        return {"model": "full", "strain": self.strain.tolist(), "stress_MPa": self.stress_MPa.tolist(),
                "plate_force_N": self.plate_force_N.tolist(),
                "wall_forces_N": {k: v.tolist() for k, v in self.wall_forces_N.items()},
                "converged": self.converged, "message": self.message, "wall_s": self.wall_s,
                "hold_strain": self.hold_strain, "released": self.released.tolist(),
                "max_contact_pressure_MPa": self.contact_pressure_MPa.tolist(),
                "centroids": {"strain": self.centroid_strain.tolist(), "kinds": list(self.kinds),
                              "xy_mm": self.centroids.tolist()}}


def read_specimen_result(deck: Path, *, converged: bool = True, message: str = "", wall_s: float = float("nan"),
                         centroids: bool = True) -> SpecimenResult:
    """Read the ``.dat`` (and ``.frd``) next to a full-specimen ``deck`` written by granular."""
    deck = Path(deck)
    meta = read_meta(deck)
    if meta.get("model") != "full":
        raise OutputError(f"deck {str(deck)!r} is a {meta.get('model')!r} model; this reader needs model 'full'")
    dat = deck.with_suffix(".dat")
    totals = read_dat_totals(dat)
    sets = meta["wall_sets"]
    plate = meta["plate_set"]
    if plate not in totals:
        raise OutputError(f"{dat.name} has no reaction totals for {plate} (the run stopped before its first increment?)")
    times, F = totals[plate]
    n = len(times)
    walls = {name: totals[s][1][:n, :2] for name, s in sets.items() if s in totals}
    strain = times * float(meta["strain"])
    force = F[:, 1].copy()
    stress = engineering_stress(force, meta["width_mm"], meta["thickness_mm"])
    kinds = tuple(p[0] for p in meta.get("particles", []))
    c_strain, cents, cpress = frd_fields(deck, meta, centroids)
    return SpecimenResult(strain, stress, force, walls, converged, message, c_strain, cents, kinds, wall_s, cpress,
                          float(meta.get("hold_strain", 0.0)))
