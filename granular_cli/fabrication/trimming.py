"""Trimming discs against the axis-aligned fixture walls: exact, vectorised.

A disc of radius ρ centred at c meets the cavity box [x0, x1] × [y0, y1].  For each
wall we measure the *overhang* (how far the disc reaches beyond the wall) and the
*depth* (how far it reaches into the cavity, perpendicular to that wall, = 2ρ −
overhang).  Everything below is closed-form, so a 100 × 100-cell specimen trims in
milliseconds and a cut through a centre gives an exact half.

Classification of a disc (the rule documented in docs/fabrication.md):

* no wall overhang above ``SLIVER_MM`` → ``full`` (a disc tangent to a wall is full);
* it does not reach into the cavity (area ≈ 0) → absent, not a part at all;
* one wall cuts it → ``half`` when the wall passes within ``CUT_THROUGH_CENTRE_MM``
  of the centre, else ``segment`` with height = depth;
* two or more walls cut it (a corner) → ``polygon`` (convex, arcs and straight edges);
* a cut piece is *kept* only if it is soft and its height (smallest depth over
  the cutting walls) is at least ``min_piece_mm``; hard particles are never
  trimmed (a cut stiff inclusion would change the contact mechanics the design
  relies on), and thinner soft pieces cannot be printed or handled.
"""

from __future__ import annotations

import math

import numpy as np

from ..tolerances import CUT_THROUGH_CENTRE_MM, SLIVER_MM

__all__ = [
    "FULL", "HALF", "SEGMENT", "POLYGON", "SHAPES", "overhangs", "disc_box_area",
    "segment_area", "classify", "piece_outline",
]

FULL, HALF, SEGMENT, POLYGON = 0, 1, 2, 3
SHAPES = ("full", "half", "segment", "polygon")

#: A piece whose exact area is below this (mm²) does not reach into the cavity
#: (a disc just outside a corner, or tangent from outside).
_EMPTY_AREA_MM2 = SLIVER_MM**2


def overhangs(centres: np.ndarray, radii: np.ndarray, box) -> np.ndarray:
    """(n, 4) float, mm: how far each disc reaches beyond the walls x0, x1, y0, y1."""
    x0, y0, x1, y1 = box
    cx, cy = centres[:, 0], centres[:, 1]
    return np.stack([x0 - (cx - radii), (cx + radii) - x1, y0 - (cy - radii), (cy + radii) - y1], axis=1)


def segment_area(radius, height):
    """Area of a circular segment of ``height`` (0 ≤ h ≤ 2ρ), mm²: ρ² acos(1 − h/ρ) − (ρ − h)√(2ρh − h²)."""
    radius, height = np.asarray(radius, float), np.asarray(height, float)
    d = radius - height
    # ρ² − d² as h (2ρ − h): exact at h = 2ρ, where ρ² − d² cancels to an ulp whose square root
    # (≈ 1e-7) spoilt a full disc's area at the 1e-9 level
    return radius**2 * np.arccos(np.clip(d / radius, -1, 1)) - d * np.sqrt(np.maximum(height * (2 * radius - height), 0))


def _column_primitive(x, r):
    """∫₀ˣ √(r² − t²) dt for |x| ≤ r.  Written with s = √((r − x)(r + x)) and atan2(x, s), not
    r² − x² and arcsin(x/r): near x = ±r both of those lose most of their digits (a disc 1e-15 mm
    inside a wall came out 1.3e-9 short of πr², a hypothesis example), these keep them."""
    x = np.clip(x, -r, r)
    s = np.sqrt(np.maximum((r - x) * (r + x), 0.0))
    return 0.5 * (x * s + r * r * np.arctan2(x, s))


def disc_box_area(centres: np.ndarray, radii: np.ndarray, box) -> np.ndarray:
    """(n,) float, mm²: exact area of each disc inside the box.

    Integrates the disc's column height ``min(y1, s) − max(y0, −s)`` with
    ``s = √(ρ² − x²)`` in closed form between its breakpoints (where s = |y0|, |y1|
    and the walls x0, x1), in the disc's own coordinates.
    """
    centres = np.asarray(centres, float)
    r = np.asarray(radii, float)[:, None]
    x0, y0, x1, y1 = box
    lo = np.maximum(x0 - centres[:, 0:1], -r)
    hi = np.minimum(x1 - centres[:, 0:1], r)
    b0 = y0 - centres[:, 1:2]
    b1 = y1 - centres[:, 1:2]
    k0 = np.sqrt(np.maximum(r * r - b0 * b0, 0.0))
    k1 = np.sqrt(np.maximum(r * r - b1 * b1, 0.0))
    cuts = np.concatenate([lo, hi, -k0, k0, -k1, k1], axis=1)
    cuts = np.sort(np.clip(cuts, lo, np.maximum(hi, lo)), axis=1)
    a, b = cuts[:, :-1], cuts[:, 1:]
    mid = 0.5 * (a + b)
    s_mid = np.sqrt(np.maximum(r * r - mid * mid, 0.0))
    prim = _column_primitive(b, r) - _column_primitive(a, r)  # ∫ s over [a, b]
    width = b - a
    top = np.where(b1 < s_mid, b1 * width, prim)        # ∫ min(y1, s)
    bottom = np.where(b0 > -s_mid, b0 * width, -prim)   # ∫ max(y0, −s)
    inside = np.minimum(b1, s_mid) > np.maximum(b0, -s_mid)
    return np.sum(np.where(inside, top - bottom, 0.0), axis=1)


