"""Specimen layout: tile the loading-frame pattern in a snug rectangular fixture.

The snug fixture of N × M periods (paper §2, generalised):

* bottom and top walls pass through the centres of a row of large discs (those
  become halves), so the height is ``M·Ly``;
* the side walls are tangent to the full large discs of those rows, so the width
  is ``N·Lx + 2R``.

For the paper's P8' at χ = 0.4, R = 6 mm this is 5 × 3 periods:
2R + 5√3(R + r) = 84.746 mm by 9(R + r) = 75.6 mm.  Discs crossing a wall are
trimmed by :mod:`.trimming`; the rule for pieces too small to use is there.
"""

from __future__ import annotations

import math

import numpy as np

from ..documents import MAX_COORD_MM, BomLine, Design, Specimen, SpecimenPart
from ..errors import DesignError, InputError
from ..tolerances import SNUG_SIZE_MM
from .frame import LoadingFrame, loading_frame
from .trimming import SHAPES, classify, piece_outline

__all__ = ["DEFAULT_MIN_PIECE_MM", "MAX_PARTICLES", "check_unit_cell_size", "snug_size", "cells_for_size", "make_specimen",
           "bill_of_materials"]

#: Default smallest height of a trimmed soft piece (mm).  A 6.5 mm tall cylinder
#: sliver thinner than ~1.5 mm tears when removed from the support material and
#: cannot be placed by hand; the paper's thinnest piece is 4.73 mm.
DEFAULT_MIN_PIECE_MM = 1.5

#: The most particles a specimen may lay out: 1e5 make a specimen document of some 50 MB, and
#: every later step (scene, deck, print set) grows with them; the paper's 5 × 3 has 119.
MAX_PARTICLES = 100_000


def _large_radius(frame: LoadingFrame) -> float:
    return float(max(r for r, k in zip(frame.cell.radii, frame.cell.kinds) if k == "L"))


def snug_size(frame: LoadingFrame, nx: int, ny: int) -> tuple[float, float]:
    """(width, height) in mm of the snug fixture of ``nx`` × ``ny`` periods."""
    lx, ly = frame.period
    return nx * lx + 2.0 * _large_radius(frame), ny * ly


def cells_for_size(frame: LoadingFrame, width_mm: float, height_mm: float) -> tuple[int, int]:
    """Periods (nx, ny) of the snug fixture within ``SNUG_SIZE_MM`` of width × height.

    Raises ``InputError`` naming the nearest snug sizes when the size does not fit
    the lattice, or the one-period size when it is smaller than one period.
    """
    lx, ly = frame.period
    two_r = 2.0 * _large_radius(frame)
    w1, h1 = snug_size(frame, 1, 1)
    for name, value in (("width", width_mm), ("height", height_mm)):
        if not math.isfinite(value) or value <= 0:
            raise InputError(f"fixture {name} = {value:g} mm must be a positive length")
        if value > MAX_COORD_MM:        # 1e300 mm made a period count of 300 digits in the message
            raise InputError(f"fixture {name} = {value:g} mm; valid: a length up to {MAX_COORD_MM:g} mm "
                             "(the coordinates a document holds)")
    if width_mm < w1 - SNUG_SIZE_MM or height_mm < h1 - SNUG_SIZE_MM:
        raise InputError(f"fixture {width_mm:g} × {height_mm:g} mm is smaller than one period of the "
                         f"pattern; the smallest snug fixture is {w1:.3f} × {h1:.3f} mm (--cells 1x1)")
    out = []
    for name, value, step, offset in (("width", width_mm, lx, two_r), ("height", height_mm, ly, 0.0)):
        n = (value - offset) / step
        k = max(1, round(n))
        if abs(k * step + offset - value) <= SNUG_SIZE_MM:
            out.append(k)
            continue
        lo, hi = max(1, math.floor(n)), max(1, math.ceil(n))
        near = sorted({lo, hi, max(1, lo - 1) if lo == hi else lo})
        sizes = ", ".join(f"{j * step + offset:.3f} mm ({j} periods)" for j in near)
        raise InputError(f"fixture {name} = {value:g} mm does not fit the lattice snugly (within "
                         f"{SNUG_SIZE_MM} mm); nearest snug {name}s: {sizes}")
    return out[0], out[1]


def check_unit_cell_size(m1: int, m2: int, per_cell: int, name: str = "--cells") -> int:
    """The discs of a periodic unit cell of ``m1`` × ``m2`` primitive cells holding ``per_cell``
    each — no more than a specimen may hold (``MAX_PARTICLES``), checked before anything is
    built: ``InputError`` naming the option, the count and the largest valid M1·M2."""
    n = m1 * m2 * per_cell
    if n > MAX_PARTICLES:
        raise InputError(f"{name} = {m1}x{m2} would put {n:,} discs in the scene, above the limit of "
                         f"{MAX_PARTICLES:,}; valid: fewer cells, M1·M2 ≤ {MAX_PARTICLES // per_cell:,} "
                         "for this design")
    return n


