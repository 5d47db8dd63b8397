"""What accuracy costs in time: the simulator at increasing resolution, each level's σ_eng(ε)
error against a reference curve (the finest CalculiX run, or the finest built-in level).

Error measure (stated): RMS over the reference's increments in [lo, 0) of the difference
of σ_eng, divided by the RMS of the reference there (curves interpolated in ε, with the
unloaded state σ = 0 at ε = 0 added to ours).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .specimen_scene import FIXTURE_FINE_D_STRAIN, FIXTURE_FINE_FRICTION_PASSES, FIXTURE_FINE_RINGS

__all__ = ["FIXTURE_LEVELS", "LEVELS", "Level", "MEASURED_FIXTURE_LEVELS", "difference_shares", "fixture_level",
           "fixture_level_text", "fixture_level_trust", "level_label",
           "line_contact_force", "relative_rms", "run_fixture_levels", "run_levels"]

#: (mesh rings per soft disc, strain increment), coarse to fine
LEVELS: tuple[tuple[int, float], ...] = ((4, 0.02), (6, 0.02), (8, 0.02), (8, 0.01), (12, 0.01), (16, 0.005))

#: levels of the full specimen in its fixture, coarse to fine, as (mesh rings per soft piece,
#: friction passes, Δε or None for the fixture's default ``FIXTURE_D_STRAIN``): 3 and 4 rings (the
#: defaults) at 0.02, 5 rings at 0.01, and the fine level (``--fine``: 5 rings at 0.01 with one
#: friction pass); times and errors in docs/sim.md ("Which level to pick")
FIXTURE_LEVELS: tuple = ((3, 0, None), (4, 0, None), (5, 0, 0.01),
                         (FIXTURE_FINE_RINGS, FIXTURE_FINE_FRICTION_PASSES, FIXTURE_FINE_D_STRAIN))


#: what each fixture level measured against CalculiX on the paper's specimen (μ = 0.1, the decks'
#: hold, RMS of σ_eng over −0.01 … −0.2 against the 1.25 mm run): (rings, Δε, friction passes) ->
#: the figure, as docs/sim.md "Which level to pick" reports it (sixteenth to eighteenth sessions)
MEASURED_FIXTURE_LEVELS: dict[tuple[int, float, int], str] = {
    (4, 0.02, 0): "median 12.1 % (11.3–20.5 %, seeds 0–7)",
    (4, 0.01, 0): "11.2–22.0 % (seeds 0–3)",
    (4, 0.01, 1): "9.7–11.3 % (seeds 0–3)",
    (4, 0.005, 0): "median 10.6 % (9.6–11.3 %, seeds 0–7)",
    (4, 0.005, 1): "10.9–11.4 % (seeds 0–3)",
    (5, 0.02, 0): "12.7–23.5 % (seeds 0–3)",
    (5, 0.02, 1): "8.4–23.1 % (seeds 0–3)",
    (5, 0.0125, 1): "8.0–8.8 % (seeds 0–3)",
    (5, 0.01, 0): "median 10.5 % (10.1–10.8 %, seeds 0–7)",
    (5, 0.01, 1): "median 8.3 % (8.1–8.6 %, seeds 0–7)",
    (5, 0.0075, 0): "median 10.5 % (8.5–11.2 %, seeds 0–7)",
    (5, 0.005, 0): "median 8.7 % (8.4–10.2 %, seeds 0–7)",
    (6, 0.01, 0): "13.5–15.0 % (seeds 0–3)",
    (6, 0.005, 0): "median 8.3 % (5.8–11.6 %, seeds 0–7)",
}


def _passes_text(passes: int) -> str:
    """", 1 friction pass", ", 2 friction passes", or "" for none."""
    return f", {passes} friction pass{'es' if passes > 1 else ''}" if passes else ""


def level_label(rings: int, d_strain: float, passes: int = 0) -> str:
    """A fixture level as docs/sim.md's table names it: "5 rings, Δε 0.01[, 1 friction pass]"."""
    return f"{rings} rings, Δε {d_strain:g}" + _passes_text(passes)


