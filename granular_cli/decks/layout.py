"""Particles of a periodic unit-cell model: the m1 × m2 cell, its ghost layer, its contact pairs.

Paper, section 3: the unit cell is modelled with "additional boundary layers of particles to
impose periodic conditions".  Every particle of the m1 × m2 cell is meshed whole; each
neighbour across the cell boundary that can touch a real particle is added as a *ghost*
copy whose nodes are tied to the original's by u_β = u_α + (F̄app − 1)(X_β − X_α)
(see ``periodic_bc``).  Each contact of the infinite crystal appears exactly once: between
two real particles, or between a real particle and one ghost (the tie carries the force
back to the ghost's original), never twice.

Contact candidates come from a neighbour search along the affine path F̄app(t·ε),
t ∈ [0, 1]: a pair is kept when its affine gap comes within ``margin`` (a fraction of R)
of touching at some t — the hard particles rearrange non-affinely, hence the margin.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from itertools import product

import numpy as np

from ..errors import InputError
from ..geometry.loading import applied_gradient

__all__ = ["Particle", "ContactCandidate", "CellLayout", "unit_cell_layout", "perturbed_cell_layout",
           "DEFAULT_CONTACT_MARGIN"]

#: A pair is a contact candidate when its affine gap gets below this fraction of R within the
#: strain.  0.35 keeps the initially touching soft–hard pairs, the soft–soft pairs the
#: compression closes and, at ε = −0.2, the hard–hard pair along θ that coalesces in
#: P8' -> P7' (its affine gap is 1.9 mm = 0.32 R there; the real motion is non-affine).
DEFAULT_CONTACT_MARGIN = 0.35

_PATH_SAMPLES = 61


@dataclass(frozen=True)
class Particle:
    """One meshed disc.  ``centre`` (2,) mm; ``kind`` "L" (soft) or "S" (hard);
    ``original`` the index of the real particle a ghost copies (itself when real);
    ``shift`` the supercell translation (n1, n2) of a ghost ((0, 0) when real)."""

    index: int
    kind: str
    centre: tuple[float, float]
    radius: float
    original: int
    shift: tuple[int, int]

    @property
    def ghost(self) -> bool:
        return self.shift != (0, 0)


@dataclass(frozen=True)
class ContactCandidate:
    """A contact pair: ``slave`` and ``master`` particle indices, and the directions
    (unit (2,) vectors) from each towards the other, at mid-strain affine positions."""

    slave: int
    master: int
    slave_dir: tuple[float, float]
    master_dir: tuple[float, float]
    initial_gap: float
    min_affine_gap: float


@dataclass(frozen=True)
class CellLayout:
    """The unit-cell model's particles.  ``A1``, ``A2`` (2,) mm: supercell vectors
    (m1 a1, m2 a2); ``cells`` = (m1, m2); ``area`` = |A1 × A2| mm²."""

    cells: tuple[int, int]
    A1: tuple[float, float]
    A2: tuple[float, float]
    particles: tuple[Particle, ...]
    contacts: tuple[ContactCandidate, ...]

    @property
    def area(self) -> float:
        return abs(self.A1[0] * self.A2[1] - self.A1[1] * self.A2[0])

    @property
    def real(self) -> tuple[Particle, ...]:
        return tuple(p for p in self.particles if not p.ghost)

    @property
    def ghosts(self) -> tuple[Particle, ...]:
        return tuple(p for p in self.particles if p.ghost)


def _unit(v: np.ndarray) -> tuple[float, float]:
    v = v / np.linalg.norm(v)
    return float(v[0]), float(v[1])


def unit_cell_layout(design, cells: tuple[int, int] = (1, 1), *, strain: float | None = None,
                     margin: float = DEFAULT_CONTACT_MARGIN) -> CellLayout:
    """The particles and contact pairs of the m1 × m2 unit-cell model of ``design``.

    ``strain`` defaults to the design's target strain; the neighbour search follows
    F̄app(t·strain) for the design's θ.  Particle 0.. are the real ones, ghosts follow.
    """
    m1, m2 = cells
    if m1 < 1 or m2 < 1:
        raise InputError(f"cells = {m1}x{m2}: both counts must be at least 1")
    if not 0 <= margin < 2:
        raise InputError(f"contact margin = {margin:g} is outside [0, 2) (a fraction of R)")
    eps = design.strain if strain is None else strain
    cell = design.initial_cell
    a1, a2 = np.array(cell.a1), np.array(cell.a2)
    A1, A2 = m1 * a1, m2 * a2
    R = design.radius_mm
    real: list[tuple[str, np.ndarray, float]] = []
    for i, j in product(range(m1), range(m2)):
        for d in cell.discs:
            real.append((d.kind, np.array([d.x, d.y]) + i * a1 + j * a2, d.radius))
    path = [applied_gradient(design.theta_deg, t * eps) for t in np.linspace(0.0, 1.0, _PATH_SAMPLES)]
    F_mid = applied_gradient(design.theta_deg, 0.5 * eps)

    # every unordered pair of the infinite crystal once: (p, q, S) ~ (q, p, -S)
    found = []
    for p, q in product(range(len(real)), repeat=2):
        if q < p:
            continue
        for S in product((-1, 0, 1), repeat=2):
            if p == q and S <= (0, 0):
                continue  # itself, or the mirror image of a pair kept with +S
            D = real[q][1] + S[0] * A1 + S[1] * A2 - real[p][1]
            contact = real[p][2] + real[q][2]
            gaps = [np.linalg.norm(F @ D) - contact for F in path]
            if min(gaps) < margin * R:
                found.append((p, q, S, D, gaps[0], min(gaps)))
    if not found:
        raise InputError(f"no particle pairs come within margin {margin:g} R of touching; "
                         "the design's cell has no contacts")

    particles = [Particle(k, kind, (float(c[0]), float(c[1])), r, k, (0, 0))
                 for k, (kind, c, r) in enumerate(real)]
    ghost_of: dict[tuple[int, tuple[int, int]], int] = {}
    contacts = []
    for p, q, S, D, g0, gmin in found:
        if S == (0, 0):
            other = q
        else:
            if (q, S) not in ghost_of:
                kind, c, r = real[q]
                c = c + S[0] * A1 + S[1] * A2
                ghost_of[(q, S)] = len(particles)
                particles.append(Particle(len(particles), kind, (float(c[0]), float(c[1])), r, q, S))
            other = ghost_of[(q, S)]
        d = _unit(F_mid @ D)
        pair = [(p, d), (other, (-d[0], -d[1]))]
        # slave: the soft surface; between equals the real (or lower-index) particle
        kinds = [particles[pair[0][0]].kind, particles[pair[1][0]].kind]
        if kinds == ["S", "L"]:
            pair.reverse()
        (s, sd), (m, md) = pair
        contacts.append(ContactCandidate(s, m, sd, md, float(g0), float(gmin)))
    return CellLayout((m1, m2), (float(A1[0]), float(A1[1])), (float(A2[0]), float(A2[1])),
                      tuple(particles), tuple(contacts))


def perturbed_cell_layout(layout: CellLayout, std_mm: float, seed: int = 0) -> CellLayout:
    """``layout`` with every real particle moved rigidly by a seeded normal jitter of ``std_mm``
    per coordinate, and each ghost by its original's — the periodic cell's counterpart of a
    scene's ``perturbation_mm`` (``fabrication.perturbed_specimen`` for the specimen).  The
    ghost ties hold displacements, not positions, so they are unchanged; the contact pairs
    (an affine search with a margin of a third of R) are kept as found on the exact layout.
    ``std_mm`` 0 returns ``layout`` itself."""
    if std_mm == 0:
        return layout
    rng = np.random.default_rng(seed)
    real = [p for p in layout.particles if not p.ghost]
    jitter = {p.index: rng.standard_normal(2) * std_mm for p in real}
    moved = tuple(replace(p, centre=tuple(float(v) for v in np.asarray(p.centre) + jitter[p.original]))
                  for p in layout.particles)
    return replace(layout, particles=moved)