def _check_particle_budget(frame: LoadingFrame, nx: int, ny: int) -> int:
    """About how many discs the fixture of ``nx`` × ``ny`` periods holds (those of one period
    times (nx + 1)(ny + 1), the walls' partial discs included), checked before any tiling:
    ``InputError`` naming the cells, the estimate and ``MAX_PARTICLES`` above it."""
    per_period = len(frame.disc_sites()[0])
    n = per_period * (nx + 1) * (ny + 1)
    if n > MAX_PARTICLES:
        raise InputError(f"cells = {nx}x{ny} would lay out about {n:,} particles ({per_period} per period), above "
                         f"the limit of {MAX_PARTICLES:,}; valid: fewer periods, (N+1)·(M+1) ≤ "
                         f"{MAX_PARTICLES // per_period:,} for this pattern (the paper's specimen: 5x3)")
    return n


def _tile(frame: LoadingFrame, box) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every disc of the infinite pattern whose bounding square meets ``box`` (frame coords)."""
    sites, radii, kinds = frame.disc_sites()
    lx, ly = frame.period
    x0, y0, x1, y1 = box
    reach = float(radii.max())
    i = np.arange(math.floor((x0 - reach) / lx) - 1, math.ceil((x1 + reach) / lx) + 1)
    j = np.arange(math.floor((y0 - reach) / ly) - 1, math.ceil((y1 + reach) / ly) + 1)
    jj, ii = np.meshgrid(j, i, indexing="ij")
    shifts = np.column_stack([ii.ravel() * lx, jj.ravel() * ly])
    centres = (shifts[:, None, :] + sites[None, :, :]).reshape(-1, 2)
    rad = np.tile(radii, len(shifts))
    kin = np.tile(kinds, len(shifts))
    keep = ((centres[:, 0] + rad > x0) & (centres[:, 0] - rad < x1)
            & (centres[:, 1] + rad > y0) & (centres[:, 1] - rad < y1))
    return centres[keep], rad[keep], kin[keep]


def bill_of_materials(parts) -> tuple[BomLine, ...]:
    """Group parts by material, shape and size (radius, height to 1 µm): one line each."""
    groups: dict[tuple, list] = {}
    for p in parts:
        h = None if p.shape == "full" else round(p.height_mm, 3)
        key = (p.kind != "hard", p.material, p.shape, round(p.radius, 3), h)
        groups.setdefault(key, []).append(p)
    order = {s: i for i, s in enumerate(SHAPES)}
    lines = []
    for key in sorted(groups, key=lambda k: (k[0], k[1], order[k[2]], k[3], k[4] or 0.0)):
        ps = groups[key]
        _, material, shape, radius, h = key
        lines.append(BomLine(material=material, kind=ps[0].kind, shape=shape, count=len(ps),
                             radius_mm=ps[0].radius, height_mm=None if h is None else ps[0].height_mm,
                             area_mm2=ps[0].area_mm2))
    return tuple(lines)


def make_specimen(design: Design, cells: tuple[int, int] | None = None, *,
                  size_mm: tuple[float, float] | None = None,
                  min_piece_mm: float = DEFAULT_MIN_PIECE_MM) -> Specimen:
    """Lay out the design's initial pattern in a snug fixture and trim it.

    Give either ``cells`` = (periods along x, periods along y) or ``size_mm`` =
    (width, height), which is snapped to the snug size within ``SNUG_SIZE_MM``.
    The paper's specimen is ``make_specimen(make_design(), (5, 3))``.
    """
    if (cells is None) == (size_mm is None):
        raise InputError("give the fixture either as cells (NxM) or as width × height, not both or neither")
    if not math.isfinite(min_piece_mm) or min_piece_mm < 0:
        raise InputError(f"minimum piece height = {min_piece_mm:g} mm must be ≥ 0 (default {DEFAULT_MIN_PIECE_MM})")
    frame = loading_frame(design)
    if cells is None:
        cells = cells_for_size(frame, *size_mm)
    nx, ny = (int(c) for c in cells)
    if nx < 1 or ny < 1:
        raise InputError(f"cells = {nx}x{ny}: both counts must be at least 1")
    _check_particle_budget(frame, nx, ny)
    width, height = snug_size(frame, nx, ny)
    big_r = _large_radius(frame)
    # frame coordinates: large disc 0 at the origin; the cavity starts one radius to its left
    box_frame = (-big_r, 0.0, nx * frame.period[0] + big_r, ny * frame.period[1])
    centres, radii, kinds = _tile(frame, box_frame)
    centres = centres - (box_frame[0], box_frame[1])
    box = (0.0, 0.0, width, height)
    hard = kinds == "S"
    res = classify(centres, radii, hard, box, min_piece_mm)
    present = np.flatnonzero(res["present"])
    # bottom row first, left to right (rounded so a row's round-off does not reorder it)
    present = present[np.lexsort((np.round(centres[present, 0], 6), np.round(centres[present, 1], 6)))]
    mats = {True: design.hard_material, False: design.soft_material}
    parts, dropped = [], []
    # plain Python scalars once (numpy scalars per element would dominate the cost)
    cxs, cys = centres[present, 0].tolist(), centres[present, 1].tolist()
    rs, hs, areas = radii[present].tolist(), res["height"][present].tolist(), res["area"][present].tolist()
    shapes, hards = res["shape"][present].tolist(), hard[present].tolist()
    reasons, kept = res["reason"][present].tolist(), res["kept"][present].tolist()
    construct = SpecimenPart.model_construct
    for cx, cy, r, h, a, sh, hd, why, k in zip(cxs, cys, rs, hs, areas, shapes, hards, reasons, kept):
        c = (cx, cy)
        outline = ((cx + r, cy, 1.0), (cx - r, cy, 1.0)) if sh == 0 else tuple(piece_outline(c, r, box))
        target = parts if k else dropped
        target.append(construct(id=len(target) + 1, material=mats[hd], kind="hard" if hd else "soft",
                                shape=SHAPES[sh], centre=c, radius=r, height_mm=h, area_mm2=a,
                                outline=outline, dropped=why))
    if not parts:  # pragma: no cover - one period always holds full discs
        raise DesignError(f"fixture {width:.3f} × {height:.3f} mm holds no part")
    warnings = []
    thin = sum(p.dropped == "thin" for p in dropped)
    if thin:
        warnings.append(f"{thin} soft piece(s) thinner than {min_piece_mm:g} mm left out (gaps at the walls)")
    covered = sum(p.area_mm2 for p in parts) / (width * height)
    return Specimen.model_construct(
        design=design, pattern=design.initial, rotation_deg=frame.rotation_deg, cells=(nx, ny),
        period_mm=(float(frame.period[0]), float(frame.period[1])), width_mm=float(width),
        height_mm=float(height), thickness_mm=design.thickness_mm, min_piece_mm=float(min_piece_mm),
        soft_material=design.soft_material, hard_material=design.hard_material,
        parts=tuple(parts), dropped=tuple(dropped), bill_of_materials=bill_of_materials(parts),
        covered_fraction=float(covered), warnings=tuple(warnings), schema_version=1,
        tool_version=design.tool_version, kind="specimen")


#: the largest jitter ``perturbed_specimen`` takes, mm: it breaks symmetry, it is not a new layout —
#: the decks treat pairs within ``decks.specimen_layout.TOUCH_MM`` (0.05 mm) of tangency as
#: touching (a node at the contact point); a tangent pair's gap then changes with std ≈ 0.007 mm,
#: 7 std inside it (at 0.01 mm about 4 % of the draws lost a contact node: a review's 300 draws)
MAX_JITTER_MM = 0.005


def check_jitter(std_mm: float, name: str = "jitter") -> float:
    """``std_mm`` if it is a jitter ``perturbed_specimen`` takes (finite, 0 … ``MAX_JITTER_MM``),
    else InputError naming ``name`` (an option's, for the commands) and the valid range."""
    if not (math.isfinite(std_mm) and 0.0 <= std_mm <= MAX_JITTER_MM):
        raise InputError(f"{name} = {std_mm!r} mm: valid is a standard deviation 0 … {MAX_JITTER_MM:g} mm")
    return std_mm


def perturbed_specimen(specimen: Specimen, std_mm: float, seed: int = 0) -> Specimen:
    """``specimen`` with every full part moved rigidly by a seeded normal jitter of ``std_mm``
    per coordinate — the finite-element counterpart of a scene's ``perturbation_mm``: an exact
    layout is symmetric, and an implicit FE run could hold a symmetric path that any
    imperfection leaves (docs/sim-history.md, tenth session: on the paper's specimen CalculiX's exact
    layout lies 1.1–1.6 % RMS from two perturbed ones, 1.7 % apart — it does not).  Trimmed
    parts keep their cuts on the walls; a full part tangent to a wall (or to another part)
    starts up to a few jitters into it, as the built-in scene's bodies do.  The result's
    ``warnings`` say how it was perturbed (the decks' headers repeat them).  ``std_mm`` = 0
    returns ``specimen`` itself."""
    check_jitter(std_mm)
    if seed < 0:
        raise InputError(f"jitter seed = {seed}: valid is an integer ≥ 0")
    if std_mm == 0.0:
        return specimen
    rng = np.random.default_rng(seed)
    parts = []
    for p in specimen.parts:
        if p.shape == "full":
            dx, dy = (float(v) for v in rng.standard_normal(2) * std_mm)
            p = p.model_copy(update={"centre": (p.centre[0] + dx, p.centre[1] + dy),
                                     "outline": tuple((x + dx, y + dy, b) for x, y, b in p.outline)})
        parts.append(p)
    note = f"perturbed layout: every full part moved by a seeded normal jitter of {std_mm:g} mm (seed {seed})"
    return specimen.model_copy(update={"parts": tuple(parts), "warnings": (*specimen.warnings, note)})
