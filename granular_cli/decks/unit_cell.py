"""The unit-cell deck of a Design: m1 × m2 primitive cells, ghost layer, periodic BCs, contact.

Paper, section 3 (Fig. 1C), implemented as the CalculiX reference sheet found to work:
whole particles plus ghost copies tied by ``*EQUATION`` through two virtual nodes; contact
pairs only between neighbours that can touch within the strain, each surface the arc of
±``arc_deg`` facing its neighbour, surface to surface; a short first step holding every
particle's centre node at its affine position so initially tangent particles close their
contacts, then a step that releases them and runs F̄app(ε) to the target strain.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..geometry.loading import applied_gradient
from .cards import check_dialect, fmt, id_rows, material_card, resolve_material
from .deck import Deck, render_deck
from .layout import DEFAULT_CONTACT_MARGIN, perturbed_cell_layout, unit_cell_layout
from .mesh import DEFAULT_MESH_MM, check_element_budget, mesh_particles
from .periodic_bc import equation_terms, ghost_ties, set_name

__all__ = ["unit_cell_deck", "restrains_rotation", "HOLD_STRAIN", "GHOST_SCALE", "ARC_DEG", "ROTATION_SPRING"]

#: first, holding step: ε of the affine hold (reference sheet: ≈ −0.003 closes the contacts)
HOLD_STRAIN = 0.003
#: ghost moduli as a fraction of the real ones (1e-3 works; 1e-6 stalls ccx)
GHOST_SCALE = 1e-3
#: contact arcs: ± this angle about the direction to the neighbour (90° hangs ccx)
ARC_DEG = 60.0
#: hard–hard contacts get a stiffer penalty (× this): with the soft pairs' K two VeroWhite
#: particles overlap by ~0.3 mm at ε = −0.3 in the paper's cell
HARD_PENALTY_FACTOR = 40.0
#: weak grounding springs, N/mm (reference sheet: 1e-3 helps, costs nothing)
SPRING_N_PER_MM = 1e-3
#: frictionless decks: a spring (× E_hard T, N/mm) ties the y displacements of each real hard
#: disc's two x-extreme boundary nodes together.  Without friction a disc's rotation is a
#: zero-energy mode (the built-in model has no turn dof then); CalculiX's meshed discs drift in
#: it — measured: ±55° with a 100 MPa disc, the ±60° contact arcs turning out of their contacts
#: and the run stalling at ε ≈ −0.08 (docs/sim.md, "Deformable hard discs").  0.01 let a 25 MPa
#: disc turn by ~20° with a wrong σ_eng that ccx reported as converged; 0.03 held it; 0.1 and 1
#: give the same σ_eng to 0.07 %: 1 keeps the margin wide.
ROTATION_SPRING = 1.0


def restrains_rotation(mu: float, restrain_rotation: bool | None = None) -> bool:
    """Whether the unit-cell deck holds its hard discs' rotation: as asked, else when μ = 0."""
    return restrain_rotation if restrain_rotation is not None else mu == 0



def _soft_modulus(material) -> float:
    """Initial Young's modulus (MPa) of a material, for the contact penalty."""
    if material.model == "linear-elastic":
        return material.E_MPa
    G, K = material.G0_MPa, material.K0_MPa
    return 9 * K * G / (3 * K + G)


def check_cell_budget(design, cells: tuple[int, int], mesh_mm: float) -> float:
    """``check_element_budget`` for the unit cell of ``cells`` (its real particles, ghosts aside),
    after the size check every disc's mesh makes (``mesh.mesh_disc``: no coarser than the disc), so
    that a size the smallest disc refuses is refused before any meshing, naming the tighter bound."""
    r_min = min(d.radius for d in design.initial_cell.discs)
    if math.isfinite(mesh_mm) and mesh_mm > r_min:
        raise InputError(f"mesh size = {mesh_mm:g} mm is larger than the smallest particle radius {r_min:g} mm "
                         f"(the hard discs); valid: 0 < size <= {r_min:g}")
    area = cells[0] * cells[1] * sum(math.pi * d.radius ** 2 for d in design.initial_cell.discs)
    return check_element_budget(area, mesh_mm, f"unit cell {cells[0]}x{cells[1]}")


