"""Material models, their constitutive laws, and the embedded materials database.

    >>> from granular_cli.materials import open_db, uniaxial_plane_stress
    >>> dm60 = open_db().get("DM60")          # or shipped_material("DM60"): no database
    >>> round(dm60.G0_MPa, 3), round(dm60.K0_MPa, 2)
    (0.834, 41.49)

Layers: ``models`` (pydantic documents), ``laws`` (numpy, no I/O), ``contacts``
(friction table), ``catalogue`` (the shipped TOML files), ``database`` (SQLite),
``pairing`` (the hard material must be the stiffer one).
"""

from .catalogue import load_catalogue, shipped_contacts, shipped_material, shipped_materials, to_toml
from .contacts import ContactPair, friction
from .database import SCHEMA_VERSION, MaterialsDB, default_db_path, get_material, open_db, read_db
from .laws import (
    cauchy,
    energy,
    first_piola,
    plane_stress_first_piola,
    plane_stress_thickness_stretch,
    uniaxial_plane_stress,
    uniaxial_stretches,
)
from .models import MODEL_NAMES, LinearElastic, Material, MooneyRivlin, NeoHookean, parse_material
from .pairing import check_soft_hard, soft_and_hard

__all__ = [
    # models
    "LinearElastic",
    "MooneyRivlin",
    "NeoHookean",
    "Material",
    "MODEL_NAMES",
    "parse_material",
    "check_soft_hard",
    "soft_and_hard",
    # contacts
    "ContactPair",
    "friction",
    # laws
    "energy",
    "first_piola",
    "cauchy",
    "plane_stress_thickness_stretch",
    "plane_stress_first_piola",
    "uniaxial_stretches",
    "uniaxial_plane_stress",
    # catalogue and database
    "load_catalogue",
    "shipped_materials",
    "shipped_material",
    "shipped_contacts",
    "to_toml",
    "open_db",
    "read_db",
    "MaterialsDB",
    "get_material",
    "default_db_path",
    "SCHEMA_VERSION",
]
