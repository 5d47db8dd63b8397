"""Bodies, walls and contact pairs of the full-size specimen model (paper, section 3).

The specimen (``documents.Specimen``) sits in the fixture cavity [0, W] × [0, H]; y is the
loading direction.  The left, right and bottom walls are fixed; the top plate moves down by
|ε| H.  Contact candidates come from a neighbour search along the affine path of the
confined compression, F(t) = diag(1, 1 + t ε), t ∈ [0, 1], about the fixed bottom wall
(the same idea as the unit cell's ``layout``): a particle pair is kept when its affine gap
comes within ``margin`` R of touching, and a particle–wall pair when the disc's affine
distance to the wall does.  Each contact surface is the arc of ±``arc_deg`` facing the
neighbour (a wider arc can hang ccx, CalculiX reference sheet); a trimmed piece also offers
its straight cut edge to the wall that cut it.  A pair whose piece has no arc facing its
neighbour (the direction points into the cut) is dropped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..errors import InputError
from ..geometry.neighbours import close_pairs
from .layout import DEFAULT_CONTACT_MARGIN, ContactCandidate

__all__ = ["Body", "Wall", "WallContact", "SpecimenLayout", "specimen_layout", "WALLS", "ARC_DEG"]

#: contact arcs: ± this angle about the direction to the neighbour (90° hangs ccx)
ARC_DEG = 60.0

_PATH_SAMPLES = 61

#: a pair whose initial gap (or overlap) is within this (mm) touches at the start: the meshes
#: put a node at its contact point.  The exact layouts are tangent to ~1e-12 mm, and the paper's
#: specimen has no other gap below 0.5 mm; a perturbed layout (``fabrication.perturbed_specimen``,
#: ≤ 0.005 mm per coordinate) moves a tangent pair's gap with std ≤ 0.007 mm — below 1e-6 none of
#: its 198 contacts got a node and its polygons started up to two sagittas apart (tenth session).
#: A node at a near contact that is not one costs nothing.
TOUCH_MM = 0.05


@dataclass(frozen=True)
class Body:
    """One part in the model: ``index`` 0-based, ``part_id`` the specimen's id, ``kind``
    "L" (soft) or "S" (hard), ``shape`` full/half/segment/polygon, disc ``centre`` (2,) and
    ``radius`` (mm), and the part itself (its exact outline)."""

    index: int
    part_id: int
    kind: str
    shape: str
    centre: tuple[float, float]
    radius: float
    part: object


@dataclass(frozen=True)
class Wall:
    """A side of the cavity: ``name``, ``axis`` (0: the wall is x = ``value``, 1: y = ``value``,
    in the undeformed fixture), ``normal`` the unit vector out of the cavity, ``moving``
    (the top plate)."""

    name: str
    axis: int
    value: float
    normal: tuple[float, float]
    moving: bool


@dataclass(frozen=True)
class WallContact:
    """A particle–wall pair: ``body`` (slave) against ``wall`` (master, the faces of the wall
    within ``window`` = (lo, hi) mm along it); gaps of the disc to the wall, mm."""

    body: int
    wall: str
    window: tuple[float, float]
    initial_gap: float
    min_affine_gap: float


@dataclass(frozen=True)
class SpecimenLayout:
    """The full-size model: cavity ``width`` × ``height`` mm, ``bodies``, particle pairs
    ``contacts`` (slave, master body indices, directions at mid-strain) and ``wall_contacts``."""

    width: float
    height: float
    strain: float
    bodies: tuple[Body, ...]
    walls: tuple[Wall, ...]
    contacts: tuple[ContactCandidate, ...]
    wall_contacts: tuple[WallContact, ...]

    def wall(self, name: str) -> Wall:
        return next(w for w in self.walls if w.name == name)

    def contact_angles(self, body: int, tol_mm: float = TOUCH_MM) -> tuple[float, ...]:
        """Polar angles (rad) about ``body``'s centre of its initial contact points: the
        directions to the neighbours and walls it touches (gap within ``tol_mm``), the
        particle pairs first, in the order of ``contacts``, then the walls."""
        c = np.asarray(self.bodies[body].centre)
        pairs, walls = self._by_body.get(body, ((), ()))
        out = []
        for k in pairs:
            if abs(k.initial_gap) <= tol_mm:
                other = k.master if body == k.slave else k.slave
                d = np.asarray(self.bodies[other].centre) - c
                out.append(math.atan2(d[1], d[0]))
        for w in walls:
            if abs(w.initial_gap) <= tol_mm:
                n = self.wall(w.wall).normal
                out.append(math.atan2(n[1], n[0]))
        return tuple(out)

    @cached_property
    def _by_body(self) -> dict[int, tuple[list, list]]:
        """{body: (its particle pairs, its wall pairs)}, each in the layout's order: one pass
        instead of a scan of every pair per body (a 20×20 specimen's 2400 bodies took 10 s)."""
        out: dict[int, tuple[list, list]] = {}
        for k in self.contacts:
            for b in (k.slave, k.master):
                out.setdefault(b, ([], []))[0].append(k)
        for w in self.wall_contacts:
            out.setdefault(w.body, ([], []))[1].append(w)
        return out


def _walls(width: float, height: float) -> tuple[Wall, ...]:
    return (Wall("BOTTOM", 1, 0.0, (0.0, -1.0), False), Wall("LEFT", 0, 0.0, (-1.0, 0.0), False),
            Wall("RIGHT", 0, width, (1.0, 0.0), False), Wall("PLATE", 1, height, (0.0, 1.0), True))


#: the wall names, bottom first, the moving top plate last
WALLS = tuple(w.name for w in _walls(1.0, 1.0))


def arc_spans(part) -> list[tuple[float, float]]:
    """(start angle, included angle) rad of each arc of a part's outline about its centre."""
    cx, cy = part.centre
    return [(math.atan2(y - cy, x - cx), 4.0 * math.atan(b)) for x, y, b in part.outline if b != 0.0]


def faces_direction(part, direction, arc_deg: float) -> bool:
    """Whether the part's arcs reach within ±arc_deg of ``direction``."""
    phi = math.atan2(direction[1], direction[0])
    half = math.radians(arc_deg)
    for t0, delta in arc_spans(part):
        # distance from phi to the arc [t0, t0 + delta] on the circle
        s = (phi - t0) % (2 * math.pi)
        if s <= delta:
            return True
        if min(s - delta, 2 * math.pi - s) <= half:
            return True
    return False


def _has_flat_on(part, wall: Wall, tol: float = 1e-6) -> bool:
    pts = part.outline
    for (x, y, b), (x2, y2, _) in zip(pts, pts[1:] + pts[:1]):
        if b == 0.0 and abs((x, y)[wall.axis] - wall.value) < tol and abs((x2, y2)[wall.axis] - wall.value) < tol:
            return True
    return False


def _pairs_within(C: np.ndarray, reach: float) -> tuple[np.ndarray, np.ndarray]:
    """(p, q) with p < q of the centres ``C`` (n, 2) closer than ``reach``, sorted by p then q.

    F(t) = diag(1, s) with 1 + ε ≤ s ≤ 1 shortens no vector by more than the factor
    s_min = 1 + ε, so a pair whose affine gap |F(t) D| − (r_p + r_q) comes within m R of
    touching has |D| < (r_p + r_q + m R) / s_min ≤ (2 r_max + m R) / s_min: no pair the
    path sampling keeps is left out (a test holds the result equal to all pairs')."""
    zero = np.zeros(len(C))
    p, q, _ = close_pairs(C, zero, C, zero, reach)
    keep = p < q
    return p[keep], q[keep]


def specimen_layout(specimen, *, strain: float | None = None, margin: float = DEFAULT_CONTACT_MARGIN,
                    arc_deg: float = ARC_DEG) -> SpecimenLayout:
    """The bodies and contact pairs of ``specimen`` (a ``Specimen`` document) compressed to
    ``strain`` (default: its design's target strain) between the fixed walls and the plate."""
    eps = specimen.design.strain if strain is None else float(strain)
    if not (-0.6 <= eps < 0):
        raise InputError(f"strain = {eps:g} is outside [-0.6, 0) (compression by the top plate)")
    if not 0 <= margin < 2:
        raise InputError(f"contact margin = {margin:g} is outside [0, 2) (a fraction of R)")
    if not (10 <= arc_deg <= 80):
        raise InputError(f"contact arc = ±{arc_deg:g} deg is outside [10, 80] (90 hangs ccx)")
    if not specimen.parts:
        raise InputError("the specimen has no parts to model")
    W, H = float(specimen.width_mm), float(specimen.height_mm)
    bodies = tuple(Body(i, p.id, "L" if p.kind == "soft" else "S", p.shape, (float(p.centre[0]), float(p.centre[1])),
                        float(p.radius), p) for i, p in enumerate(specimen.parts))
    R = max(b.radius for b in bodies)
    C = np.array([b.centre for b in bodies])
    r = np.array([b.radius for b in bodies])
    stretch = 1.0 + np.linspace(0.0, 1.0, _PATH_SAMPLES) * eps  # (s,) the y stretch along the path

    # particle pairs: |F(t) D| − (r_p + r_q) over the path, every unordered pair once (p < q,
    # in the order of np.triu_indices), among the pairs a k-d tree finds within reach
    p_idx, q_idx = _pairs_within(C, (2.0 * float(r.max()) + margin * R) / float(stretch.min()))
    D = C[q_idx] - C[p_idx]
    gaps = np.hypot(D[:, None, 0], D[:, None, 1] * stretch[None, :]) - (r[p_idx] + r[q_idx])[:, None]
    keep = np.flatnonzero(gaps.min(1) < margin * R)
    mid = 1.0 + 0.5 * eps
    contacts = []
    for k in keep:
        p, q = int(p_idx[k]), int(q_idx[k])
        d = np.array([D[k, 0], D[k, 1] * mid])
        d /= np.linalg.norm(d)
        pair = [(p, (float(d[0]), float(d[1]))), (q, (float(-d[0]), float(-d[1])))]
        if not all(faces_direction(bodies[i].part, v, arc_deg) for i, v in pair):
            continue  # a piece whose cut faces the neighbour: nothing of it can touch
        if [bodies[p].kind, bodies[q].kind] == ["S", "L"]:
            pair.reverse()  # the soft surface is the slave
        (s, sd), (m, md) = pair
        contacts.append(ContactCandidate(s, m, sd, md, float(gaps[k, 0]), float(gaps[k].min())))

    walls = _walls(W, H)
    wall_contacts = []
    for b in bodies:
        cx, cy = b.centre
        y_path = cy * stretch
        for w in walls:
            if w.name == "BOTTOM":
                g = y_path - b.radius
            elif w.name == "PLATE":
                g = H * stretch - y_path - b.radius
            elif w.name == "LEFT":
                g = np.full_like(stretch, cx - b.radius)
            else:
                g = np.full_like(stretch, W - cx - b.radius)
            if g.min() >= margin * R:
                continue
            if not (_has_flat_on(b.part, w) or faces_direction(b.part, w.normal, arc_deg)):
                continue
            if w.axis == 1:  # along x
                lo, hi = cx - b.radius - R, cx + b.radius + R
            else:  # along y, over the path
                lo, hi = y_path.min() - b.radius - R, cy + b.radius + R
            wall_contacts.append(WallContact(b.index, w.name, (float(lo), float(hi)), float(g[0]), float(g.min())))
    return SpecimenLayout(W, H, eps, bodies, walls, tuple(contacts), tuple(wall_contacts))
