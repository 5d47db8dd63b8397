"""Material models as frozen pydantic documents, with their small-strain equivalents.

Units are in the field names: moduli in MPa, D1 in 1/MPa, density in g/cm³.
Section 3 of the paper gives the two shipped materials: VeroWhite (linear elastic,
E = 2.00 GPa, ν = 0.4) and DM60 (Mooney–Rivlin, C10 = 0.174 MPa, C01 = 0.243 MPa,
D1 = 0.0482 MPa⁻¹, with G0 = 2(C10 + C01) and K0 = 2/D1).

Constructing a model with a bad value raises ``MaterialError`` (never a bare
pydantic error) whose message names the field and the bound, e.g.
``"material 'X': nu = 0.6 is outside (-1, 0.5)"``.
"""

from __future__ import annotations

import math
import unicodedata
from typing import Annotated, Any, ClassVar, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from ..errors import MaterialError

__all__ = ["LinearElastic", "MooneyRivlin", "NeoHookean", "Material", "MODEL_NAMES", "parse_material", "format_validation_error"]


def _finite(name: str, value: float) -> float:
    if not math.isfinite(value):
        raise ValueError(f"{name} = {value} is not a finite number")
    return value


def _positive(name: str, value: float) -> float:
    _finite(name, value)
    if value <= 0:
        raise ValueError(f"{name} = {value:g} must be > 0")
    return value


def format_validation_error(exc: ValidationError, name: Any = None, what: str = "material") -> str:
    """One line from a pydantic ``ValidationError``: each problem prefixed by its field;
    ``what`` names the kind of entry ("material", "contact pair")."""
    parts = []
    for err in exc.errors():
        loc = ".".join(str(p) for p in err.get("loc", ()) if p not in {"linear-elastic", "mooney-rivlin", "neo-hookean"})
        msg = str(err.get("msg", "invalid")).removeprefix("Value error, ")
        # our own messages already start with "field = value"; pydantic's do not
        parts.append(msg if (loc and msg.startswith(loc.split(".")[-1] + " ")) or not loc else f"{loc}: {msg}")
    head = f"{what} {name!r}: " if isinstance(name, str) and name else f"{what} entry: "
    return head + "; ".join(parts)


#: the initial shear and bulk moduli a material may have, MPa: from a gel's kilopascal to past
#: diamond's (G0; K0 beyond, for a nearly incompressible solid); outside it a number is a typo or a unit slip (a D1 of 1e300 gave K0 = 2e-300 MPa and
#: ν0 = −1.0000, which designed and simulated to σ = 0 without a word)
MODULUS_RANGE_MPA = {"G0": (1e-6, 1e7), "K0": (1e-6, 1e10)}     # K0: nearly incompressible ones reach 1e3 G0


