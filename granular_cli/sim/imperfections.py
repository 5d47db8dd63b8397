"""Imperfections (Monte-Carlo robustness): seeded radius and position scatter.

Applied to the disc list before meshing; radius scatter scales each disc's mesh,
position scatter moves its centre.  Each kind draws from its own stream,
``default_rng([seed, 1])`` (radius) or ``[seed, 2]`` (position), independent of the
scene's jitter and of each other.  Scatter can create overlaps: the penalty contact
pushes them apart in the first increment.
"""

from __future__ import annotations

import numpy as np

from ..documents import SceneImperfection

__all__ = ["apply_imperfections"]

_STREAM = {"radius": 1, "position": 2}


def apply_imperfections(centres: np.ndarray, radii: np.ndarray,
                        imperfections: tuple[SceneImperfection, ...]) -> tuple[np.ndarray, np.ndarray]:
    """centres (n, 2) mm, radii (n,) mm -> scattered copies."""
    c, r = centres.copy(), radii.copy()
    for imp in imperfections:
        # a stream of its own per kind: not the scene's jitter (default_rng(scene.seed)), and
        # radius and position scatter with the same seed are not the same normals
        rng = np.random.default_rng([imp.seed, _STREAM[imp.kind]])
        if imp.kind == "radius":
            r = r * (1.0 + imp.scatter * rng.standard_normal(len(r)))
        else:
            c = c + imp.scatter * rng.standard_normal(c.shape)
    return c, np.maximum(r, 1e-3 * radii)
