"""The two materials of a diatomic crystal: the small particles must be the stiffer ones.

The transformation (paper §2) works because the hard small discs barely deform while the
soft large discs flow around them; with the roles swapped, or two equal materials, a
design is not one of this tool's crystals.  Compared by the initial Young's modulus E0.
"""

from __future__ import annotations

from ..errors import MaterialError
from .models import Material

__all__ = ["check_soft_hard", "soft_and_hard"]


def check_soft_hard(soft: Material, hard: Material) -> tuple[Material, Material]:
    """``(soft, hard)``; ``MaterialError`` naming both and their E0 unless ``hard`` is stiffer."""
    if not hard.E0_MPa > soft.E0_MPa:
        raise MaterialError(
            f"hard material {hard.name!r} (E0 = {hard.E0_MPa:.4g} MPa) is not stiffer than soft material "
            f"{soft.name!r} (E0 = {soft.E0_MPa:.4g} MPa); valid: a hard (small-particle) material with a "
            "larger E0 than the soft (large-particle) one, e.g. soft DM60, hard VeroWhite")
    return soft, hard


def soft_and_hard(soft: str, hard: str, db=None) -> tuple[Material, Material]:
    """Both materials by name from ``db`` (a ``MaterialsDB``; None: the default database), checked."""
    from .database import get_material

    return check_soft_hard(get_material(soft, db), get_material(hard, db))
