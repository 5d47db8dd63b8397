"""The strain schedule: from 0 through the scene's waypoints in steps ≤ d_strain.

A path that comes back (``(-0.3, 0.0)``) is the ``unloading`` effect: the same
increments run in reverse, each warm-started from the loaded state.  A holding step
(``SceneLoading.hold_strain``, effect ``hold``) ends on an increment of its own: its strain
is a waypoint.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["strain_schedule"]


def strain_schedule(path: tuple[float, ...], d_strain: float, hold_strain: float = 0.0) -> np.ndarray:
    """(k,) strains after each increment (0 excluded), through every waypoint (and through
    −hold_strain when it is > 0)."""
    if hold_strain > 0:
        path = (-hold_strain, *path)
    out, here = [], 0.0
    for target in path:
        n = max(1, math.ceil(abs(target - here) / d_strain - 1e-9))
        out.extend(np.linspace(here, target, n + 1)[1:])
        here = target
    return np.array(out)
