"""The built-in quasi-static simulator (issue 7): scenes, effects, contact laws, Newton, observables.

    >>> from granular_cli.geometry import make_design              # doctest: +SKIP
    >>> from granular_cli.materials import shipped_material
    >>> scene = scene_from_design(make_design(), shipped_material("DM60"), shipped_material("VeroWhite"),
    ...                           strain=-0.3)
    >>> result = simulate(scene)          # Result: strain, stress_MPa, order_parameter, transformed, ...

Pieces (../shared/STYLE.md item 10): ``space`` (periodic cell, virial) or ``fixture_space``
+ ``walls`` (the specimen's cavity, plate, σ_eng), ``piece_mesh`` (trimmed pieces), ``contact_laws``
(penalty as a function of the gap), ``hard_contact`` / ``soft_contact`` (contact
geometry), ``elasticity`` + ``hyperelastic`` (FE soft discs, plane-stress
Mooney–Rivlin), ``hold`` (the decks' holding step), ``minimiser`` (Newton init/step), ``observables``,
``effects``.
No I/O library is imported here; ``snapshots`` imports matplotlib inside its function.
"""

from .effects import RIGID_RATIO, UnsupportedEffectError, derive_effects
from .hyperelastic import MooneyRivlinPS, plane_stress_response
from .mesh import DiscMesh, disc_mesh
from .observables import PAIR_TOLERANCE, TRANSFORMED_FRACTION
from .scene import scene_from_design, scene_material
from .specimen_scene import (FIXTURE_D_STRAIN, FIXTURE_HOLD_STRAIN, FIXTURE_MAX_ITERATIONS, FIXTURE_RINGS,
                             scene_from_specimen)
from .simulate import Result, build_system, simulate

__all__ = ["simulate", "Result", "build_system", "scene_from_design", "scene_from_specimen", "scene_material",
           "derive_effects", "FIXTURE_RINGS", "FIXTURE_MAX_ITERATIONS", "FIXTURE_D_STRAIN", "FIXTURE_HOLD_STRAIN",
           "UnsupportedEffectError", "RIGID_RATIO", "MooneyRivlinPS", "plane_stress_response", "disc_mesh",
           "DiscMesh", "PAIR_TOLERANCE", "TRANSFORMED_FRACTION"]
