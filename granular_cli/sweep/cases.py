"""The cases of a sweep: one (pair, χ, θ, strain, engine) each, with a stable id for resuming."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ..errors import InputError

__all__ = ["Case", "parse_range", "make_cases"]


@dataclass(frozen=True)
class Case:
    """One run of a sweep.  ``theta_deg`` None = the design's own θ (rigid-body rearrangement)."""

    pair: str
    chi: float
    strain: float
    engine: str
    theta_deg: float | None = None
    cells: tuple[int, int] = (1, 1)
    mesh_mm: float = 1.0
    mu: float | None = None      # particle friction; None: the engine's default (builtin 0, calculix the table's)

    @property
    def case_id(self) -> str:
        th = "design" if self.theta_deg is None else f"{self.theta_deg:.4f}"
        mu = "" if self.mu is None else f"|mu={self.mu:g}"      # ids of sweeps without --mu unchanged
        return (f"{self.pair}|chi={self.chi:.6f}|theta={th}|eps={self.strain:.4f}|"
                f"{self.engine}|{self.cells[0]}x{self.cells[1]}{mu}")

    def to_dict(self) -> dict:
        d = asdict(self)
        d["cells"] = list(self.cells)
        return d


#: the most values one --chi or --theta may give: a sweep of more cases is a typo (a step of
#: 1e-9 asked for a billion cases and filled the memory before the first ran)
MAX_VALUES = 10_000

#: θ, degrees: the compressive direction from horizontal, a direction of a line
THETA_RANGE = (-180.0, 180.0)


def parse_range(text: str, name: str = "--chi") -> list[float]:
    """``LO:HI:STEP`` (inclusive of HI when it falls on the grid), ``a,b,c``, or one value; at
    most ``MAX_VALUES`` of them."""
    try:
        if ":" in text:
            lo, hi, step = (float(x) for x in text.split(":"))
            if not all(map(math.isfinite, (lo, hi, step))) or step <= 0 or hi < lo:
                raise ValueError
            n = int(math.floor((hi - lo) / step + 1e-9)) + 1
            if n > MAX_VALUES:
                raise InputError(f"{name} = {text!r} gives {n:.3g} values; valid: at most {MAX_VALUES} "
                                 "(a larger STEP or a narrower range)")
            return [round(lo + k * step, 12) for k in range(n)]
        vals = [float(x) for x in text.split(",")]
        if not all(map(math.isfinite, vals)) or len(vals) > MAX_VALUES:
            raise ValueError
        return vals
    except InputError:
        raise
    except ValueError:
        raise InputError(f"{name} = {text!r} is not LO:HI:STEP with STEP > 0 and HI ≥ LO, "
                         f"nor a comma-separated list of at most {MAX_VALUES} numbers") from None


def make_cases(pair: str, chis: list[float], *, strain: float, engine: str,
               thetas: list[float] | None = None, cells=(1, 1), mesh_mm: float = 1.0,
               mu: float | None = None) -> list[Case]:
    """Every (χ, θ) combination; χ must lie in both families' ranges (checked here, before any run)."""
    from ..geometry.pairs import get_pair

    p = get_pair(pair)
    for chi in chis:
        p.initial.check_chi(chi)
        p.final.check_chi(chi)
    if mu is not None:
        from ..sim.scene import check_friction

        check_friction(mu, "--mu")
    from ..documents import MIN_STRAIN

    if not (np.isfinite(strain) and MIN_STRAIN <= strain < 0):         # else every case would fail on its own
        raise InputError(f"--strain = {strain:g} must be compressive, in [{MIN_STRAIN:g}, 0)")
    from ..fabrication.layout import check_unit_cell_size

    if engine != "geometry":                                      # the geometry engine builds no cell
        check_unit_cell_size(*cells, len(p.initial.kinds))         # else every case would fail (or swap) on its own
    lo, hi = THETA_RANGE
    bad = [t for t in (thetas or []) if not lo <= t <= hi]
    if bad:
        raise InputError(f"--theta {bad[0]:g}° is out of range; valid: {lo:g} … {hi:g} degrees from horizontal")
    ths = thetas if thetas else [None]
    return [Case(p.name, float(c), float(strain), engine, None if t is None else float(t), tuple(cells), mesh_mm,
                 None if mu is None else float(mu))
            for c in np.asarray(chis, float) for t in ths]
