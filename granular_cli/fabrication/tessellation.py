"""Circle tessellation from the printer's resolution (chord error).

A regular n-gon inscribed in a circle of radius ρ deviates from it by the sagitta
ρ(1 − cos(π/n)); the smallest n with sagitta ≤ e is ``n = ⌈π / acos(1 − e/ρ)⌉``.
Arcs of a trimmed piece are split with the same largest angular step 2π/n, so
every edge of every outline is within e of the true boundary.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError

__all__ = ["DEFAULT_CHORD_ERROR_MM", "segments_for", "circle_polygon", "outline_polygon", "polygon_area"]

#: Default chord error: 16 µm, the xy resolution class of the Objet Connex printers
#: the paper used (42 µm voxels in x-y, 16 µm layers); a finer mesh prints no better.
DEFAULT_CHORD_ERROR_MM = 0.016


#: the fewest facets a printed circle may have: coarser, a part is no longer the cylinder the design
#: and the FE decks assume (12 facets: a chord error of 3.4 % of the radius)
MIN_PRINT_SEGMENTS = 12


def max_chord_error(radius: float) -> float:
    """The largest chord error (mm) that still gives a circle of ``radius`` MIN_PRINT_SEGMENTS facets."""
    return radius * (1.0 - math.cos(math.pi / MIN_PRINT_SEGMENTS))


def check_chord_error(chord_error_mm: float, smallest_radius: float, name: str = "chord error") -> float:
    """``chord_error_mm`` if it is positive and gives the smallest circle (``smallest_radius``, mm)
    at least MIN_PRINT_SEGMENTS facets, else ``InputError`` naming the largest valid value."""
    top = max_chord_error(smallest_radius)
    if not (math.isfinite(chord_error_mm) and 0 < chord_error_mm <= top):
        digits = 2 - math.floor(math.log10(top))                   # 3 significant digits, rounded down:
        shown = math.floor(top * 10**digits) / 10**digits           # the value shown is itself valid
        raise InputError(f"{name} = {chord_error_mm:g} mm would print the {smallest_radius:g} mm discs with fewer than "
                         f"{MIN_PRINT_SEGMENTS} facets; valid: 0 < chord error <= {shown:g} mm for this specimen "
                         f"(default {DEFAULT_CHORD_ERROR_MM:g}, a printer's resolution)")
    return float(chord_error_mm)


def segments_for(radius: float, chord_error_mm: float = DEFAULT_CHORD_ERROR_MM) -> int:
    """Segments per full circle of ``radius`` (mm) so the chord error is ≤ ``chord_error_mm``."""
    if not math.isfinite(chord_error_mm) or chord_error_mm <= 0:
        raise InputError(f"chord error = {chord_error_mm:g} mm must be a positive length (default 0.016)")
    if chord_error_mm >= radius:
        return 3  # the coarsest closed polygon; its error is below ρ anyway
    return max(3, math.ceil(math.pi / math.acos(1.0 - chord_error_mm / radius) - 1e-9))


def circle_polygon(radius: float, n: int) -> np.ndarray:
    """(n, 2) float: regular n-gon inscribed in a circle about the origin, counter-clockwise."""
    t = np.arange(n) * (2.0 * math.pi / n)
    return radius * np.column_stack([np.cos(t), np.sin(t)])


def outline_polygon(outline, centre, radius: float, n: int) -> np.ndarray:
    """(k, 2) float, mm: the exact outline ``(x, y, bulge)`` tessellated for n segments per circle.

    A full disc (two half-circle arcs) gives the regular n-gon; arcs of a trimmed
    piece are split into ⌈Δ / (2π/n)⌉ equal steps; straight edges stay as they are.
    """
    cx, cy = float(centre[0]), float(centre[1])
    if len(outline) == 2 and all(abs(b - 1.0) < 1e-12 for _, _, b in outline):
        return circle_polygon(radius, n) + (cx, cy)
    step = 2.0 * math.pi / n
    pts = []
    for x, y, bulge in outline:
        pts.append((x, y))
        if bulge == 0.0:
            continue
        delta = 4.0 * math.atan(bulge)
        m = max(1, math.ceil(delta / step - 1e-9))
        t0 = math.atan2(y - cy, x - cx)
        for j in range(1, m):
            t = t0 + delta * j / m
            pts.append((cx + radius * math.cos(t), cy + radius * math.sin(t)))
    return np.asarray(pts, float)


def polygon_area(poly: np.ndarray) -> float:
    """Signed area (shoelace) of a (k, 2) polygon; positive when counter-clockwise."""
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
