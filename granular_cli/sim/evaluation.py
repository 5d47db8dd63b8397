"""What an energy piece returns: energy, gradient, Hessian triplets and ∂W/∂F̄."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Evaluation", "point_dofs", "block_triplets", "group_pattern"]


@dataclass(frozen=True)
class Evaluation:
    """energy : float, N·mm per mm thickness; grad : (n_dof,); hess : (rows, cols, vals)
    or None; dW_dF : (2, 2) partial derivative at fixed positions (for the virial)."""

    energy: float
    grad: np.ndarray
    hess: tuple[np.ndarray, np.ndarray, np.ndarray] | None
    dW_dF: np.ndarray


def point_dofs(points: np.ndarray) -> np.ndarray:
    """(k, m) point indices -> (k, 2m) dof indices (x, y interleaved per point)."""
    points = np.asarray(points, dtype=np.int64)
    return np.stack([2 * points, 2 * points + 1], axis=-1).reshape(points.shape[0], 2 * points.shape[1])


def _block_pairs(a: np.ndarray):
    """(k, d·d) row and column entries of each row's d × d block of a (k, d), row-major."""
    d = a.shape[1]
    return np.repeat(a, d, axis=1), np.tile(a, (1, d))


def block_triplets(dofs: np.ndarray, K: np.ndarray):
    """Triplets of per-pair dense blocks K (k, d, d) on dof index rows (k, d)."""
    rows, cols = _block_pairs(dofs)
    return rows.ravel(), cols.ravel(), K.reshape(-1)


def group_pattern(points: np.ndarray, used: np.ndarray | None = None):
    """(rows, cols) of every dof pair within each group of points (k, m) — the Hessian
    entries a piece's terms on those groups can have (``System``'s pattern hint); ``used``
    (k, 2m) bool: only those dofs of each group (an empty slot's, or a turn's y, is not)."""
    rows, cols = _block_pairs(point_dofs(points))
    if used is None:
        return rows.ravel(), cols.ravel()
    ur, uc = _block_pairs(used)
    keep = ur & uc
    return rows[keep], cols[keep]
