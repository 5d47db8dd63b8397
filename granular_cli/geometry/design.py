"""From a pair and χ to a Design document (paper §4.2): θ, F̄, stretches, F̄app(ε)."""

from __future__ import annotations

import math

import numpy as np

from ..documents import CellDoc, Design, DiscDoc
from ..errors import DesignError
from .cell import Cell
from .loading import applied_gradient, rearrangement
from .pairs import get_pair

__all__ = ["make_design", "cell_doc", "theta_of"]

PAPER = {"pair": "P8'->P7'", "chi": 0.4, "radius_mm": 6.0, "thickness_mm": 6.5, "strain": -0.20}


def cell_doc(cell: Cell, pattern: str, branch: str, scale: float) -> CellDoc:
    """The cell scaled to mm (``scale`` = R in mm)."""
    c = cell.scaled(scale)
    return CellDoc(
        pattern=pattern, branch=branch,
        a1=tuple(map(float, c.a1)), a2=tuple(map(float, c.a2)),
        discs=tuple(DiscDoc(kind=k, x=float(p[0]), y=float(p[1]), radius=float(r))
                    for k, p, r in zip(c.kinds, c.centres, c.radii)),
        contacts=tuple(tuple(x) for x in c.contacts), density=c.density,
    )


def theta_of(pair_name: str, chi: float):
    """(pair, initial cell, final cell, rearrangement) at χ."""
    pair = get_pair(pair_name)
    ci, cf = pair.initial.cell(chi), pair.final.cell(chi)
    return pair, ci, cf, rearrangement(ci.lattice, cf.lattice, *cell_multiples(ci, cf))


def cell_multiples(initial, final) -> tuple[int, int]:
    """(initial, final) supercell indices that give both cells the same particles: (1, 1) within the
    1:2 group, (2, 1) for P4' → P1', (1, 2) for P1' → P4'."""
    a, b = initial.n_large, final.n_large
    if b % a == 0:
        return b // a, 1
    if a % b == 0:
        return 1, a // b
    raise DesignError(f"cells of {a} and {b} large discs have no common supercell this tool builds")


def _tuple2(a) -> tuple:
    return tuple(tuple(float(x) for x in row) for row in np.asarray(a))


def make_design(pair: str = PAPER["pair"], chi: float = PAPER["chi"], *,
                radius_mm: float = PAPER["radius_mm"], thickness_mm: float = PAPER["thickness_mm"],
                strain: float = PAPER["strain"], soft: str = "DM60", hard: str = "VeroWhite") -> Design:
    """Resolve the pair, χ, θ and F̄app(ε) into a Design.  Defaults: the paper's specimen.
    R and T must lie in MIN_SIZE_MM–MAX_SIZE_MM (0.1–1000 mm), as the Design document asks."""
    from ..documents import MAX_SIZE_MM, MIN_SIZE_MM, MIN_STRAIN

    for name, value in (("R", radius_mm), ("T", thickness_mm)):
        if not math.isfinite(value) or value <= 0:
            raise DesignError(f"{name} = {value:g} mm must be a positive length "
                              f"(valid: {MIN_SIZE_MM:g}–{MAX_SIZE_MM:g} mm)")
        if not MIN_SIZE_MM <= value <= MAX_SIZE_MM:
            raise DesignError(f"{name} = {value:g} mm is outside {MIN_SIZE_MM:g}–{MAX_SIZE_MM:g} mm "
                              "(the paper's specimen: R = 6 mm, T = 6.5 mm)")

    if not math.isfinite(strain) or not MIN_STRAIN <= strain < 0:         # what the decks and scenes take
        raise DesignError(f"strain ε = {strain:g} must be compressive, in [{MIN_STRAIN:g}, 0) (paper: -0.2)")
    p = get_pair(pair)
    chi = p.initial.check_chi(chi)
    p.final.check_chi(chi)
    _, ci, cf, r = theta_of(pair, chi)
    warnings = []
    if r.theta_deg is None:
        raise DesignError(f"χ = {chi:g}: {p.name} has Ū = identity (the two lattices coincide); "
                          "θ is undefined — choose χ strictly inside the density window "
                          f"{', '.join(f'({a:.4g}, {b:.4g})' for a, b in p.density_window)}")
    if r.ill_conditioned:
        warnings.append(f"θ is ill-conditioned at χ = {chi:g} (stretches {r.stretches[0]:.6f}, "
                        f"{r.stretches[1]:.6f} nearly equal)")
    if not p.feasible(chi):
        warnings.append(f"χ = {chi:g} is outside the density window of {p.name}: "
                        "the final pattern is not denser than the initial one")
    if p.paper_window and not p.paper_window[0] <= chi <= p.paper_window[1]:
        warnings.append(f"χ = {chi:g} is outside the paper's FE window {p.paper_window[0]}–{p.paper_window[1]}")
    return Design(
        pair=p.name, initial=p.initial.name, final=p.final.name, group=p.initial.ratio, chi=chi,
        radius_mm=radius_mm, small_radius_mm=chi * radius_mm, thickness_mm=thickness_mm, strain=strain,
        theta_deg=r.theta_deg, stretches=tuple(map(float, r.stretches)), det_F=r.det_F,
        rotation_deg=r.rotation_deg, F_bar=_tuple2(r.F), correspondence=tuple(tuple(int(x) for x in row) for row in r.M),
        F_app=_tuple2(applied_gradient(r.theta_deg, strain)),
        density_initial=ci.density, density_final=cf.density,
        density_window=p.density_window, paper_window=p.paper_window,
        initial_cell=cell_doc(ci, p.initial.name, p.initial.branch(chi).name, radius_mm),
        final_cell=cell_doc(cf, p.final.name, p.final.branch(chi).name, radius_mm),
        soft_material=soft, hard_material=hard, warnings=tuple(warnings),
    )
