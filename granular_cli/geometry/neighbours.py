"""Pairs of circles within reach of each other, optionally across image shifts: the one
neighbour search of the simulator's contact candidates (``sim.space``, ``sim.fixture_space``)
and the decks' full-specimen layout (``decks.specimen_layout``).  Dense below ``DENSE_PAIRS``
distances, a k-d tree above, with the same pairs in the same order either way.
"""

from __future__ import annotations

import numpy as np

__all__ = ["close_pairs", "DENSE_PAIRS"]

#: above this many (i, j, shift) distances a candidate search asks a k-d tree instead of measuring
#: them all (a 1 × 3000 cell's 9000 discs and 25 shifts made 2·10⁹ of them: 24 GB); below it the
#: dense search is the faster, and the paper's scenes keep it
DENSE_PAIRS = 400_000


def close_pairs(ci: np.ndarray, ri: np.ndarray, cj: np.ndarray, rj: np.ndarray, margin: float,
                shifts: np.ndarray | None = None):
    """(I, J, K): every i, j and shift k with |ci − cj − shifts[k]| < ri + rj + margin, in the
    order np.nonzero gives on the dense (i, j, k) array (I, then J, then K) — the same pairs in
    the same order whichever way they are found (a test holds the two equal).  ``shifts`` None:
    one zero shift."""
    s = np.zeros((1, 2)) if shifts is None else np.asarray(shifts, dtype=float)
    if len(ci) * len(cj) * len(s) <= DENSE_PAIRS or not len(ci) or not len(cj):
        d = ci[:, None, None, :] - cj[None, :, None, :] - s[None, None, :, :]
        ok = np.linalg.norm(d, axis=-1) < (ri[:, None, None] + rj[None, :, None] + margin)
        return np.nonzero(ok)
    from scipy.spatial import cKDTree

    tree = cKDTree(cj)
    reach = ri + float(rj.max()) + margin           # no pair beyond it can qualify
    parts = []
    for k, sk in enumerate(s):                      # ci − s_k near cj
        near = tree.query_ball_point(ci - sk, reach, return_sorted=False)
        counts = np.fromiter((len(v) for v in near), dtype=np.intp, count=len(near))
        if not counts.sum():
            continue
        I = np.repeat(np.arange(len(ci)), counts)
        J = np.concatenate([np.asarray(v, dtype=np.intp) for v in near])
        d = ci[I] - cj[J] - sk                      # the dense test, on the same numbers
        keep = np.linalg.norm(d, axis=-1) < (ri[I] + rj[J] + margin)
        parts.append((I[keep], J[keep], np.full(int(keep.sum()), k, dtype=np.intp)))
    if not parts:
        z = np.zeros(0, dtype=np.intp)
        return z, z, z
    I, J, K = (np.concatenate(v) for v in zip(*parts))
    order = np.lexsort((K, J, I))
    return I[order], J[order], K[order]