def fixture_level_trust(rings: int, d_strain: float, passes: int = 0, other: str = "") -> str:
    """One sentence: how far a fixture scene at ``rings``, ``d_strain`` and ``passes`` friction
    passes was from CalculiX on the paper's specimen (``MEASURED_FIXTURE_LEVELS``), or that it was
    not measured, with the levels that were.  ``other``: what else the scene has that the
    measured levels had not (e.g. "arc contact samples"), so that no figure is its own."""
    key = (int(rings), round(float(d_strain), 6), int(passes))
    where = "on the paper's specimen with μ = 0.1, against CalculiX 1.25 mm (docs/sim.md, \"Which level to pick\")"
    label = level_label(*key) + (f", with {other}" if other else "")
    if key in MEASURED_FIXTURE_LEVELS and not other:
        return f"this level ({label}) was {MEASURED_FIXTURE_LEVELS[key]} RMS in σ_eng {where}"
    fine = (FIXTURE_FINE_RINGS, FIXTURE_FINE_D_STRAIN, FIXTURE_FINE_FRICTION_PASSES)
    return (f"this level ({label}) was not measured against CalculiX; measured {where}: "
            f"4 rings, Δε 0.02 (the defaults) {MEASURED_FIXTURE_LEVELS[(4, 0.02, 0)]}, "
            f"{level_label(*fine)} (--fine) {MEASURED_FIXTURE_LEVELS[fine]}")


def fixture_level(level) -> tuple[int, int, float | None]:
    """(rings, friction passes, Δε or None for the scene's default) of a ``FIXTURE_LEVELS`` entry:
    rings, (rings, passes) or (rings, passes, Δε)."""
    if isinstance(level, int):
        return level, 0, None
    rings, passes, *d = level
    return int(rings), int(passes), (float(d[0]) if d and d[0] is not None else None)


def fixture_level_text(level) -> str:
    """A level as ``bench accuracy --rings`` writes it: R, R:P, R@Δε or R:P@Δε."""
    rings, passes, d = fixture_level(level)
    return f"{rings}" + (f":{passes}" if passes else "") + (f"@{d:g}" if d is not None else "")


@dataclass(frozen=True)
class Level:
    name: str
    engine: str
    wall_s: float
    dof: int
    strain: np.ndarray
    stress_MPa: np.ndarray
    error: float | None = None
    converged: bool = True        # False: the run stopped before its target strain

    def to_dict(self) -> dict:
        return {"name": self.name, "engine": self.engine, "wall_s": self.wall_s, "dof": self.dof,
                "error": self.error, "converged": self.converged, "strain": self.strain.tolist(),
                "stress_MPa": self.stress_MPa.tolist()}


def line_contact_force(delta: float, R: float, E: float) -> float:
    """Force per unit thickness (N/mm) that presses a disc of radius R (mm) and modulus E
    (MPa) between two rigid frictionless plates by a total approach ``delta`` (mm), plane
    stress: Johnson, Contact Mechanics (1985) §5.6, δ = (2f/πE)(2 ln(4R/a) − 1) with the
    contact half-width a = √(4fR/πE) (E* = E on a rigid plate), inverted by bisection."""
    def approach(f):
        a = math.sqrt(4.0 * f * R / (math.pi * E))
        return 2.0 * f / (math.pi * E) * (2.0 * math.log(4.0 * R / a) - 1.0)

    lo, hi = 1e-9 * E * R, 10.0 * E * R
    for _ in range(100):
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if approach(mid) < delta else (lo, mid)
    return lo


def _on_reference(strain, stress, ref_strain, ref_stress, lo: float):
    """(ε_ref, our σ interpolated there, σ_ref) over the reference increments in [lo, 0), with the
    unloaded state σ = 0 at ε = 0 added to ours."""
    e = np.concatenate([[0.0], np.asarray(strain, float)])
    s = np.concatenate([[0.0], np.asarray(stress, float)])
    order = np.argsort(e)
    ref_strain, ref_stress = np.asarray(ref_strain, float), np.asarray(ref_stress, float)
    sel = (ref_strain >= lo - 1e-9) & (ref_strain < 0)
    if not sel.any():
        raise ValueError(f"the reference has no increment in [{lo}, 0)")
    return ref_strain[sel], np.interp(ref_strain[sel], e[order], s[order]), ref_stress[sel]


