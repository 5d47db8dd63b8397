"""The documents that pass between stages: frozen pydantic models with a schema version.

Each is saved as JSON, so every CLI step can run alone on the previous step's file.
Lengths in mm, angles in degrees, stresses in MPa.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from . import __version__
from .errors import InputError

__all__ = ["Document", "DiscDoc", "CellDoc", "Design", "load_document", "MIN_SIZE_MM", "MAX_SIZE_MM"]

#: the configuration of every document model: frozen, no unknown fields, and no NaN or ±inf in
#: any float (JSON's NaN/Infinity would otherwise load and fail later, far from the file)
DOCUMENT_CONFIG = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

Positive = Annotated[float, Field(gt=0)]
Count = Annotated[int, Field(ge=1)]

#: sizes a design may have (R and T, mm): below 0.1 mm no printer makes the particles, above
#: 1 m no fixture holds them, and far outside both the numbers (areas, meshes) stop meaning anything
MIN_SIZE_MM = 0.1
MAX_SIZE_MM = 1000.0
SIZE_RANGE = f"{MIN_SIZE_MM:g}–{MAX_SIZE_MM:g} mm"
Size = Annotated[float, Field(ge=MIN_SIZE_MM, le=MAX_SIZE_MM)]

#: coordinates a document may hold, mm (|x| ≤ 100 m): beyond, a hand-edited 1e300 reached the
#: solvers and the mesher as an overflow (a singular matrix, an inverted element, a gmsh exception)
MAX_COORD_MM = 1e5
Coord = Annotated[float, Field(ge=-MAX_COORD_MM, le=MAX_COORD_MM)]
Point = tuple[Coord, Coord]
Radius = Annotated[float, Field(gt=0, le=MAX_SIZE_MM)]


def _outside_cavity(centre, radius: float, width: float, height: float) -> bool:
    """True when the disc of ``radius`` about ``centre`` misses the cavity [0, W] × [0, H]: its
    centre is a radius or more from the rectangle."""
    dx = max(0.0, -centre[0], centre[0] - width)
    dy = max(0.0, -centre[1], centre[1] - height)
    return math.hypot(dx, dy) >= radius


def _spanning(a1: tuple[float, float], a2: tuple[float, float], what: str) -> None:
    """ValueError unless lattice vectors ``a1``, ``a2`` span a cell of positive area."""
    if abs(a1[0] * a2[1] - a1[1] * a2[0]) <= 1e-12 * max(1.0, abs(a1[0]) + abs(a1[1])) * max(1.0, abs(a2[0]) + abs(a2[1])):
        raise ValueError(f"{what} a1 = {list(a1)!r}, a2 = {list(a2)!r} span no area; valid: two non-parallel, "
                         "non-zero lattice vectors (mm)")


class Document(BaseModel):
    """Base of every saved document."""

    model_config = DOCUMENT_CONFIG

    schema_version: int = 1
    tool_version: str = __version__

    def to_json(self) -> str:
        return self.model_dump_json(indent=2)


class DiscDoc(BaseModel):
    model_config = DOCUMENT_CONFIG

    kind: Literal["L", "S"] = Field(description="L = large (soft), S = small (hard)")
    x: Coord
    y: Coord
    radius: Radius


class CellDoc(BaseModel):
    """A primitive cell in mm: lattice vectors a1, a2 (a1 along +x) and its discs."""

    model_config = DOCUMENT_CONFIG

    pattern: str
    branch: str
    a1: Point
    a2: Point
    discs: tuple[DiscDoc, ...] = Field(min_length=1)
    contacts: tuple[tuple[int, int, int, int], ...] = ()
    density: float = Field(gt=0, le=1)

    @model_validator(mode="after")
    def _cell_has_area(self) -> "CellDoc":
        _spanning(self.a1, self.a2, "cell")
        return self


class Design(Document):
    """A transformation design: pair, χ, sizes, loading direction and applied deformation.

    ``F_bar`` is the rigid-body rearrangement gradient (eq. 4); ``F_app`` the applied
    macroscopic gradient at ``strain`` (compression along θ, lateral direction held).
    """

    kind: Literal["design"] = "design"
    pair: str
    initial: str
    final: str
    group: str
    chi: float = Field(gt=0, le=1)
    radius_mm: Size = Field(description=f"large (soft) radius R, {SIZE_RANGE}")
    small_radius_mm: float = Field(gt=0, description="small (hard) radius r = χR")
    thickness_mm: Size = Field(description=f"cylinder length T (out of plane), {SIZE_RANGE}")
    strain: float = Field(lt=0, gt=-1, description="target engineering strain along θ")
    theta_deg: float
    stretches: tuple[Positive, Positive]
    det_F: float = Field(gt=0)
    rotation_deg: float
    F_bar: tuple[tuple[float, float], tuple[float, float]]
    correspondence: tuple[tuple[int, int], tuple[int, int]]
    F_app: tuple[tuple[float, float], tuple[float, float]]
    density_initial: float = Field(gt=0, le=1)
    density_final: float = Field(gt=0, le=1)
    density_window: tuple[tuple[float, float], ...]
    paper_window: tuple[float, float] | None = None
    initial_cell: CellDoc
    final_cell: CellDoc
    soft_material: str = "DM60"
    hard_material: str = "VeroWhite"
    warnings: tuple[str, ...] = ()

    @model_validator(mode="after")
    def _consistent(self) -> "Design":
        """What a hand edit can break and the geometry would take on trust: the pair's names
        (P0, P10, P8'' are no packings), the group, the radii (r = χR) and the angle."""
        from .geometry.names import parse_pair, parse_pattern

        initial, final = parse_pair(self.pair)          # PatternError (an InputError) names the value
        if (parse_pattern(self.initial, perturbed=True), parse_pattern(self.final, perturbed=True)) != (initial, final):
            raise ValueError(f"initial {self.initial!r} and final {self.final!r} are not the pair {self.pair!r}; "
                             "valid: the pair's two patterns")
        if self.group not in ("1:1", "1:2", "1:6", "2:7"):
            raise ValueError(f"group {self.group!r}; valid: 1:1, 1:2, 1:6, 2:7")
        if not math.isclose(self.small_radius_mm, self.chi * self.radius_mm, rel_tol=1e-9):
            raise ValueError(f"small_radius_mm = {self.small_radius_mm:g} is not χ·R = {self.chi * self.radius_mm:g} mm; "
                             "valid: r = χR (design the pair again with 'granular design')")
        if not (math.isfinite(self.theta_deg) and abs(self.theta_deg) <= 180):
            raise ValueError(f"theta_deg = {self.theta_deg:g}; valid: −180 … 180 degrees")
        return self


_KINDS: dict[str, type[Document]] = {"design": Design}


def register_document(kind: str, cls: type[Document]) -> None:
    """Make ``load_document`` know a document kind (called where the class is defined)."""
    _KINDS[kind] = cls


def load_document(path: Path, expect: tuple[str, ...] | None = None) -> Document:
    """Read a saved document, with one clear error for a missing, corrupt or wrong file."""
    path = Path(path)
    try:
        raw = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"file {str(path)!r} does not exist") from None
    except IsADirectoryError:
        raise InputError(f"{str(path)!r} is a folder, not a granular JSON document") from None
    except UnicodeDecodeError:
        raise InputError(f"file {str(path)!r} is not text (a binary file, e.g. an STL or an image); "
                         f"valid: a granular JSON document ({', '.join(expect or _KINDS)})") from None
    except json.JSONDecodeError as exc:
        raise InputError(f"file {str(path)!r} is not JSON (line {exc.lineno}: {exc.msg}); valid: a granular "
                         f"JSON document ({', '.join(expect or _KINDS)})") from None
    except OSError as exc:
        raise InputError(f"file {str(path)!r} cannot be read ({exc.strerror or exc.__class__.__name__})") from None
    kind = raw.get("kind") if isinstance(raw, dict) else None
    if not isinstance(kind, str):
        raise InputError(f"file {str(path)!r} is JSON but not a granular document (no \"kind\" name); valid: a "
                         f"document written by granular ({', '.join(expect or _KINDS)})")
    if kind not in _KINDS:
        raise InputError(f"file {str(path)!r} has document kind {kind!r}; valid: {', '.join(_KINDS)}")
    if expect and kind not in expect:
        raise InputError(f"file {str(path)!r} is a {kind} document; this command needs {' or '.join(expect)}")
    version = raw.get("schema_version")
    if not isinstance(version, int) or version > 1:
        raise InputError(f"file {str(path)!r} has schema_version {version!r}; this granular reads version 1")
    try:
        return _KINDS[kind].model_validate(raw)
    except ValidationError as exc:
        raise InputError(f"file {str(path)!r}: {_first_error(exc)}") from None


def _first_error(exc: ValidationError) -> str:
    """The first validation error as "field 'a.b' = value: what is valid" (one line)."""
    first = exc.errors()[0]
    where = ".".join(str(p) for p in first["loc"])
    msg = str(first["msg"]).removeprefix("Value error, ")
    value = first.get("input")
    given = ""
    if first.get("type") != "missing" and (value is None or isinstance(value, (bool, int, float, str))):
        text = repr(value)
        given = f" = {text if len(text) <= 60 else text[:57] + '...'}"
    if where:
        return f"field {where!r}{given}: {msg}"
    return msg


# --- Specimen (fabrication, issue 5) ------------------------------------------


class SpecimenPart(BaseModel):
    """One printed particle (or a trimmed piece of one) in the fixture, in mm.

    ``outline`` is exact: vertices ``(x, y, bulge)`` counter-clockwise, where
    ``bulge`` belongs to the edge to the next vertex (0 straight, tan(Δ/4) for an
    arc of angle Δ on the circle of ``radius`` about ``centre``; the DXF LWPOLYLINE
    convention).  A full disc is two half-circle arcs.  Polygons for printing are
    tessellated from it at export time (printer chord error).
    """

    model_config = DOCUMENT_CONFIG

    id: int = Field(description="1-based, bottom row first, left to right")
    material: str
    kind: Literal["soft", "hard"]
    shape: Literal["full", "half", "segment", "polygon"]
    centre: Point = Field(description="centre of the (uncut) disc; may lie outside the cavity")
    radius: Radius
    height_mm: float = Field(gt=0, description="depth inside the cavity across the cut; 2·radius when full")
    area_mm2: float = Field(ge=0, description="exact area inside the cavity")
    outline: tuple[tuple[Coord, Coord, float], ...] = Field(min_length=2)
    dropped: Literal["", "hard", "thin"] = Field(
        "", description="why the piece is not printed: hard discs are never trimmed; thin = below min_piece_mm")


class BomLine(BaseModel):
    """One line of the bill of materials: identical parts of one material and shape."""

    model_config = DOCUMENT_CONFIG

    material: str
    kind: Literal["soft", "hard"]
    shape: Literal["full", "half", "segment", "polygon"]
    count: int = Field(ge=1)
    radius_mm: float = Field(gt=0)
    height_mm: float | None = Field(None, gt=0, description="segment (and half) height; None for full discs")
    area_mm2: float = Field(ge=0, description="area of one part")


class Specimen(Document):
    """A finite specimen: the design's initial pattern tiled in a rectangular fixture.

    Frame: x horizontal, y vertical = loading direction θ; origin at the cavity's
    lower-left corner; the cavity is [0, width_mm] × [0, height_mm].
    """

    kind: Literal["specimen"] = "specimen"
    design: Design
    pattern: str
    rotation_deg: float = Field(description="rotation of the design's initial cell, 90° − θ")
    cells: tuple[Count, Count] = Field(description="rectangular periods along x and y")
    period_mm: tuple[Positive, Positive]
    width_mm: float = Field(gt=0, le=MAX_COORD_MM)
    height_mm: float = Field(gt=0, le=MAX_COORD_MM)
    thickness_mm: Size
    min_piece_mm: float = Field(ge=0)
    soft_material: str
    hard_material: str
    parts: tuple[SpecimenPart, ...] = Field(min_length=1, description="at least one printed part")
    dropped: tuple[SpecimenPart, ...] = ()
    bill_of_materials: tuple[BomLine, ...]
    covered_fraction: float = Field(ge=0, description="area of the parts over the cavity area")
    warnings: tuple[str, ...] = ()

    @model_validator(mode="after")
    def _parts_meet_the_cavity(self) -> "Specimen":
        for what, group in (("part", self.parts), ("dropped piece", self.dropped)):   # each numbered on its own
            ids = [p.id for p in group]
            if len(set(ids)) != len(ids):
                twice = next(i for i in ids if ids.count(i) > 1)
                raise ValueError(f"{what} id {twice} is used more than once; valid: one {what} per id (a specimen "
                                 "from 'granular specimen')")
        for p in self.parts + self.dropped:
            if _outside_cavity(p.centre, p.radius, self.width_mm, self.height_mm):
                raise ValueError(f"part {p.id} (centre {list(p.centre)!r}, radius {p.radius:g} mm) lies outside the "
                                 f"cavity [0, {self.width_mm:g}] × [0, {self.height_mm:g}] mm; valid: parts that meet it")
            material = self.soft_material if p.kind == "soft" else self.hard_material
            if p.material != material:
                raise ValueError(f"part {p.id} ({p.kind}) is of material {p.material!r}, but the specimen's {p.kind} "
                                 f"material is {material!r}; valid: every {p.kind} part of {material!r}")
        _parts_apart(self.parts)
        return self


#: how far two bodies' circles may overlap in a specimen or scene document: MAX_OVERLAP_MM, or
#: MAX_OVERLAP_FRACTION of the smallest radius where that is less (a design of R = 0.1 mm).  The
#: exact layouts the tool writes are tangent to ~1e-12 mm.  A layout perturbed for the decks
#: (``fabrication.perturbed_specimen``, std ≤ 0.005 mm per coordinate) starts tangent pairs a few
#: jitters into each other: within the paper's bound of 0.048 mm, not within a 0.2 mm design's
#: 0.0016 mm — it lives in memory and is never written as a document or validated again
MAX_OVERLAP_MM = 0.05
MAX_OVERLAP_FRACTION = 0.02


def overlap_tolerance(radii) -> float:
    """The overlap (mm) a document's circles of ``radii`` may have: MAX_OVERLAP_MM or
    MAX_OVERLAP_FRACTION of the smallest radius, whichever is less."""
    return min(MAX_OVERLAP_MM, MAX_OVERLAP_FRACTION * min(radii))


def _parts_apart(parts) -> None:
    """ValueError naming the two parts whose circles overlap most, if by more than
    ``overlap_tolerance`` (a hand edit that moved a part onto another: no print or model of it is
    meaningful)."""
    worst = _worst_overlap([p.centre for p in parts], [p.radius for p in parts])
    if worst is not None:
        a, b, depth = worst
        pa, pb = sorted((parts[a], parts[b]), key=lambda p: p.id)
        raise ValueError(f"parts {pa.id} and {pb.id} overlap by {depth:.3g} mm (centres {list(pa.centre)!r} and "
                         f"{list(pb.centre)!r}, radii {pa.radius:g} and {pb.radius:g} mm); valid: parts whose circles "
                         f"at most touch (overlap ≤ {overlap_tolerance([p.radius for p in parts]):.3g} mm), as "
                         "'granular specimen' lays them out")


def _worst_overlap(centres, radii) -> tuple[int, int, float] | None:
    """(i, j, depth) of the two circles that overlap most, if by more than ``overlap_tolerance``,
    else None.  Two circles overlap only within twice the larger one's radius of its centre, so each
    circle's k-d tree neighbours within 2 r_i find every overlapping pair (from its larger
    circle): linear in the circles however the layout is shaped, and one outsized radius costs
    one long query, not a search of every pair (a test holds it to the search over every pair)."""
    import numpy as np
    from scipy.spatial import cKDTree

    c = np.asarray(centres, dtype=float).reshape(-1, 2)
    r = np.asarray(radii, dtype=float)
    if len(r) < 2:
        return None
    near = cKDTree(c).query_ball_point(c, 2.0 * r, return_sorted=False)
    counts = np.fromiter((len(v) for v in near), dtype=np.intp, count=len(near))
    a = np.repeat(np.arange(len(r)), counts)
    b = np.concatenate([np.asarray(v, dtype=np.intp) for v in near]) if counts.sum() else np.zeros(0, np.intp)
    keep = a != b
    a, b = a[keep], b[keep]
    depth = r[a] + r[b] - np.hypot(*(c[a] - c[b]).T)
    if not len(depth) or depth.max() <= overlap_tolerance(r):
        return None
    w = int(np.argmax(depth))
    i, j = sorted((int(a[w]), int(b[w])))
    return i, j, float(depth[w])


register_document("specimen", Specimen)
__all__ += ["SpecimenPart", "BomLine", "Specimen"]


# --- Scene (issue 7: the built-in simulator's input) -------------------------------


class SceneMaterial(BaseModel):
    """A material as the simulator needs it (copied from the database into the scene)."""

    model_config = DOCUMENT_CONFIG

    name: str
    model: Literal["linear-elastic", "mooney-rivlin", "neo-hookean"]
    C10_MPa: float | None = None
    C01_MPa: float | None = None
    D1_per_MPa: float | None = None
    E_MPa: float | None = None
    nu: float | None = None

    @model_validator(mode="after")
    def _a_valid_material(self) -> "SceneMaterial":
        """The database's own checks (``materials.parse_material``): a hand-edited ν of 0.7 or a
        D1 of 1e300 is refused here, as ``materials add`` refuses it."""
        from .materials.models import parse_material

        try:
            parse_material(self.model_dump(exclude_none=True))
        except InputError as exc:
            raise ValueError(str(exc)) from None
        return self


class SceneImperfection(BaseModel):
    """Scatter for Monte-Carlo robustness: ``radius`` (relative, std of r/r0 − 1) or
    ``position`` (mm, std of each centre coordinate), drawn with ``seed``."""

    model_config = DOCUMENT_CONFIG

    kind: Literal["radius", "position"]
    scatter: float = Field(ge=0)
    seed: int = Field(default=0, ge=0)


MIN_STRAIN = -0.6     # the most compressive strain a scene may ask for (``granular scene --strain``)
#: the largest Coulomb friction coefficient a scene takes (``sim.scene.check_friction`` too): printed
#: polymers against each other and the fixture are well below it (the paper: 0.1 with mineral oil);
#: above it is a typo, not a material
MAX_FRICTION = 1.0
#: the largest jitter or position scatter of a scene, as a fraction of its smallest radius: beyond,
#: overlaps pass the contact model's working penetration (``granular scene`` checks its options by it)
MAX_SCATTER_FRACTION = 0.25
MAX_RADIUS_SCATTER = 0.1   # largest radius scatter (std of r/r0 − 1): 3σ = 30 % is already a different particle
MAX_HOLD_STRAIN = 0.1    # the longest holding step a scene may ask for (|ε|; the decks' is 0.01)
MAX_FRICTION_PASSES = 5   # SceneResolution.friction_passes (``granular scene --friction-passes``)
MAX_CONTACT_SAMPLES = 4   # SceneResolution.contact_samples (``granular scene --contact-samples``)


class SceneLoading(BaseModel):
    """F̄app(ε) = I + ε n⊗n along θ (lateral direction held), ε following ``path``
    from 0 (e.g. (-0.3,) or (-0.3, 0.0) to unload) in steps of at most ``d_strain``.
    ``hold_strain`` > 0: every part's centre is held at its affine position F̄ X until
    |ε| = hold_strain, then released — the FE decks' holding step (effect ``hold``); the
    first waypoint must lie beyond it."""

    model_config = DOCUMENT_CONFIG

    theta_deg: float
    path: tuple[float, ...] = Field(min_length=1)
    d_strain: float = Field(default=0.01, gt=0, le=0.1)
    hold_strain: float = Field(default=0.0, ge=0.0, lt=MAX_HOLD_STRAIN)

    @model_validator(mode="after")
    def _hold_before_first_waypoint(self) -> "SceneLoading":
        if self.hold_strain > 0 and not self.path[0] < -self.hold_strain:
            raise ValueError(f"hold_strain = {self.hold_strain!r} reaches the first waypoint "
                             f"{self.path[0]!r}; valid: a hold that ends before it, "
                             f"0 ≤ hold_strain < {-self.path[0]!r}")
        return self

    @field_validator("path")
    @classmethod
    def _path_moves(cls, path: tuple[float, ...]) -> tuple[float, ...]:
        """Every waypoint finite, in [MIN_STRAIN, 0], and away from the one before (from 0):
        a leg of zero length would be an increment of zero strain."""
        here = 0.0
        for k, eps in enumerate(path):
            if not (MIN_STRAIN <= eps <= 0.0):              # also refuses NaN
                raise ValueError(f"waypoint {k} = {eps!r}; valid: {MIN_STRAIN} ≤ ε ≤ 0, compression negative")
            if abs(eps - here) < 1e-9:
                raise ValueError(f"waypoint {k} = {eps!r} repeats the strain before it ({here!r}); "
                                 "valid: each waypoint moves, from ε = 0")
            here = eps
        return path


class SceneResolution(BaseModel):
    """Discretisation and solver settings.  ``rings``: rings of the soft-disc mesh
    (6·rings boundary nodes); ``force_tol``: Newton stops when every nodal force is
    below force_tol·G0·h (h = boundary node spacing); ``penalty``: contact stiffness
    per boundary node in units of G0 (soft contacts) and ``penalty_hard`` for hard–hard;
    ``smoothing``: the contact law's onset width in units of h/penalty (an accuracy
    for time trade, docs/sim.md); ``max_iterations``: Newton iterations per solve before
    the increment is cut back — a solve whose energy is still falling goes on, to 4×;
    ``friction_passes``: how many times a converged increment is solved again with its
    friction lagged from its own end (normal forces, tangents and contacts at the solution,
    slip still from the increment's start) — 0 lags them from the start only, so a contact
    that closes within the increment has no friction in it (sim/friction.py);
    ``contact_samples``: points per soft boundary segment, on the arc through its two nodes,
    that also press on the rigid hard discs — 0 lets a hard disc sink between two nodes
    (sim/hard_contact.py)."""

    model_config = DOCUMENT_CONFIG

    rings: int = Field(default=8, ge=2, le=40)
    force_tol: float = Field(default=1e-6, gt=0, lt=1)
    max_iterations: int = Field(default=60, ge=1)
    penalty: float = Field(default=100.0, gt=0)
    penalty_hard: float = Field(default=1000.0, gt=0)
    max_cutbacks: int = Field(default=4, ge=0)
    smoothing: float = Field(default=1.0, gt=0, le=100)
    friction_passes: int = Field(default=0, ge=0, le=MAX_FRICTION_PASSES)
    contact_samples: int = Field(default=0, ge=0, le=MAX_CONTACT_SAMPLES)


class ScenePart(BaseModel):
    """A trimmed soft piece of a fixture scene (a half disc, segment or polygon cut by the
    walls): ``outline`` exact, (x, y, bulge) counter-clockwise as in ``SpecimenPart``;
    ``centre``/``radius`` those of the uncut disc (mm); ``part`` the specimen part id."""

    model_config = DOCUMENT_CONFIG

    part: int
    shape: Literal["half", "segment", "polygon"]
    centre: Point
    radius: Radius
    outline: tuple[tuple[Coord, Coord, float], ...] = Field(min_length=2)


class Scene(Document):
    """What the built-in simulator runs: geometry, materials, interactions, loading.

    ``geometry = "unit-cell"``: a periodic cell of ``cells`` = (m1, m2) primitive cells of the
    pattern, spanned by ``a1`` and ``a2`` — the whole cell's vectors, m1 and m2 times the
    pattern's (mm) — holding ``discs`` (mm, L = soft, S = hard).  ``"fixture"``: the full specimen in its
    walls — a1 = (W0, 0) and a2 = (0, H0) span the cavity [0, W0] × [0, H0] (y is the
    loading direction, the top wall is the plate moved to y = (1 + ε) H0), ``discs`` the
    whole soft and hard discs and ``parts`` the trimmed soft pieces; ``loading.theta_deg``
    is 90 (the specimen frame) and ``source`` keeps the design's pair, χ and θ.
    """

    kind: Literal["scene"] = "scene"
    geometry: Literal["unit-cell", "fixture"] = "unit-cell"
    source: dict[str, str | float] = Field(default_factory=dict)
    cells: tuple[Count, Count] = (1, 1)
    a1: Point
    a2: Point
    discs: tuple[DiscDoc, ...]
    parts: tuple[ScenePart, ...] = Field(default=(), description="trimmed soft pieces (fixture scenes)")
    thickness_mm: Size
    soft_material: SceneMaterial
    hard_material: SceneMaterial
    mu_particle: float = Field(default=0.0, ge=0, le=MAX_FRICTION)
    mu_wall: float = Field(default=0.0, ge=0, le=MAX_FRICTION)
    loading: SceneLoading
    resolution: SceneResolution = SceneResolution()
    imperfections: tuple[SceneImperfection, ...] = ()
    seed: int = Field(default=0, ge=0)
    perturbation_mm: float = Field(default=1e-3, ge=0, description="seeded rigid jitter of every body (breaks symmetric starts)")
    snapshot_every: int = Field(default=5, ge=1)
    hard_particles: Literal["auto", "deformable"] = Field(
        default="auto", description="auto: rigid when E_hard / E0_soft ≥ 100, else meshed and elastic; "
        "deformable: always meshed and elastic (to check the rigid assumption)")

    @model_validator(mode="after")
    def _has_bodies_and_area(self) -> "Scene":
        if not self.discs and not self.parts:
            raise ValueError("the scene has no disc and no part; valid: at least one body")
        if self.geometry == "fixture":
            if not (self.a1[0] > 0 and self.a1[1] == 0 and self.a2[0] == 0 and self.a2[1] > 0):
                raise ValueError(f"fixture a1 = {list(self.a1)!r}, a2 = {list(self.a2)!r}; valid: a1 = (W0, 0) and "
                                 "a2 = (0, H0) with the cavity's width W0 > 0 and height H0 > 0 (mm)")
            W, H = self.a1[0], self.a2[1]
            for i, (c, r) in enumerate([((d.x, d.y), d.radius) for d in self.discs] +
                                       [(p.centre, p.radius) for p in self.parts]):
                if _outside_cavity(c, r, W, H):
                    what = f"disc {i}" if i < len(self.discs) else f"part {self.parts[i - len(self.discs)].part}"
                    raise ValueError(f"{what} (centre {list(c)!r}, radius {r:g} mm) lies outside the cavity "
                                     f"[0, {W:g}] × [0, {H:g}] mm; valid: bodies that meet it")
        else:
            _spanning(self.a1, self.a2, "unit cell")
        self._bodies_apart()
        radii = [d.radius for d in self.discs] + [p.radius for p in self.parts]
        # a jitter or a scatter of centres beyond a quarter of the smallest radius is not an
        # imperfection but overlaps past the contact model's working penetration (``granular scene``)
        limit = MAX_SCATTER_FRACTION * min(radii)
        if self.perturbation_mm > limit:
            raise ValueError(f"perturbation_mm = {self.perturbation_mm:g}; valid: 0 … {limit:.3g} mm (a quarter of "
                             "the smallest radius)")
        for imp in self.imperfections:
            top = MAX_RADIUS_SCATTER if imp.kind == "radius" else limit
            if imp.scatter > top:
                raise ValueError(f"imperfection {imp.kind} scatter = {imp.scatter:g}; valid: 0 … {top:.3g}"
                                 + ("" if imp.kind == "radius" else " mm (a quarter of the smallest radius)"))
        return self

    def _bodies_apart(self) -> None:
        """ValueError naming the two bodies whose circles overlap most, if by more than
        ``overlap_tolerance``: a fixture's discs and trimmed pieces, a unit cell's discs with their
        images in the eight cells around it (shifted by ±a1, ±a2: the whole cell's vectors)."""
        centres = [(d.x, d.y) for d in self.discs] + [p.centre for p in self.parts]
        radii = [d.radius for d in self.discs] + [p.radius for p in self.parts]
        names = [f"disc {i}" for i in range(len(self.discs))] + [f"part {p.part}" for p in self.parts]
        shifts = [(0, 0)]
        if self.geometry == "unit-cell":
            shifts += [(i, j) for i in (-1, 0, 1) for j in (-1, 0, 1) if (i, j) != (0, 0)]
        A1, A2 = self.a1, self.a2             # the whole periodic cell's vectors (m1 a1, m2 a2 of the pattern)
        n = len(centres)
        every = [(x + i * A1[0] + j * A2[0], y + i * A1[1] + j * A2[1]) for i, j in shifts for x, y in centres]
        worst = _worst_overlap(every, radii * len(shifts))
        if worst is None:
            return
        a, b, depth = sorted(worst[:2]) + [worst[2]]
        shift = tuple(u - v for u, v in zip(shifts[b // n], shifts[a // n]))
        image = "" if shift == (0, 0) else f" (its image {shift[0]:+d} a1, {shift[1]:+d} a2)"
        raise ValueError(f"{names[a % n]} and {names[b % n]}{image} overlap by {depth:.3g} mm; valid: bodies whose "
                         f"circles at most touch (overlap ≤ {overlap_tolerance(radii):.3g} mm), as 'granular scene' "
                         "lays them out")


register_document("scene", Scene)
__all__ += ["SceneMaterial", "SceneImperfection", "SceneLoading", "SceneResolution", "ScenePart", "Scene"]