def classify(centres: np.ndarray, radii: np.ndarray, hard: np.ndarray, box, min_piece_mm: float):
    """Shape, height, exact area and fate of every disc against the box.

    Parameters
    ----------
    centres : (n, 2) float, mm
    radii : (n,) float, mm
    hard : (n,) bool
        True for hard (small) discs, which are never trimmed.
    box : (x0, y0, x1, y1), mm
    min_piece_mm : float
        Smallest height a trimmed soft piece may have.

    Returns
    -------
    dict of (n,) arrays: ``shape`` (FULL/HALF/SEGMENT/POLYGON), ``height`` (mm; 2ρ for
    a full disc, else the smallest depth over the cutting walls), ``area`` (mm²,
    exact), ``present`` (reaches into the cavity), ``kept`` (is a part),
    ``reason`` (why a present piece is dropped: "" kept, "hard" or "thin").
    """
    over = overhangs(centres, radii, box)
    cut = over > SLIVER_MM
    ncut = cut.sum(axis=1)
    depth = 2.0 * radii[:, None] - over
    height = np.where(ncut > 0, np.where(cut, depth, np.inf).min(axis=1), 2.0 * radii)
    area = disc_box_area(centres, radii, box)
    present = (area > _EMPTY_AREA_MM2) & (height > SLIVER_MM)
    through = np.abs(np.where(cut, over, np.inf) - radii[:, None]).min(axis=1) <= CUT_THROUGH_CENTRE_MM
    shape = np.full(len(radii), FULL)
    shape[ncut == 1] = SEGMENT
    shape[(ncut == 1) & through] = HALF
    shape[ncut >= 2] = POLYGON
    height = np.where(shape == HALF, radii, height)  # exact: the cut is through the centre
    trimmed = ncut > 0
    reason = np.full(len(radii), "", dtype=object)
    reason[trimmed & hard] = "hard"
    reason[trimmed & ~hard & (height < min_piece_mm)] = "thin"
    kept = present & (reason == "")
    return {"shape": shape, "height": height, "area": area, "present": present, "kept": kept,
            "reason": reason}


def piece_outline(centre, radius: float, box) -> list[tuple[float, float, float]]:
    """Exact outline of disc ∩ box as DXF-style vertices ``(x, y, bulge)``, counter-clockwise.

    ``bulge`` belongs to the edge from this vertex to the next: 0 for a straight
    edge (along a wall), ``tan(Δ/4)`` for a circular arc of included angle Δ.  A
    full disc is two half-circle arcs (bulge 1).
    """
    cx, cy = float(centre[0]), float(centre[1])
    r = float(radius)
    x0, y0, x1, y1 = (float(v) for v in box)
    over = overhangs(np.array([[cx, cy]]), np.array([r]), box)[0]
    cut = over > SLIVER_MM
    if not cut.any():
        return [(cx + r, cy, 1.0), (cx - r, cy, 1.0)]
    eps = 1e-9
    pts: list[tuple[float, float]] = []
    for w, (axis, value) in enumerate(((0, x0), (0, x1), (1, y0), (1, y1))):
        if not cut[w]:
            continue
        d = value - (cx if axis == 0 else cy)
        k = math.sqrt(max(r * r - d * d, 0.0))
        for sgn in (-1.0, 1.0):
            p = (value, cy + sgn * k) if axis == 0 else (cx + sgn * k, value)
            if x0 - eps <= p[0] <= x1 + eps and y0 - eps <= p[1] <= y1 + eps:
                pts.append(p)
    for wx, wy, px, py in ((0, 2, x0, y0), (1, 2, x1, y0), (1, 3, x1, y1), (0, 3, x0, y1)):
        if cut[wx] and cut[wy] and math.hypot(px - cx, py - cy) <= r + eps:
            pts.append((px, py))
    uniq: list[tuple[float, float]] = []
    for p in pts:
        if all(abs(p[0] - q[0]) > 1e-7 or abs(p[1] - q[1]) > 1e-7 for q in uniq):
            uniq.append(p)
    mx = sum(p[0] for p in uniq) / len(uniq)
    my = sum(p[1] for p in uniq) / len(uniq)
    if len(uniq) > 2:
        uniq.sort(key=lambda p: math.atan2(p[1] - my, p[0] - mx))
    out = []
    for i, p in enumerate(uniq):
        q = uniq[(i + 1) % len(uniq)]
        bulge = 0.0
        on_p = abs(math.hypot(p[0] - cx, p[1] - cy) - r) < 1e-7
        on_q = abs(math.hypot(q[0] - cx, q[1] - cy) - r) < 1e-7
        if on_p and on_q:
            t0 = math.atan2(p[1] - cy, p[0] - cx)
            delta = (math.atan2(q[1] - cy, q[0] - cx) - t0) % (2 * math.pi)
            tm = t0 + delta / 2
            mxa, mya = cx + r * math.cos(tm), cy + r * math.sin(tm)
            if delta > 1e-12 and x0 - eps <= mxa <= x1 + eps and y0 - eps <= mya <= y1 + eps:
                bulge = math.tan(delta / 4)
        out.append((float(p[0]), float(p[1]), float(bulge)))
    return out
