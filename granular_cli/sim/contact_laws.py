"""Contact laws as functions of the gap g (mm): energy, force and stiffness per pair.

A law returns e(g), e'(g), e''(g) for arrays of gaps; g < 0 is penetration.  Both
laws are normal-only and one-sided (friction is its own piece, friction.py).

``penalty``: e = ½ k min(g, 0)² — C¹ (the stiffness jumps 0 → k at g = 0).
``smooth_penalty``: C², a cubic onset over a width w, then the same quadratic
(shifted so e, e', e'' are continuous):

    u = −g,  0 < u < w:  e = k u³ / (6w)
             u ≥ w:      e = k (u²/2 − w u/2 + w²/6)

With w of the order of the working penetration, Newton's quadratic model stays
valid as boundary nodes enter and leave contact, which is what costs iterations
when a hard disc slides along a soft boundary.
"""

from __future__ import annotations

import numpy as np

__all__ = ["penalty", "smooth_penalty"]


def penalty(g: np.ndarray, k: np.ndarray | float):
    """e = ½ k min(g, 0)², e' = k min(g, 0), e'' = k [g < 0].

    g : (n,) mm; k : (n,) or scalar, N/mm per mm of thickness (MPa).
    """
    gm = np.minimum(g, 0.0)
    k = np.broadcast_to(np.asarray(k, dtype=float), gm.shape)
    return 0.5 * k * gm * gm, k * gm, np.where(g < 0.0, k, 0.0)


def smooth_penalty(g: np.ndarray, k: np.ndarray | float, w: float):
    """The C² law above; w > 0 in mm.  Returns e, e' = de/dg, e'' = d²e/dg²."""
    u = np.maximum(-g, 0.0)
    k = np.broadcast_to(np.asarray(k, dtype=float), u.shape)
    cub = u < w
    e = np.where(cub, k * u**3 / (6.0 * w), k * (0.5 * u * u - 0.5 * w * u + w * w / 6.0))
    du = np.where(cub, k * u * u / (2.0 * w), k * (u - 0.5 * w))
    d2 = np.where(cub, k * u / w, k)
    return e, -du, d2