def design_about(design, cells, mesh_mm) -> list[str]:
    return [
        f"design: {design.pair} (group {design.group}), chi = {design.chi:g}, R = {design.radius_mm:g} mm, "
        f"r = {design.small_radius_mm:.6g} mm, T = {design.thickness_mm:g} mm",
        f"loading: theta = {design.theta_deg:.6g} deg, target strain = {design.strain:g}; "
        f"materials: soft {design.soft_material}, hard {design.hard_material}",
        f"model: unit cell {cells[0]}x{cells[1]} primitive cells + ghost layer, mesh {mesh_mm:g} mm (paper: 0.3 mm)",
    ]


def unit_cell_deck(design, *, cells: tuple[int, int] = (1, 1), mesh_mm: float = DEFAULT_MESH_MM,
                   dialect: str = "calculix", strain: float | None = None, max_dt: float = 0.02,
                   margin: float = DEFAULT_CONTACT_MARGIN, arc_deg: float = ARC_DEG,
                   contact_stiffness: float | None = None, mu: float | None = None,
                   hold: bool = True, contact: bool = True, soft=None, hard=None,
                   restrain_rotation: bool | None = None, jitter_mm: float = 0.0, seed: int = 0) -> Deck:
    """Render the unit-cell deck of ``design``.

    ``strain`` (default the design's) is the final ε along θ, F̄app = I + ε n⊗n;
    ``max_dt`` the largest increment as a fraction of the loading (one output per increment);
    ``contact_stiffness`` the CalculiX linear penalty K in MPa/mm (default 10 E_soft / h; hard–hard
    pairs get ``HARD_PENALTY_FACTOR`` × K);
    ``mu`` the Coulomb coefficient (default: the particle–particle entry of the contact table);
    ``contact=False`` drops every contact pair (only for tests that must see it fail);
    ``restrain_rotation`` (default: when ``mu`` is 0) adds ``ROTATION_SPRING`` springs that
    hold the real hard discs' rotation, a zero-energy mode without friction;
    ``jitter_mm`` > 0 moves every particle rigidly by a seeded (``seed``) normal jitter of that
    standard deviation (``layout.perturbed_cell_layout``; 0 … ``fabrication.MAX_JITTER_MM``), as
    the built-in scene's bodies are moved by ``perturbation_mm``.
    """
    dialect = check_dialect(dialect)
    check_cell_budget(design, cells, mesh_mm)
    eps = design.strain if strain is None else float(strain)
    if not (-0.6 <= eps < 0):
        raise InputError(f"strain = {eps:g} is outside [-0.6, 0) (compression along theta)")
    if not (0 < max_dt <= 1):
        raise InputError(f"max increment = {max_dt:g} is outside (0, 1]")
    if not (10 <= arc_deg <= 80):
        raise InputError(f"contact arc = ±{arc_deg:g} deg is outside [10, 80] (90 hangs ccx)")
    from ..fabrication import check_jitter

    layout = perturbed_cell_layout(unit_cell_layout(design, cells, strain=eps, margin=margin),
                                   check_jitter(jitter_mm, "jitter_mm"), seed)
    mesh = mesh_particles(layout.particles, mesh_mm)
    from ..materials import check_soft_hard

    soft, hard = check_soft_hard(soft or resolve_material(design.soft_material),
                                 hard or resolve_material(design.hard_material))
    if mu is None:
        from ..materials import friction

        mu = friction("particle-particle")
    if not (math.isfinite(mu) and mu >= 0):
        raise InputError(f"friction mu = {mu} must be a finite number >= 0")
    K = contact_stiffness if contact_stiffness is not None else 10.0 * _soft_modulus(soft) / mesh_mm
    if not (math.isfinite(K) and K > 0):
        raise InputError(f"contact stiffness = {K} MPa/mm must be positive")

    n_nodes, n_elem = len(mesh.nodes), len(mesh.quads)
    V1, V2 = n_nodes + 1, n_nodes + 2
    A1, A2 = np.array(layout.A1), np.array(layout.A2)
    nodes = [f"{i + 1}, {fmt(x, 15)}, {fmt(y, 15)}" for i, (x, y) in enumerate(mesh.nodes)]
    nodes += [f"{V1}, {fmt(A1[0])}, {fmt(A1[1])}", f"{V2}, {fmt(A2[0])}, {fmt(A2[1])}"]

    groups = {("L", False): "E_SOFT", ("S", False): "E_HARD", ("L", True): "E_GHOST_SOFT", ("S", True): "E_GHOST_HARD"}
    rows: dict[str, list[str]] = {name: [] for name in groups.values()}
    for p in layout.particles:
        name = groups[(p.kind, p.ghost)]
        for e in mesh.particle_elements(p.index):
            q = mesh.quads[e] + 1
            rows[name].append(f"{e + 1}, {q[0]}, {q[1]}, {q[2]}, {q[3]}")
    elsets = [{"name": n, "rows": r} for n, r in rows.items() if r]

    ties = ghost_ties(layout, mesh)
    dep: dict[tuple[int, int], list[int]] = {}
    for t in ties:
        dep.setdefault(t.shift, []).append(t.beta + 1)
    dep_sets = {set_name(s): list(s) for s in sorted(dep)}
    nsets = [{"name": "NVIRTUAL", "rows": [f"{V1}, {V2}"]}]
    nsets += [{"name": set_name(s), "rows": id_rows(ids)} for s, ids in sorted(dep.items())]
    equations = []
    for t in ties:
        for dof in (1, 2):
            terms = equation_terms(t, dof, (V1, V2))
            equations.append({"count": len(terms), "terms": ", ".join(f"{n}, {d}, {fmt(c)}" for n, d, c in terms)})

    surfaces, pairs = [], []
    if contact:
        for k, c in enumerate(layout.contacts):
            names = []
            for role, p, d in (("S", c.slave, c.slave_dir), ("M", c.master, c.master_dir)):
                faces = mesh.arc_faces(p, d, arc_deg)
                name = f"C{k + 1}{role}"
                surfaces.append({"name": name, "faces": [f"{e + 1}, S{f}" for e, f in faces]})
                names.append(name)
            both_hard = layout.particles[c.slave].kind == layout.particles[c.master].kind == "S"
            pairs.append({"slave": names[0], "master": names[1], "interaction": "HARD_HARD" if both_hard else "PARTICLES"})

    soft_name, hard_name = design.soft_material.upper(), design.hard_material.upper()
    materials = [material_card(soft, soft_name), material_card(hard, hard_name),
                 material_card(soft, "GHOST_" + soft_name, scale=1e-3),
                 material_card(hard, "GHOST_" + hard_name, scale=1e-3)]
    mat_of = {"E_SOFT": soft_name, "E_HARD": hard_name, "E_GHOST_SOFT": "GHOST_" + soft_name,
              "E_GHOST_HARD": "GHOST_" + hard_name}
    sections = [{"elset": es["name"], "material": mat_of[es["name"]]} for es in elsets]

    # grounding springs on two nodes of every real particle (translation and rotation)
    springs, eid = [], n_elem
    for dof in (1, 2):
        srows = []
        for p in layout.real:
            d = mesh.discs[p.index]
            for local in (d.centre_node, d.side_node):
                eid += 1
                srows.append(f"{eid}, {mesh.node_start[p.index] + local + 1}")
        springs.append({"elset": f"E_GROUND{dof}", "type": "SPRING1", "dof": dof, "stiffness": fmt(SPRING_N_PER_MM),
                        "rows": srows, "about": f"weak grounding springs ({fmt(SPRING_N_PER_MM)} N/mm): particles "
                        "that touch nothing yet stay determinate"})
    if restrains_rotation(mu, restrain_rotation):
        k_rot = ROTATION_SPRING * _soft_modulus(hard) * design.thickness_mm
        srows = []
        for p in layout.real:
            if p.kind != "S":
                continue
            d, start = mesh.discs[p.index], mesh.node_start[p.index] + 1
            eid += 1
            srows.append(f"{eid}, {start + int(np.argmax(d.nodes[:, 0]))}, {start + int(np.argmin(d.nodes[:, 0]))}")
        springs.append({"elset": "E_TURN", "type": "SPRING2", "dof": "2, 2", "stiffness": fmt(k_rot), "rows": srows,
                        "about": f"rotation springs ({fmt(k_rot)} N/mm): the y displacements of each hard disc's "
                        "x-extreme nodes tied, so its frictionless rotation mode does not drift"})

    def gradient(e):
        return applied_gradient(design.theta_deg, e) - np.eye(2)

    def virtual_bc(e):
        G = gradient(e)
        return [f"{v}, {dof}, {dof}, {fmt(val)}" for v, A in ((V1, A1), (V2, A2))
                for dof, val in zip((1, 2), G @ A)]

    def affine_bc(node, e):
        u = gradient(e) @ mesh.nodes[node]
        return [f"{node + 1}, {dof}, {dof}, {fmt(u[dof - 1])}" for dof in (1, 2)]

    centres = [int(mesh.node_start[p.index] + mesh.discs[p.index].centre_node) for p in layout.real]
    steps, periods = [], []
    e_hold = max(eps, -HOLD_STRAIN) if hold else 0.0
    if hold and e_hold > eps:
        tau = e_hold / eps
        bcs = virtual_bc(e_hold) + [b for n in centres for b in affine_bc(n, e_hold)]
        steps.append({"comment": f"hold every particle centre at its affine position to strain {e_hold:g}",
                      "period": fmt(tau), "dt0": fmt(tau), "dtmin": fmt(tau * 1e-4), "dtmax": fmt(tau),
                      "max_increments": 100, "boundary": bcs})
        periods.append(tau)
    rest = 1.0 - sum(periods)
    steps.append({"comment": f"release the particles, F_app to strain {eps:g} along theta = {design.theta_deg:.6g} deg",
                  "period": fmt(rest), "dt0": fmt(min(max_dt, rest) / 2), "dtmin": fmt(rest * 1e-6),
                  "dtmax": fmt(min(max_dt, rest)), "max_increments": 10000,
                  "boundary": virtual_bc(eps) + affine_bc(centres[0], eps)})
    periods.append(rest)

    meta = {
        "model": "unit-cell", "dialect": dialect, "thickness_mm": design.thickness_mm,
        "A1": list(layout.A1), "A2": list(layout.A2), "theta_deg": design.theta_deg, "strain": eps,
        "periods": periods, "dep_sets": dep_sets, "virtual": [V1, V2], "cells": list(cells),
        "mesh_mm": mesh_mm, "small_radius_mm": design.small_radius_mm, "radius_mm": design.radius_mm,
        "particles": [[p.kind, p.centre[0], p.centre[1], p.radius, p.original, p.shift[0], p.shift[1],
                       int(mesh.node_start[p.index]) + 1, int(mesh.node_start[p.index + 1]),
                       int(mesh.elem_start[p.index]) + 1, int(mesh.elem_start[p.index + 1])]
                      for p in layout.particles],
        "contact_pairs": len(pairs),
    }
    context = {
        "title": f"granular unit cell {cells[0]}x{cells[1]} of {design.pair}, chi = {design.chi:g}",
        "dialect": dialect, "about": design_about(design, cells, mesh_mm) + (
            [f"perturbed: every particle moved rigidly by a normal jitter of {jitter_mm:g} mm (seed {seed})"]
            if jitter_mm else []), "nodes": nodes,
        "element_type": "CPS4R", "elsets": elsets, "nsets": nsets, "surfaces": surfaces,
        "materials": materials, "sections": sections, "thickness": fmt(design.thickness_mm),
        "interactions": [{"name": name, "stiffness": fmt(k), "mu": fmt(mu) if mu > 0 else "", "stick": fmt(k / 10.0)}
                         for name, k in (("PARTICLES", K), ("HARD_HARD", K * HARD_PENALTY_FACTOR))
                         if any(p["interaction"] == name for p in pairs)],
        "contact_pairs": pairs, "virtual": [V1, V2], "equations": equations, "springs": springs,
        "steps": steps, "print_sets": list(dep_sets), "nlgeom": "NLGEOM" if dialect == "calculix" else "NLGEOM=YES",
    }
    stats = {"nodes": n_nodes, "elements": n_elem, "particles": len(layout.real), "ghosts": len(layout.ghosts),
             "contact_pairs": len(pairs), "equations": len(equations)}
    return Deck(render_deck("periodic_cell.inp.j2", context, meta), dialect, meta, stats)
