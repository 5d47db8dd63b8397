"""χ windows from a sweep: the intervals where the simulated pair transforms distinctly.

Criterion (stated): a case transforms when the engine's ``transformed`` flag is true —
for the built-in simulator, at the largest strain the state's neighbour fingerprint is
closer to the target pattern than to the affinely squeezed start (pattern match s ≥ ½),
and, where the target has hard–hard contacts (P7' dimers), ≥ 90 % of the hard discs have
the target's number of hard partners (``granular_cli.sim.pattern_match``).  The order
parameter column is s.  A window is a maximal run of
consecutive χ (sorted) whose cases all transformed; its ends are the first and last such χ.
"""

from __future__ import annotations

import math

from ..errors import InputError

__all__ = ["simulated_windows"]


def _truth(v) -> bool | None:
    if v in (True, "True", "true", "1"):
        return True
    if v in (False, "False", "false", "0"):
        return False
    return None


def _number(r: dict, field: str, where: str, optional: bool = False) -> float | None:
    """A row's finite number, or InputError naming the row's case, the field and the value."""
    v = r.get(field)
    if optional and v in (None, ""):
        return None
    try:
        x = float(v)
    except (TypeError, ValueError):
        x = math.nan
    if not math.isfinite(x):
        raise InputError(f"{where}: case {r.get('case_id')!r} has {field} = {v!r}; valid: a finite number "
                         "(the file is damaged or was not written by granular sweep)")
    return x


def simulated_windows(rows: list[dict], pair: str, where: str = "the sweep results") -> tuple[list[tuple[float, float]], list[dict]]:
    """(windows, points) for ``pair``; points are {chi, transformed, order_parameter, error} by χ.
    A χ or order parameter that is not a finite number is InputError naming ``where`` and the case."""
    pts = []
    for r in rows:
        if r.get("pair") != pair:
            continue
        pts.append({"chi": _number(r, "chi", where), "transformed": _truth(r.get("transformed")),
                    "order_parameter": _number(r, "order_parameter", where, optional=True),
                    "error": r.get("error") or ""})
    pts.sort(key=lambda p: p["chi"])
    windows, start, last = [], None, None
    for p in pts:
        if p["transformed"]:
            start = p["chi"] if start is None else start
            last = p["chi"]
        else:
            if start is not None:
                windows.append((start, last))
            start = None
    if start is not None:
        windows.append((start, last))
    return windows, pts
