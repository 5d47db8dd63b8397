"""Is a specimen jammed in its fixture?  First-order rigidity of its rigid, frictionless parts.

Take every part as rigid and every contact as frictionless and one-sided.  A motion of the
parts (a velocity u and, for a trimmed piece, a spin ω — a disc's spin moves no contact) is
admissible when no touching pair approaches, (u_j − u_i)·n_ij ≥ 0, no part enters a wall,
and the parts under the top plate leave it room as it descends at unit speed.  The specimen
is **jammed** when no admissible motion exists: then the plate cannot move without deforming
a part, and the specimen carries load from the first increment.  Otherwise it is a
mechanism, and a quasi-static specimen shortens at no load until new contacts form.  A
linear programme (``scipy.optimize.linprog``, HiGHS) decides it; by Farkas' lemma an
infeasible programme has a self-stress of compressive contact forces that pushes back on the
plate.  Circles are convex, so for them the first-order answer is the answer: a motion
that keeps a contact's gap at first order opens it at second.

Why it matters: a jammed packing can still be fragile — it may need nearly every contact
it has (``fragility``).  Then any scatter that opens a few contacts (printing tolerances, a
simulator's contact geometry) turns it into a mechanism, and the small-strain response
depends on it (docs/sim-history.md, "Eleventh session").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog

from ..documents import Specimen

__all__ = ["Jamming", "rigid_jamming", "jamming_of", "admits_motion", "fragility", "TOUCH_TOL_MM"]

#: two parts (or a part and a wall) touch when their gap is below this (mm): the specimen's
#: layout puts touching parts exactly tangent, to rounding
TOUCH_TOL_MM = 1e-6


@dataclass(frozen=True)
class Jamming:
    """The specimen's contacts and whether they jam it.

    ``rows`` (m, n_dof + 1): the rate of every contact's gap, ∂ġ/∂(u, ω, plate speed);
    ``kinds`` (m,): "part" (part–part) or a wall's name ("bottom", "left", "right", "plate");
    ``n_dof``: 2 per part + 1 per trimmed piece (a disc's spin moves none of its contacts)."""

    jammed: bool
    rows: np.ndarray
    kinds: tuple[str, ...]
    n_parts: int
    n_dof: int

    @property
    def n_part_contacts(self) -> int:
        return sum(k == "part" for k in self.kinds)

    @property
    def n_wall_contacts(self) -> int:
        return len(self.kinds) - self.n_part_contacts

    def critical(self) -> list[int]:
        """Contacts (row indices) whose loss alone makes the specimen a mechanism."""
        return [k for k in range(len(self.rows)) if admits_motion(np.delete(self.rows, k, axis=0))]


def admits_motion(rows: np.ndarray) -> bool:
    """Is there a motion z (last entry the plate speed, fixed at 1) with rows @ z ≥ 0?"""
    n = rows.shape[1]
    bounds = [(None, None)] * (n - 1) + [(1.0, 1.0)]     # free speeds; a zero objective is never unbounded
    for method in ("highs", "highs-ipm"):
        # HiGHS' simplex can end "unknown" (status 4) on a nearly degenerate infeasible set — the
        # paper's rows with 16 random ones added (seed 660, tests/fabrication/test_jamming.py) —
        # where its interior-point solver decides it
        res = linprog(np.zeros(n), A_ub=-rows, b_ub=np.zeros(len(rows)), bounds=bounds, method=method)
        if res.status in (0, 2):
            return res.status == 0
    raise RuntimeError(f"jamming LP ended with status {res.status}: {res.message}")


def rigid_jamming(specimen: Specimen, tol_mm: float = TOUCH_TOL_MM) -> Jamming:
    """The contacts of ``specimen``'s printed parts (dropped ones left out) and whether they jam it."""
    parts = [p for p in specimen.parts if not p.dropped]
    return jamming_of([p.centre for p in parts], [p.radius for p in parts],
                      [None if p.shape == "full" else p.outline for p in parts],
                      specimen.width_mm, specimen.height_mm, tol_mm)


def jamming_of(centres, radii, outlines, width: float, height: float, tol_mm: float = TOUCH_TOL_MM) -> Jamming:
    """``rigid_jamming`` of parts given as disc centres (n, 2) and radii (n,) in the cavity
    [0, width] × [0, height] (mm), the top side the plate; ``outlines[k]`` is None for a full
    disc, else a trimmed piece's outline vertices (x, y, bulge) — its straight cuts lie on
    the walls, and it touches other parts with its arc only.  A piece touches a wall at its
    outline's vertices (its cuts' corners) and where its arc is tangent to the wall."""
    W, H = float(width), float(height)
    C = np.asarray(centres, dtype=float).reshape(-1, 2)
    R = np.asarray(radii, dtype=float)
    n = len(C)
    pieces = [k for k in range(n) if outlines[k] is not None]
    spin = {k: 2 * n + s for s, k in enumerate(pieces)}
    n_dof = 2 * n + len(pieces)
    rows, kinds = [], []

    def on_rim(k: int, x: np.ndarray) -> bool:          # a trimmed piece touches only with its arc (corners included)
        return outlines[k] is None or (-tol_mm <= x[0] <= W + tol_mm and -tol_mm <= x[1] <= H + tol_mm)

    d = C[None, :, :] - C[:, None, :]
    dist = np.linalg.norm(d, axis=-1)
    i_idx, j_idx = np.nonzero(np.triu(dist - R[:, None] - R[None, :] < tol_mm, 1))
    for i, j in zip(i_idx, j_idx):
        nrm = d[i, j] / dist[i, j]
        x = C[i] + R[i] * nrm
        if not (on_rim(i, x) and on_rim(j, x)):
            continue
        row = np.zeros(n_dof + 1)
        row[2 * j:2 * j + 2], row[2 * i:2 * i + 2] = nrm, -nrm
        rows.append(row)
        kinds.append("part")
    walls = (("left", 0, 0.0, 1.0), ("right", 0, W, -1.0), ("bottom", 1, 0.0, 1.0), ("plate", 1, H, -1.0))
    for k in range(n):
        for name, axis, value, inward in walls:
            nin = inward * np.eye(2)[axis]
            # one-sided, as between parts: a part pressed into the wall touches it too
            if outlines[k] is None:
                touching = [C[k] - R[k] * nin] if inward * (C[k, axis] - value) - R[k] < tol_mm else []
            else:                                          # its cuts' corners, and its arc where tangent
                touching = [np.array(v[:2], dtype=float) for v in outlines[k] if inward * (v[axis] - value) < tol_mm]
                tangent = C[k] - R[k] * nin
                if (abs(inward * (C[k, axis] - value) - R[k]) < tol_mm and on_rim(k, tangent)
                        and all(np.linalg.norm(tangent - x) > tol_mm for x in touching)):
                    touching.append(tangent)
            for x in touching:
                row = np.zeros(n_dof + 1)
                row[2 * k:2 * k + 2] = nin
                if k in spin:                              # the spin moves a cut's corner: ω × (x − c)
                    lever = x - C[k]
                    row[spin[k]] = nin @ np.array([-lever[1], lever[0]])
                if name == "plate":
                    row[-1] = -1.0                         # the plate descends at unit speed
                rows.append(row)
                kinds.append(name)
    A = np.array(rows).reshape(-1, n_dof + 1)
    return Jamming(jammed=not admits_motion(A), rows=A, kinds=tuple(kinds), n_parts=n, n_dof=n_dof)


def fragility(jamming: Jamming, lost: int, draws: int = 40, seed: int = 0) -> float:
    """Share of ``draws`` seeded random choices of ``lost`` part–part contacts whose loss makes
    the specimen a mechanism (1 for a specimen that is not jammed to begin with)."""
    if not jamming.jammed:
        return 1.0
    part = np.flatnonzero(np.array(jamming.kinds) == "part")
    if not 0 <= lost <= len(part):
        raise ValueError(f"lost = {lost}: valid 0 … {len(part)} (the part–part contacts)")
    rng = np.random.default_rng(seed)
    hits = sum(admits_motion(np.delete(jamming.rows, rng.choice(part, lost, replace=False), axis=0))
               for _ in range(draws))
    return hits / draws if draws else math.nan