class _MaterialBase(BaseModel):
    """Fields every material shares; subclasses add their constitutive parameters.

    Numbers must be numbers (strict: ``true`` or ``"100"`` are refused, not read as 1 and 100)."""

    model_config = ConfigDict(frozen=True, extra="forbid", str_strip_whitespace=True, strict=True)

    #: names of the constitutive parameters (in the order a person reads them)
    PARAMETERS: ClassVar[tuple[str, ...]] = ()

    name: str = Field(min_length=1, max_length=80)
    density_g_cm3: float | None = None
    #: where the numbers come from (paper, data sheet with its date); None = unsourced, flagged
    source: str | None = None
    notes: str = ""

    def __init__(self, **data: Any) -> None:
        try:
            super().__init__(**data)
        except ValidationError as exc:
            raise MaterialError(format_validation_error(exc, data.get("name"))) from None

    @field_validator("name")
    @classmethod
    def _name(cls, v: str) -> str:
        bad = next((c for c in v if unicodedata.category(c).startswith("C") or c in "/\\"), None)
        if bad is not None:
            raise ValueError(f"name {v!r} holds {bad!r}; valid: printable characters without / or \\ "
                             "(a name is printed in reports and used in file names)")
        return v

    @field_validator("density_g_cm3")
    @classmethod
    def _density(cls, v: float | None) -> float | None:
        return None if v is None else _positive("density_g_cm3", v)

    @model_validator(mode="after")
    def _moduli_in_range(self):
        for what, value in (("G0", self.G0_MPa), ("K0", self.K0_MPa)):
            lo, hi = MODULUS_RANGE_MPA[what]
            if value > 0 and not lo <= value <= hi:        # ≤ 0: each model's own check names its fields
                raise ValueError(f"initial {what} = {value:.4g} MPa from these parameters is outside "
                                 f"{lo:g} … {hi:g} MPa (valid materials; check the units in the field names)")
        return self

    @field_validator("source")
    @classmethod
    def _source(cls, v: str | None) -> str | None:
        return v if v else None

    @property
    def sourced(self) -> bool:
        """False when the entry cites no source (shown as UNSOURCED in listings)."""
        return self.source is not None

    def parameters(self) -> dict[str, float]:
        """The constitutive parameters, by field name (units in the names)."""
        return {p: getattr(self, p) for p in self.PARAMETERS}

    # Small-strain equivalents; subclasses define G0_MPa and K0_MPa.
    @property
    def E0_MPa(self) -> float:
        """Initial Young's modulus, E = 9KG / (3K + G), MPa."""
        g, k = self.G0_MPa, self.K0_MPa
        return 9.0 * k * g / (3.0 * k + g)

    @property
    def nu0(self) -> float:
        """Initial Poisson's ratio, ν = (3K − 2G) / (2(3K + G))."""
        g, k = self.G0_MPa, self.K0_MPa
        return (3.0 * k - 2.0 * g) / (2.0 * (3.0 * k + g))

    def summary(self) -> dict[str, Any]:
        """A flat JSON-ready dict: the entry, its parameters and its derived moduli."""
        return {
            "name": self.name,
            "model": self.model,
            "parameters": self.parameters(),
            "G0_MPa": self.G0_MPa,
            "K0_MPa": self.K0_MPa,
            "E0_MPa": self.E0_MPa,
            "nu0": self.nu0,
            "density_g_cm3": self.density_g_cm3,
            "source": self.source,
            "sourced": self.sourced,
            "notes": self.notes,
        }


class LinearElastic(_MaterialBase):
    """Isotropic linear elasticity (St Venant–Kirchhoff at large strain, see ``laws``).

    ``E_MPa`` Young's modulus (MPa), ``nu`` Poisson's ratio, −1 < ν < 0.5.
    """

    PARAMETERS: ClassVar[tuple[str, ...]] = ("E_MPa", "nu")
    model: Literal["linear-elastic"] = "linear-elastic"
    E_MPa: float
    nu: float

    @field_validator("E_MPa")
    @classmethod
    def _e(cls, v: float) -> float:
        return _positive("E_MPa", v)

    @field_validator("nu")
    @classmethod
    def _nu(cls, v: float) -> float:
        _finite("nu", v)
        if not -1.0 < v < 0.5:
            raise ValueError(f"nu = {v:g} is outside (-1, 0.5)")
        return v

    @property
    def G0_MPa(self) -> float:
        """Shear modulus G = E / (2(1 + ν)), MPa."""
        return self.E_MPa / (2.0 * (1.0 + self.nu))

    @property
    def K0_MPa(self) -> float:
        """Bulk modulus K = E / (3(1 − 2ν)), MPa."""
        return self.E_MPa / (3.0 * (1.0 - 2.0 * self.nu))

    @property
    def E0_MPa(self) -> float:
        return self.E_MPa

    @property
    def nu0(self) -> float:
        return self.nu


