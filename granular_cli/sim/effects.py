"""Which effects a scene calls for — each one a piece of the simulator, never a flag.

``derive_effects(scene)`` names them; an effect the scene needs that the simulator
does not have is an ``UnsupportedEffectError`` (never silently dropped).

=====================  =================================  ==========================
effect                 when                                piece
=====================  =================================  ==========================
contact                always                              hard_contact, soft_contact
soft-hyperelastic      always (soft discs)                 elasticity, hyperelastic
periodic-cell          unit-cell scenes                    space.PeriodicCell
rigid-hard             E_hard / E0_soft ≥ RIGID_RATIO       layout (2 dof per disc; μ > 0 adds its turn)
unloading              the strain path returns             path
imperfections          the scene lists some                imperfections
friction               μ > 0                               friction (hard discs then turn: layout)
walls                  fixture scenes                      fixture_space.FixtureSpace, walls
deformable-hard        E_hard / E0_soft < RIGID_RATIO       — unsupported
=====================  =================================  ==========================
"""

from __future__ import annotations

from ..documents import Scene, SceneMaterial
from ..errors import InputError

__all__ = ["RIGID_RATIO", "UnsupportedEffectError", "has_friction", "derive_effects", "soft_shear_modulus", "small_strain_modulus"]

#: Hard discs are treated as rigid when E_hard / E0_soft is at least this.  At 100:1
#: a hard disc's strain is ~1 % of the soft discs' for the same contact force, below
#: the ~3 % model error of the built-in simulator (VeroWhite/DM60 is ≈ 800:1).
RIGID_RATIO = 100.0


class UnsupportedEffectError(InputError):
    """The scene needs an effect the built-in simulator does not model."""


def soft_shear_modulus(m: SceneMaterial) -> float:
    if m.model in ("mooney-rivlin", "neo-hookean"):
        return 2.0 * ((m.C10_MPa or 0.0) + (m.C01_MPa or 0.0))
    return m.E_MPa / (2.0 * (1.0 + m.nu))


def small_strain_modulus(m: SceneMaterial) -> float:
    """Young's modulus at zero strain (MPa): 9KG/(3K + G) for the hyperelastic models."""
    if m.model == "linear-elastic":
        return m.E_MPa
    G, K = soft_shear_modulus(m), 2.0 / m.D1_per_MPa
    return 9.0 * K * G / (3.0 * K + G)


def derive_effects(scene: Scene) -> tuple[str, ...]:
    """The effects ``scene`` needs, in the order they are reported."""
    soft, hard = scene.soft_material, scene.hard_material
    if scene.geometry == "unit-cell" and scene.parts:
        raise InputError(f"a unit-cell scene lists {len(scene.parts)} trimmed parts; valid: parts only in "
                         "fixture scenes (granular scene SPECIMEN.json)")
    if soft.model not in ("mooney-rivlin", "neo-hookean"):
        raise UnsupportedEffectError(f"soft material {soft.name!r} is {soft.model}; the simulator's soft discs "
                                     "need mooney-rivlin or neo-hookean")
    if soft.D1_per_MPa is None or soft.D1_per_MPa <= 0:
        raise UnsupportedEffectError(f"soft material {soft.name!r}: D1 = {soft.D1_per_MPa} — the plane-stress "
                                     "kernel needs a compressible model (D1 > 0)")
    ratio = small_strain_modulus(hard) / small_strain_modulus(soft)
    if ratio < RIGID_RATIO:
        raise UnsupportedEffectError(f"effect 'deformable-hard' (E_hard/E_soft = {ratio:.3g} < {RIGID_RATIO:g}) "
                                     "is not supported; valid: a hard material at least "
                                     f"{RIGID_RATIO:g}x stiffer than the soft one")
    space = "walls" if scene.geometry == "fixture" else "periodic-cell"
    effects = ["contact", "soft-hyperelastic", space, "rigid-hard"]
    path = scene.loading.path
    if any(abs(b) < abs(a) for a, b in zip((0.0,) + path[:-1], path)):
        effects.append("unloading")
    if scene.imperfections:
        effects.append("imperfections")
    if has_friction(scene):
        effects.append("friction")
    return tuple(effects)


def has_friction(scene: Scene) -> bool:
    """μ > 0 somewhere the scene has contacts: between particles, or at the walls of a fixture."""
    return scene.mu_particle > 0 or (scene.geometry == "fixture" and scene.mu_wall > 0)
