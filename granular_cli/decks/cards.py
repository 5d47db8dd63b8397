"""Material and contact cards of a deck, from the materials database, per dialect.

Where ABAQUS/Standard and CalculiX 2.20 differ (CalculiX reference sheet):

============================  =========================  =================================
card                          abaqus                     calculix
============================  =========================  =================================
pressure–overclosure          HARD (exact)               LINEAR, slope K (HARD would be
                                                         silently linear with K = 8.7)
friction                      μ                          μ, stick slope λ (μ alone uses a
                                                         default slope)
μ = 0                         card left out              card left out (ccx rejects μ = 0)
============================  =========================  =================================
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import InputError

__all__ = ["DIALECTS", "MaterialCard", "material_card", "check_dialect", "fmt"]

DIALECTS = ("abaqus", "calculix")


def check_dialect(dialect: str) -> str:
    d = str(dialect).strip().lower()
    if d == "ccx":
        d = "calculix"
    if d not in DIALECTS:
        raise InputError(f"dialect {dialect!r} is not known; valid: {', '.join(DIALECTS)}")
    return d


def fmt(x: float, digits: int = 10) -> str:
    """A real number ccx reads as one: always with a decimal point ("1.e6", never "1e6").

    Node coordinates use ``digits=15`` so translated copies stay exact to ~1e-13 mm; ccx reads
    at most 20 characters a field, so values below 1e-12 in magnitude are written as 0."""
    x = float(x)
    if abs(x) < 1e-12:
        x = 0.0
    s = f"{x:.{digits}g}"
    if "." not in s and "inf" not in s and "nan" not in s:
        s = s.replace("e", ".e") if "e" in s else s + "."
    return s


@dataclass(frozen=True)
class MaterialCard:
    """``*MATERIAL, NAME=name`` with one law card ``keyword`` and its data ``values``."""

    name: str
    keyword: str
    values: tuple[str, ...]


def id_rows(values, per_line: int = 16) -> list[str]:
    """Comma-separated lines of at most ``per_line`` ids (node and element set cards)."""
    vals = [str(v) for v in values]
    return [", ".join(vals[i:i + per_line]) for i in range(0, len(vals), per_line)]


def material_card(material, name: str, *, scale: float = 1.0) -> MaterialCard:
    """The card of ``material`` (a ``granular_cli.materials`` model) with moduli × ``scale``
    (``scale`` < 1 for the ghost copies, which must not add stiffness; ref. sheet: 1e-3)."""
    model = getattr(material, "model", None)
    if model == "mooney-rivlin":
        v = (material.C10_MPa * scale, material.C01_MPa * scale, material.D1_per_MPa / scale)
        return MaterialCard(name, "*HYPERELASTIC, MOONEY-RIVLIN", tuple(fmt(x) for x in v))
    if model == "neo-hookean":
        v = (material.C10_MPa * scale, material.D1_per_MPa / scale)
        return MaterialCard(name, "*HYPERELASTIC, NEO HOOKE", tuple(fmt(x) for x in v))
    if model == "linear-elastic":
        return MaterialCard(name, "*ELASTIC", (fmt(material.E_MPa * scale), fmt(material.nu)))
    raise InputError(f"material {getattr(material, 'name', '?')!r} has model {model!r}; "
                     "valid for decks: linear-elastic, mooney-rivlin, neo-hookean")


def resolve_material(name: str):
    """The material ``name`` from the materials database."""
    from ..materials import get_material

    return get_material(name)