class MooneyRivlin(_MaterialBase):
    """Compressible Mooney–Rivlin, U = C10(Ī1 − 3) + C01(Ī2 − 3) + (J − 1)²/D1 (paper, section 3).

    ``C10_MPa``, ``C01_MPa`` (MPa; one may be negative, C10 + C01 > 0), ``D1_per_MPa`` > 0
    (1/MPa), ``E0_measured_MPa`` the measured initial modulus, for reference only.
    """

    PARAMETERS: ClassVar[tuple[str, ...]] = ("C10_MPa", "C01_MPa", "D1_per_MPa")
    model: Literal["mooney-rivlin"] = "mooney-rivlin"
    C10_MPa: float
    C01_MPa: float
    D1_per_MPa: float
    E0_measured_MPa: float | None = None

    @field_validator("C10_MPa", "C01_MPa")
    @classmethod
    def _c(cls, v: float, info) -> float:
        return _finite(info.field_name, v)

    @field_validator("D1_per_MPa")
    @classmethod
    def _d1(cls, v: float) -> float:
        return _positive("D1_per_MPa", v)

    @field_validator("E0_measured_MPa")
    @classmethod
    def _e0(cls, v: float | None) -> float | None:
        return None if v is None else _positive("E0_measured_MPa", v)

    @model_validator(mode="after")
    def _shear_positive(self) -> "MooneyRivlin":
        if self.C10_MPa + self.C01_MPa <= 0:
            raise ValueError(
                f"C10_MPa + C01_MPa = {self.C10_MPa + self.C01_MPa:g} must be > 0 (the initial shear modulus is 2(C10 + C01))"
            )
        return self

    @property
    def G0_MPa(self) -> float:
        """Initial shear modulus G0 = 2(C10 + C01), MPa (paper, section 3)."""
        return 2.0 * (self.C10_MPa + self.C01_MPa)

    @property
    def K0_MPa(self) -> float:
        """Initial bulk modulus K0 = 2/D1, MPa (paper, section 3)."""
        return 2.0 / self.D1_per_MPa


class NeoHookean(_MaterialBase):
    """Compressible neo-Hookean (ABAQUS form), U = C10(Ī1 − 3) + (J − 1)²/D1.

    ``C10_MPa`` > 0 (MPa), ``D1_per_MPa`` > 0 (1/MPa); G0 = 2 C10, K0 = 2/D1.
    """

    PARAMETERS: ClassVar[tuple[str, ...]] = ("C10_MPa", "D1_per_MPa")
    model: Literal["neo-hookean"] = "neo-hookean"
    C10_MPa: float
    D1_per_MPa: float

    @field_validator("C10_MPa", "D1_per_MPa")
    @classmethod
    def _moduli(cls, v: float, info) -> float:
        return _positive(info.field_name, v)

    @property
    def G0_MPa(self) -> float:
        """Initial shear modulus G0 = 2 C10, MPa."""
        return 2.0 * self.C10_MPa

    @property
    def K0_MPa(self) -> float:
        """Initial bulk modulus K0 = 2/D1, MPa."""
        return 2.0 / self.D1_per_MPa


#: any material; the ``model`` field picks the class
Material = Annotated[Union[LinearElastic, MooneyRivlin, NeoHookean], Field(discriminator="model")]

#: the valid values of the ``model`` field
MODEL_NAMES: tuple[str, ...] = ("linear-elastic", "mooney-rivlin", "neo-hookean")

def parse_material(data: Any) -> Material:
    """Validate a plain dict (from TOML, JSON or the database) into a material.

    Raises ``MaterialError`` naming the entry, the field and the bound.
    """
    if not isinstance(data, dict):
        raise MaterialError(f"material entry must be a table of fields, got {type(data).__name__}")
    model = data.get("model")
    if model not in MODEL_NAMES:
        raise MaterialError(
            f"material {data.get('name', '?')!r}: model = {model!r} is not known; valid: {', '.join(MODEL_NAMES)}"
        )
    cls = {"linear-elastic": LinearElastic, "mooney-rivlin": MooneyRivlin, "neo-hookean": NeoHookean}[model]
    return cls(**data)  # __init__ turns a ValidationError into MaterialError
