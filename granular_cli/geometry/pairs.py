"""Transformation pairs within a particle-ratio group (paper §4.1) and their χ windows.

A pair initial → final is a candidate when compaction raises the density:
ψ(final) > ψ(initial) somewhere on the common χ range.  The density-feasible χ
interval(s) come from root finding (``scipy.optimize.brentq``) on ψ_final − ψ_initial
over the smooth pieces between the branch points of both families.  Assumption,
checked by a dense scan in the tests: at most one sign change per smooth piece.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from itertools import permutations

from ..errors import PatternError
from .families import FAMILIES, Family, family
from .names import format_pair, parse_pair

__all__ = ["Pair", "PAPER_WINDOWS", "pairs_in_group", "get_pair", "density_window", "all_pairs"]

#: χ windows where the paper's unit-cell FE found a distinctive transformation, with the
#: loading angle it quotes (paper §4.2, Fig. 6).  Reference data, not computed here.
PAPER_WINDOWS: dict[str, dict] = {
    "P8'->P7'": {"chi": (0.20, 0.46), "theta_deg": (30.0, 30.0)},
    "P8'->P3'": {"chi": (0.40, 0.60), "theta_deg": (0.0, 0.0)},
    "P7'->P3'": {"chi": (0.40, 0.60), "theta_deg": (-23.0, -8.3)},
    "P3'->P7'": {"chi": (0.20, 0.46), "theta_deg": (45.9, 72.3)},
}
PAPER_SOURCE = "paper §4.2 and Fig. 6 (unit-cell FE, ABAQUS/Standard)"

#: A density gain no larger than this is none (rounding at a window's end, where the families meet).
_GAIN_TOL = 1e-12

#: Relative nudge off an end where ψ_final − ψ_initial vanishes identically (χ8, 1).
_END_NUDGE = 1e-9


@dataclass(frozen=True)
class Pair:
    """A transformation pair and its density-feasible χ intervals."""

    initial: Family
    final: Family
    density_window: tuple[tuple[float, float], ...]

    @property
    def name(self) -> str:
        return format_pair(self.initial.name, self.final.name)

    @property
    def paper_window(self) -> tuple[float, float] | None:
        ref = PAPER_WINDOWS.get(self.name)
        return None if ref is None else ref["chi"]

    def feasible(self, chi: float) -> bool:
        """Compaction raises the density at χ: inside a window and ψ_final > ψ_initial there —
        not at a window's end where the two families meet (ψ equal, Ū = identity)."""
        return (any(lo <= chi <= hi for lo, hi in self.density_window)
                and self.final.density(chi) - self.initial.density(chi) > _GAIN_TOL)

    def to_dict(self) -> dict:
        return {
            "pair": self.name,
            "initial": self.initial.name,
            "final": self.final.name,
            "group": self.initial.ratio,
            "density_window": [list(w) for w in self.density_window],
            "paper_window": list(self.paper_window) if self.paper_window else None,
        }


def density_window(initial: Family, final: Family) -> tuple[tuple[float, float], ...]:
    """χ intervals of the common range where ψ_final > ψ_initial."""
    from scipy.optimize import brentq     # here, not at import: scipy.optimize is a tenth of a second of every start

    lo = max(initial.chi_range[0], final.chi_range[0])
    hi = min(initial.chi_range[1], final.chi_range[1])
    if lo >= hi:
        return ()
    cuts = sorted({lo, hi, *(s for s in initial.switches + final.switches if lo < s < hi)})

    def gain(chi: float) -> float:
        return final.density(chi) - initial.density(chi)

    roots = []
    for a, b in zip(cuts[:-1], cuts[1:]):
        ga, gb = gain(a), gain(b)
        if ga == 0.0:  # the families meet at this end: look just inside
            ga = gain(a + _END_NUDGE * (b - a))
        if gb == 0.0:
            gb = gain(b - _END_NUDGE * (b - a))
        if ga * gb < 0.0:
            roots.append(brentq(gain, a, b, xtol=1e-15, rtol=1e-15))
    edges = [lo, *roots, hi]
    out = []
    for a, b in zip(edges[:-1], edges[1:]):
        if gain(0.5 * (a + b)) > 0.0:
            if out and abs(out[-1][1] - a) < 1e-15:
                out[-1] = (out[-1][0], b)
            else:
                out.append((a, b))
    return tuple(out)


@lru_cache(maxsize=None)
def _pair(initial: str, final: str) -> Pair:
    fi, ff = FAMILIES[initial], FAMILIES[final]
    return Pair(fi, ff, density_window(fi, ff))


def all_pairs() -> list[Pair]:
    """Every density-feasible pair of every group with constructed families."""
    out = []
    for a, b in permutations(FAMILIES, 2):
        if FAMILIES[a].ratio == FAMILIES[b].ratio:
            p = _pair(a, b)
            if p.density_window:
                out.append(p)
    return out


def pairs_in_group(ratio: str) -> list[Pair]:
    from .compact import GROUPS

    if ratio not in GROUPS:
        raise PatternError(f"unknown group {ratio!r} (valid: {', '.join(GROUPS)})")
    return [p for p in all_pairs() if p.initial.ratio == ratio]


def get_pair(text: str) -> Pair:
    """The pair named ``text`` (``P8'->P7'``, ``P8p-P7p``), or ``PatternError`` listing valid ones."""
    initial, final = parse_pair(text)
    valid = ", ".join(p.name for p in all_pairs())
    fi, ff = family(initial), family(final)
    if fi.ratio != ff.ratio:
        raise PatternError(f"pair {text!r} crosses groups ({fi.ratio} -> {ff.ratio}); valid pairs: {valid}")
    p = _pair(fi.name, ff.name)
    if not p.density_window:
        raise PatternError(f"pair {text!r} never raises the packing density; valid pairs: {valid}")
    return p