def relative_rms(strain, stress, ref_strain, ref_stress, lo: float = -0.2) -> float:
    """RMS(σ − σ_ref) / RMS(σ_ref) over the reference increments in [lo, 0)."""
    _, ours, ref = _on_reference(strain, stress, ref_strain, ref_stress, lo)
    return float(np.sqrt(np.mean((ours - ref) ** 2)) / np.sqrt(np.mean(ref ** 2)))


def difference_shares(strain, stress, ref_strain, ref_stress, edges, lo: float = -0.2) -> np.ndarray:
    """Where ``relative_rms``'s difference lies: the share of Σ(σ − σ_ref)² over the reference
    increments in [lo, 0) that falls in each strain window [edges[k + 1], edges[k]) (``edges``
    decreasing from 0, e.g. (0, −0.06, −0.12, −0.2); the last window is closed at lo).  The
    shares of windows that cover [lo, 0) sum to 1; all are 0 when the curves agree."""
    es, ours, ref = _on_reference(strain, stress, ref_strain, ref_stress, lo)
    d2 = (ours - ref) ** 2
    edges = np.asarray(edges, float)
    out = np.zeros(len(edges) - 1)
    for k in range(len(out)):
        last = k == len(out) - 1
        w = (es < edges[k]) & ((es >= edges[k + 1] - 1e-9) if last else (es >= edges[k + 1]))
        out[k] = d2[w].sum()
    total = d2.sum()
    return out / total if total > 0 else out


def run_levels(design, soft, hard, *, strain: float = -0.2, mu: float = 0.0, levels=LEVELS,
               on_level=None) -> list[Level]:
    """Run the built-in simulator on the design's unit cell at each (rings, Δε) level to
    ``strain``, with particle friction μ."""
    from ..documents import SceneResolution
    from .scene import scene_from_design

    return [_timed_level(f"built-in {rings} rings, Δε {d:g}",
                         scene_from_design(design, soft, hard, strain=strain, d_strain=d, mu=mu,
                                           resolution=SceneResolution(rings=rings)), on_level)
            for rings, d in levels]


def run_fixture_levels(specimen, soft, hard, *, strain: float = -0.2, mu: float = 0.1,
                       levels=FIXTURE_LEVELS, on_level=None) -> list[Level]:
    """Run the built-in simulator on ``specimen`` in its fixture at each level to ``strain``,
    with particle and wall friction μ (the paper's FE: 0.1).  A level is a mesh (rings), or
    (rings, friction passes[, Δε]) — ``SceneResolution.friction_passes``, with friction only
    (``fixture_level``)."""
    from ..documents import SceneResolution
    from .specimen_scene import FIXTURE_MAX_ITERATIONS, scene_from_specimen

    out = []
    for level in levels:
        rings, passes, d = fixture_level(level)
        name = f"built-in {rings} rings" + _passes_text(passes) + (f", Δε {d:g}" if d is not None else "")
        scene = scene_from_specimen(specimen, soft, hard, strain=strain, mu=mu, mu_wall=mu,
                                    **({} if d is None else {"d_strain": d}),
                                    resolution=SceneResolution(rings=rings, max_iterations=FIXTURE_MAX_ITERATIONS,
                                                               friction_passes=passes))
        out.append(_timed_level(name, scene, on_level))
    return out


def _timed_level(name: str, scene, on_level) -> Level:
    """One built-in level: ``scene`` simulated and timed (the run alone, not the scene's making)."""
    from .simulate import simulate

    t = time.perf_counter()
    r = simulate(scene)
    lv = Level(name, "builtin", time.perf_counter() - t, r.n_dof, r.strain, r.stress_MPa,
               converged=bool(r.converged.all()))
    if on_level:
        on_level(lv)
    return lv
