"""From a Design to a Scene: the periodic cell of m1 × m2 primitive cells, materials copied in."""

from __future__ import annotations

import math
from typing import get_args

from ..documents import MAX_FRICTION, MAX_HOLD_STRAIN, MIN_STRAIN, Design, DiscDoc, Scene, SceneImperfection, SceneLoading, SceneMaterial, SceneResolution
from ..errors import InputError

__all__ = ["FINE_D_STRAIN", "MAX_FRICTION", "UNIT_CELL_D_STRAIN", "check_friction", "check_hold", "default_d_strain", "scene_from_design", "scene_material"]


def scene_material(material) -> SceneMaterial:
    """Copy a materials-database model (``granular_cli.materials``) into a scene."""
    fields = {k: getattr(material, k, None) for k in ("C10_MPa", "C01_MPa", "D1_per_MPa", "E_MPa", "nu")}
    return SceneMaterial(name=material.name, model=material.model, **{k: v for k, v in fields.items() if v is not None})


#: Largest strain increment of a unit-cell scene: 0.01 for a frictionless primitive cell, whose
#: path does not depend on it, and ``FINE_D_STRAIN`` where it does (docs/sim.md, "Thirteenth
#: session: the increment decides larger cells and friction"): with friction the lag of the
#: normal forces makes the path depend on Δε (σ_eng(−0.1) of the paper's cell −0.0966 MPa at 0.01,
#: −0.1079 at 0.005 and at 0.0025), and a cell of more than one primitive cell, perturbed, drops
#: at Δε = 0.01 into a mechanism that 0.005 and 0.0025 do not find — they follow the primitive
#: cell's path, as the paper's enlarged cells do.
UNIT_CELL_D_STRAIN = 0.01
FINE_D_STRAIN = 0.005


def default_d_strain(cells: tuple[int, int], mu: float) -> float:
    """The largest strain increment a unit-cell scene of ``cells`` with friction ``mu`` gets
    when none is asked for (see ``FINE_D_STRAIN``)."""
    return UNIT_CELL_D_STRAIN if tuple(cells) == (1, 1) and mu == 0 else FINE_D_STRAIN


def scene_from_design(design: Design, soft, hard, *, cells: tuple[int, int] = (1, 1), strain: float | None = None,
                      unload: bool = False, d_strain: float | None = None, mu: float = 0.0,
                      resolution: SceneResolution | None = None,
                      imperfections: tuple[SceneImperfection, ...] = (), seed: int = 0,
                      hard_particles: str = "auto", hold_strain: float = 0.0) -> Scene:
    """The unit-cell scene of ``design`` (its initial cell tiled m1 × m2).

    ``soft``, ``hard`` : material models (``granular_cli.materials``) for L and S discs.
    ``strain`` : target engineering strain along θ (default: the design's).
    ``unload`` : return to ε = 0 after the target (reversibility).
    ``mu`` : particle–particle friction (the paper's FE used 0.1); μ > 0 brings in the
    ``friction`` effect (sim/friction.py).
    ``hard_particles`` : "auto" (rigid when E_hard/E0_soft ≥ 100, else meshed) or "deformable".
    ``d_strain`` : the largest strain increment (default ``default_d_strain(cells, mu)``).
    ``hold_strain`` : every disc's centre held at its affine position to |ε| = hold_strain
    (effect ``hold``; default 0, none: the unit cell's figures in docs/sim.md are without one).
    """
    m1, m2 = cells
    if m1 < 1 or m2 < 1:
        raise InputError(f"cells = {m1}x{m2}: both counts must be at least 1")
    target = design.strain if strain is None else strain
    if not math.isfinite(target) or not MIN_STRAIN <= target < 0:
        raise InputError(f"strain = {target:g} must be compressive, in [{MIN_STRAIN:g}, 0)")
    check_friction(mu, "mu")
    check_hold(hold_strain, target)
    c = design.initial_cell
    discs = []
    for i in range(m1):
        for j in range(m2):
            ox = i * c.a1[0] + j * c.a2[0]
            oy = i * c.a1[1] + j * c.a2[1]
            discs += [DiscDoc(kind=d.kind, x=d.x + ox, y=d.y + oy, radius=d.radius) for d in c.discs]
    if d_strain is None:
        d_strain = default_d_strain((m1, m2), mu)
    path = (target, 0.0) if unload else (target,)
    return Scene(
        source={"pair": design.pair, "chi": design.chi, "pattern": c.pattern, "branch": c.branch},
        cells=(m1, m2), a1=(m1 * c.a1[0], m1 * c.a1[1]), a2=(m2 * c.a2[0], m2 * c.a2[1]),
        discs=tuple(discs), thickness_mm=design.thickness_mm,
        soft_material=scene_material(soft), hard_material=scene_material(hard),
        mu_particle=mu, mu_wall=0.0,
        loading=SceneLoading(theta_deg=design.theta_deg, path=path, d_strain=d_strain, hold_strain=hold_strain),
        resolution=resolution or SceneResolution(), imperfections=tuple(imperfections), seed=seed,
        hard_particles=check_hard_particles(hard_particles),
    )


def check_friction(mu: float, name: str = "mu") -> float:
    """``mu`` if it is a Coulomb friction coefficient in [0, MAX_FRICTION], else ``InputError``
    naming ``name`` (the option: "--mu", or the builder's argument)."""
    if not (math.isfinite(mu) and 0 <= mu <= MAX_FRICTION):
        raise InputError(f"{name} = {mu:g} is not a friction coefficient; valid: 0 ≤ μ ≤ {MAX_FRICTION:g} "
                         "(the paper: 0.1)")
    return float(mu)


def check_hold(hold_strain: float, target: float, name: str = "hold_strain") -> float:
    """``hold_strain`` if it is a holding step a scene loaded to ``target`` can have (finite,
    0 ≤ hold < |target|, below ``MAX_HOLD_STRAIN``), else InputError naming ``name``."""
    if not (math.isfinite(target) and target < 0):
        raise InputError(f"strain = {target:g}: a holding step needs a compressive target strain (ε < 0)")
    if not (math.isfinite(hold_strain) and 0.0 <= hold_strain < min(-target, MAX_HOLD_STRAIN)):
        raise InputError(f"{name} = {hold_strain:g}; valid: 0 ≤ hold < {min(-target, MAX_HOLD_STRAIN):g} "
                         f"(|ε| of the holding step, before the target strain {target:g}; 0: no hold)")
    return hold_strain


def check_hard_particles(value: str, name: str = "hard_particles") -> str:
    """``value`` if it is one of ``Scene.hard_particles``' choices, else InputError naming
    ``name`` (the CLI passes its flag) and the choices."""
    choices = get_args(Scene.model_fields["hard_particles"].annotation)
    if value not in choices:
        raise InputError(f"{name} = {value!r}; valid: {', '.join(choices)}")
    return value
