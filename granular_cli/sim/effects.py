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
deformable-hard        E_hard / E0_soft < RIGID_RATIO,      elasticity (a second piece, the hard discs
                       or hard_particles = "deformable"     meshed like the soft ones), soft_contact
hold                   loading.hold_strain > 0 (fixture     hold (the centres prescribed at F̄ X in the
                       scenes by default: the decks' hold)  first leg's increments up to −hold_strain)
=====================  =================================  ==========================
"""

from __future__ import annotations

from ..documents import Scene, SceneMaterial
from ..errors import InputError
from .hyperelastic import MooneyRivlinPS

__all__ = ["RIGID_RATIO", "UnsupportedEffectError", "has_friction", "derive_effects", "hard_is_deformable",
           "plane_stress_material", "soft_shear_modulus", "small_strain_modulus"]

#: Hard discs are treated as rigid when E_hard / E0_soft is at least this.  At 100:1
#: a hard disc's strain is ~1 % of the soft discs' for the same contact force, below
#: the ~3 % model error of the built-in simulator (VeroWhite/DM60 is ≈ 800:1).  Measured
#: with the hard discs meshed (effect ``deformable-hard``; benchmarks/bench_deformable_hard.py):
#: at 100:1 their compliance changes the paper's cell's σ_eng(−0.2) by −1.8 % against
#: meshed VeroWhite, at 10:1 by −15 %.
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
        if m.E_MPa is None or not m.E_MPa > 0:
            raise UnsupportedEffectError(f"material {m.name!r}: linear-elastic E = {m.E_MPa}; valid: E > 0 (MPa)")
        return m.E_MPa
    G = soft_shear_modulus(m)
    if m.D1_per_MPa is None or m.D1_per_MPa <= 0:         # incompressible: E = 3G
        return 3.0 * G
    K = 2.0 / m.D1_per_MPa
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
    plane_stress_material(soft, "soft")                    # refuses an incompressible (or shear-free) soft model
    deformable = hard_is_deformable(scene)
    if deformable:
        plane_stress_material(hard, "hard")                # refuses a material the kernel cannot take
    space = "walls" if scene.geometry == "fixture" else "periodic-cell"
    effects = ["contact", "soft-hyperelastic", space, "deformable-hard" if deformable else "rigid-hard"]
    path = scene.loading.path
    if any(abs(b) < abs(a) for a, b in zip((0.0,) + path[:-1], path)):
        effects.append("unloading")
    if scene.imperfections:
        effects.append("imperfections")
    if scene.loading.hold_strain > 0:
        effects.append("hold")
    if deformable and scene.resolution.contact_samples:
        raise UnsupportedEffectError(f"contact_samples = {scene.resolution.contact_samples} samples the soft "
                                     "boundary against rigid hard discs, but this scene meshes its hard discs; "
                                     "valid: contact_samples = 0, or rigid hard discs (granular scene "
                                     "--hard-particles auto with E_hard / E0_soft ≥ 100)")
    if has_friction(scene):
        effects.append("friction")
    elif scene.resolution.friction_passes:
        raise UnsupportedEffectError(f"friction_passes = {scene.resolution.friction_passes} asks for friction "
                                     "passes, but the scene has no friction (μ = 0); valid: friction_passes = 0, "
                                     "or μ > 0 (granular scene --mu)")
    return tuple(effects)


def hard_is_deformable(scene: Scene) -> bool:
    """Whether the hard discs are meshed and elastic (effect ``deformable-hard``): when the
    scene asks for it (``hard_particles = "deformable"``) or when E_hard / E0_soft is below
    ``RIGID_RATIO``."""
    if scene.hard_particles == "deformable":
        return True
    return small_strain_modulus(scene.hard_material) / small_strain_modulus(scene.soft_material) < RIGID_RATIO


def plane_stress_material(m: SceneMaterial, role: str = "soft") -> MooneyRivlinPS:
    """The plane-stress Mooney–Rivlin model of ``m`` for the element kernel.  A
    linear-elastic material (a deformable hard disc) becomes the compressible neo-Hookean
    solid with its small-strain moduli, C10 = G/2 and D1 = 2/K: the same response to first
    order in the strain, which is small in a disc stiffer than the soft ones."""
    if m.model == "linear-elastic":
        if m.E_MPa is None or m.nu is None or not (m.E_MPa > 0 and -1.0 < m.nu < 0.5):
            raise UnsupportedEffectError(f"{role} material {m.name!r}: linear-elastic E = {m.E_MPa}, ν = {m.nu}; "
                                         "valid for a deformable disc: E > 0 and -1 < ν < 0.5 (compressible)")
        G, K = m.E_MPa / (2.0 * (1.0 + m.nu)), m.E_MPa / (3.0 * (1.0 - 2.0 * m.nu))
        return MooneyRivlinPS(0.5 * G, 0.0, 2.0 / K)
    if m.D1_per_MPa is None or m.D1_per_MPa <= 0:
        raise UnsupportedEffectError(f"{role} material {m.name!r}: D1 = {m.D1_per_MPa} — the plane-stress "
                                     "kernel needs a compressible model (D1 > 0)")
    if m.C10_MPa is None or not m.C10_MPa + (m.C01_MPa or 0.0) > 0:
        raise UnsupportedEffectError(f"{role} material {m.name!r}: C10 = {m.C10_MPa}, C01 = {m.C01_MPa}; valid: "
                                     "C10 + C01 > 0 (a positive shear modulus)")
    return MooneyRivlinPS(m.C10_MPa, m.C01_MPa or 0.0, m.D1_per_MPa)


def has_friction(scene: Scene) -> bool:
    """μ > 0 somewhere the scene has contacts: between particles, or at the walls of a fixture."""
    return scene.mu_particle > 0 or (scene.geometry == "fixture" and scene.mu_wall > 0)
