"""From a finished (or stopped) periodic-cell run to σ_eng(ε), P̄(ε) and particle centroids.

P̄ from the summed reactions of the dependent node sets (``periodic_bc.macro_stress``);
in the loading frame P̄* = Q̄ᵀ P̄ Q̄ (paper §4.2), σ_eng = P̄*₁₁, the component along θ.
ε at total time t is t·ε_target (the deck ramps F̄app linearly over total time 1).
Centroids are area-weighted over each particle's quads in the deformed configuration.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import OutputError
from ..geometry.loading import loading_frame
from .deck import read_meta
from .periodic_bc import macro_stress
from .results import read_dat_totals, read_frd_field, read_inp_mesh

__all__ = ["CellResult", "read_cell_result", "particle_centroids", "frd_fields"]


@dataclass(frozen=True)
class CellResult:
    """Macroscopic response of a periodic cell.

    strain : (k,) engineering strain along θ;  stress_MPa : (k,) σ_eng = P̄*₁₁, MPa;
    P : (k, 2, 2) P̄ in the x–y frame, MPa;  P_star : (k, 2, 2) Q̄ᵀP̄Q̄;
    converged : ran to the target strain;  message : the solver's one-line verdict;
    centroid_strain : (j,) and centroids : (j, n_real, 2) mm, deformed real-particle centroids;
    kinds : (n_real,) "L"/"S";  wall_s : solver wall time;
    contact_pressure_MPa : (j,) the largest contact pressure (CPRESS) of each frd increment.
    """

    strain: np.ndarray
    stress_MPa: np.ndarray
    P: np.ndarray
    P_star: np.ndarray
    converged: bool
    message: str
    centroid_strain: np.ndarray
    centroids: np.ndarray
    kinds: tuple[str, ...]
    wall_s: float = float("nan")
    contact_pressure_MPa: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def at(self, strain: float) -> float:
        """σ_eng interpolated at ``strain`` (NaN outside the range reached)."""
        return stress_at(self.strain, self.stress_MPa, strain)

    def to_dict(self) -> dict:
        return {"strain": self.strain.tolist(), "stress_MPa": self.stress_MPa.tolist(),
                "P_MPa": self.P.tolist(), "P_star_MPa": self.P_star.tolist(), "converged": self.converged,
                "message": self.message, "wall_s": self.wall_s,
                "max_contact_pressure_MPa": self.contact_pressure_MPa.tolist(),
                "centroids": {"strain": self.centroid_strain.tolist(), "kinds": list(self.kinds),
                              "xy_mm": self.centroids.tolist()}}


def stress_at(strains: np.ndarray, stresses: np.ndarray, strain: float) -> float:
    """σ_eng interpolated at ``strain`` along a run whose strain decreases (NaN outside it)."""
    s, v = strains[::-1], stresses[::-1]  # strain decreases: make it increase
    if len(s) == 0 or strain < s[0] - 1e-12 or strain > s[-1] + 1e-12:
        return float("nan")
    return float(np.interp(strain, s, v))


def _polygon_centroid(xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Areas (m,) and centroids (m, 2) of quads xy (m, 4, 2) by the shoelace formula."""
    x, y = xy[..., 0], xy[..., 1]
    x1, y1 = np.roll(x, -1, 1), np.roll(y, -1, 1)
    cross = x * y1 - x1 * y
    a = 0.5 * cross.sum(1)
    cx = ((x + x1) * cross).sum(1) / (6 * a)
    cy = ((y + y1) * cross).sum(1) / (6 * a)
    return a, np.stack([cx, cy], 1)


def particle_centroids(meta: dict, nodes: dict, elems: dict, disp: dict[int, np.ndarray]) -> np.ndarray:
    """(k, n_real, 2) deformed centroids of the real particles over the k frd increments."""
    real = [p for p in meta["particles"] if p[5] == 0 and p[6] == 0]
    k = len(next(iter(disp.values()))) if disp else 0
    out = np.zeros((k, len(real), 2))
    for j, p in enumerate(real):
        eids = range(p[9], p[10] + 1)
        conn = np.array([elems[e] for e in eids])
        X = np.array([[nodes[n] for n in q] for q in conn])  # (m, 4, 2)
        U = np.array([[disp[n][:, :2] for n in q] for q in conn])  # (m, 4, k, 2)
        for i in range(k):
            a, c = _polygon_centroid(X + U[:, :, i, :])
            out[i, j] = (a[:, None] * c).sum(0) / a.sum()
    return out


def read_cell_result(deck: Path, *, converged: bool = True, message: str = "", wall_s: float = float("nan"),
                     centroids: bool = True) -> CellResult:
    """Read the ``.dat`` (and ``.frd``) next to a periodic-cell ``deck`` written by granular."""
    deck = Path(deck)
    meta = read_meta(deck)
    if meta.get("model") not in ("unit-cell", "homogeneous-cell"):
        raise OutputError(f"deck {str(deck)!r} is a {meta.get('model')!r} model; this reader needs a periodic cell")
    totals = read_dat_totals(deck.with_suffix(".dat"))
    sets = {name: tuple(shift) for name, shift in meta["dep_sets"].items()}
    missing = [n for n in sets if n not in totals]
    if missing:
        raise OutputError(f"{deck.with_suffix('.dat').name} has no reaction totals for {', '.join(missing)} "
                          "(the run stopped before its first increment?)")
    times = totals[missing and "" or next(iter(sets))][0]
    n = min(len(totals[name][0]) for name in sets)
    Ps = []
    for i in range(n):
        rf = {shift: totals[name][1][i] for name, shift in sets.items()}
        Ps.append(macro_stress(rf, meta["A1"], meta["A2"], meta["thickness_mm"]))
    P = np.array(Ps).reshape(-1, 2, 2)
    strain = times[:n] * float(meta["strain"])
    Q = loading_frame(float(meta.get("theta_deg") or 0.0))
    P_star = np.einsum("ji,kjl,lm->kim", Q, P, Q)
    kinds = tuple(p[0] for p in meta.get("particles", []) if p[5] == 0 and p[6] == 0)
    c_strain, cents, cpress = frd_fields(deck, meta, centroids)
    return CellResult(strain, P_star[:, 0, 0].copy(), P, P_star, converged, message, c_strain, cents, kinds,
                      wall_s, cpress)


def frd_fields(deck: Path, meta: dict, centroids: bool = True):
    """(centroid strains (j,), centroids (j, n, 2) mm, largest contact pressure per increment (j,) MPa)
    from the job's ``.frd`` next to ``deck``; empty arrays where the file or field is missing."""
    c_strain, cents, cpress = np.zeros(0), np.zeros((0, 0, 2)), np.zeros(0)
    frd = Path(deck).with_suffix(".frd")
    if not frd.exists():
        return c_strain, cents, cpress
    if centroids and meta.get("particles"):
        t, disp = read_frd_field(frd, "DISP")
        if disp:
            nodes, elems = read_inp_mesh(deck)
            cents = particle_centroids(meta, nodes, elems, disp)
            c_strain = t * float(meta["strain"])
    _, contact = read_frd_field(frd, "CONTACT")
    if contact:
        cpress = np.max([v[:, 3] for v in contact.values()], axis=0)  # COPEN, CSLIP1, CSLIP2, CPRESS, ...
    return c_strain, cents, cpress
