"""The full-size deck of a Specimen: every part in the fixture, walls, wall friction, top plate.

Paper, section 3: the printed specimen (soft and hard parts, halves and segments trimmed at the
walls) is compressed in its fixture by a displacement-controlled top plate; the side walls and
the bottom are fixed, the parts rub on them with the particle–fixture friction.  Implemented
as the CalculiX reference sheet found to work:

* CPS4R plane stress with the specimen's thickness line, each part meshed whole
  (``part_mesh``), the walls as strips with prescribed nodes (``fixture``);
* ``*CONTACT PAIR``s surface to surface only between neighbours that can touch within the
  strain and between boundary parts and the walls (``specimen_layout``), soft side slave,
  each surface the ±60° arc facing its neighbour;
* a short first step holding every part's centre node at its affine position (the unit
  cell's trick that lets initially tangent contacts close), then the plate alone to ε H;
* weak grounding springs on two nodes of every part, so a hard particle that touches
  nothing yet keeps the stiffness matrix regular (reference sheet);
* (CalculiX dialect) ``*CONTROLS, PARAMETERS=CONTACT`` with KSCALEMAX = 1, so an increment
  ccx reattempts keeps the real contact stiffness (``CCX_CONTACT_CONTROLS``).

The plate moves linearly over total time 1, so ε_eng(t) = t ε (ε_eng = u_plate / H0) and
σ_eng = RF_y(plate) / (W0 T0) (``specimen_result``).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from .cards import check_dialect, fmt, id_rows, material_card, resolve_material
from .deck import Deck, render_deck
from .fixture import wall_material_card, wall_mesh
from .layout import DEFAULT_CONTACT_MARGIN
from .mesh import check_element_budget
from .part_mesh import part_mesh
from .specimen_layout import ARC_DEG, WALLS, specimen_layout
from .unit_cell import HARD_PENALTY_FACTOR, _soft_modulus

__all__ = ["full_specimen_deck", "specimen_about", "DEFAULT_FULL_MESH_MM", "FULL_SPRING_N_PER_MM", "FULL_HOLD_STRAIN",
           "CCX_CONTACT_CONTROLS"]

#: default element size of the full model (mm): 111 parts at 1 mm are ~9000 quads
DEFAULT_FULL_MESH_MM = 1.0
#: the holding step runs to this |ε|.  Measured on the paper's specimen (2.5 mm mesh, μ = 0.1):
#: holding to 0.003 (the unit cell's value) left contacts open and ccx cut the increment back
#: until it gave up at ε ≈ −0.004 (also frictionless, at ε ≈ −0.011); holding to 0.01 closes
#: them and the release step then converges in 4–6 iterations per increment
FULL_HOLD_STRAIN = 0.01
#: ``*CONTROLS, PARAMETERS=CONTACT`` of the CalculiX dialect: DELCON, ALEA, KSCALEMAX, ITF2F,
#: all ccx 2.20's defaults but KSCALEMAX = 1 (default 100).  When a face-to-face increment
#: reaches ITF2F = 60 iterations (or diverges), ccx reattempts it with every penalty stiffness
#: divided by KSCALEMAX.  In this jammed packing that is itself a huge load step: the load-bearing
#: penetrations lose 99 % of their force and the parts fly apart.  Measured on the paper's
#: specimen (2.5 mm, μ = 0.1, one thread): with the default the hard–hard pair closing at
#: ε ≈ −0.165 put Newton into a 3-iteration contact cycle (residual 1.0–1.7 N at the hard discs'
#: nodes), the softened reattempts diverged (corrections 2–150 mm) at every size down to 8e-5 and
#: the run stopped there with "too many cutbacks" (285 s); with KSCALEMAX = 1 the reattempt keeps
#: the real stiffness, converges, and the deck reaches ε = −0.2 (51 increments, 362 s)
CCX_CONTACT_CONTROLS = ("0.001", "0.1", "1", "60")
#: grounding springs, N/mm.  Below the unit cell's 1e-3: here parts travel up to |ε| H
#: (several mm), and 4 springs on each of ~100 parts at 1e-3 would add ~1 N to the plate force
FULL_SPRING_N_PER_MM = 1e-4



def specimen_about(specimen, mesh_mm: float) -> list[str]:
    d = specimen.design
    return [
        f"design: {d.pair} (group {d.group}), chi = {d.chi:g}, R = {d.radius_mm:g} mm, "
        f"r = {d.small_radius_mm:.6g} mm, theta = {d.theta_deg:.6g} deg, target strain = {d.strain:g}",
        f"specimen: pattern {specimen.pattern}, {specimen.cells[0]}x{specimen.cells[1]} periods, cavity "
        f"{specimen.width_mm:.6g} x {specimen.height_mm:.6g} mm, T = {specimen.thickness_mm:g} mm, "
        f"{len(specimen.parts)} parts",
        f"materials: soft {specimen.soft_material}, hard {specimen.hard_material}, walls acrylic (prescribed); "
        f"model: full specimen in its fixture, mesh {mesh_mm:g} mm (paper: 0.3 mm)",
        *(f"note: {w}" for w in specimen.warnings),
    ]


def check_specimen_deck(specimen, mesh_mm: float, max_dt: float = 1.0) -> None:
    """What the specimen deck refuses (not a specimen, a mesh size outside (0, R], an increment
    outside (0, 1], an element count above the budget): ``InputError``, before any meshing."""
    if getattr(specimen, "kind", None) != "specimen":
        raise InputError(f"the full-size model needs a specimen document (from 'granular specimen'), "
                         f"not a {getattr(specimen, 'kind', type(specimen).__name__)}")
    R = max((p.radius for p in specimen.parts), default=float("nan"))
    if not (math.isfinite(mesh_mm) and mesh_mm > 0):
        raise InputError(f"mesh size = {mesh_mm} mm must be a positive number (paper: 0.3 mm)")
    if mesh_mm > R:
        raise InputError(f"mesh size = {mesh_mm:g} mm is larger than the soft radius {R:g} mm; "
                         f"valid: 0 < size <= {R:g}")
    if not (0 < max_dt <= 1):
        raise InputError(f"max increment = {max_dt:g} is outside (0, 1]")
    check_element_budget(sum(p.area_mm2 for p in specimen.parts), mesh_mm,
                         f"specimen {specimen.cells[0]}x{specimen.cells[1]}")


def full_specimen_deck(specimen, *, mesh_mm: float = DEFAULT_FULL_MESH_MM, dialect: str = "calculix",
                       strain: float | None = None, max_dt: float = 0.02, margin: float = DEFAULT_CONTACT_MARGIN,
                       arc_deg: float = ARC_DEG, contact_stiffness: float | None = None, mu: float | None = None,
                       mu_wall: float | None = None, hold: bool = True, contact: bool = True,
                       spring_n_per_mm: float = FULL_SPRING_N_PER_MM, hold_strain: float = FULL_HOLD_STRAIN,
                       soft=None, hard=None) -> Deck:
    """Render the full-size deck of ``specimen`` (a ``Specimen`` document).

    ``strain`` (default the design's) is the final ε_eng = u_plate / H0 (< 0: compression);
    ``max_dt`` the largest increment as a fraction of the loading; ``contact_stiffness`` the
    CalculiX linear penalty K, MPa/mm (default 10 E_soft / h, hard parts × ``HARD_PENALTY_FACTOR``);
    ``mu`` / ``mu_wall`` the Coulomb coefficients (default: the contact table's particle–particle
    and particle–fixture entries; the ``*FRICTION`` card is left out when μ = 0);
    ``hold`` / ``hold_strain``: the first step holding every part's centre node at its affine
    position up to |ε| = hold_strain (σ_eng in it is not the specimen's: the held nodes carry load);
    ``spring_n_per_mm`` the grounding springs' stiffness;
    ``contact=False`` drops every contact pair (only for tests that must see it fail).
    """
    dialect = check_dialect(dialect)
    check_specimen_deck(specimen, mesh_mm, max_dt)
    layout = specimen_layout(specimen, strain=strain, margin=margin, arc_deg=arc_deg)
    eps, W, H, T = layout.strain, layout.width, layout.height, float(specimen.thickness_mm)
    from ..materials import check_soft_hard, friction

    soft, hard = check_soft_hard(soft or resolve_material(specimen.soft_material),
                                 hard or resolve_material(specimen.hard_material))
    mu = friction("particle-particle") if mu is None else float(mu)
    mu_wall = friction("particle-fixture") if mu_wall is None else float(mu_wall)
    for name, v in (("friction mu", mu), ("wall friction mu", mu_wall)):
        if not (math.isfinite(v) and v >= 0):
            raise InputError(f"{name} = {v} must be a finite number >= 0")
    K = contact_stiffness if contact_stiffness is not None else 10.0 * _soft_modulus(soft) / mesh_mm
    if not (math.isfinite(K) and K > 0):
        raise InputError(f"contact stiffness = {K} MPa/mm must be positive")
    if hold and not (math.isfinite(hold_strain) and 0 < abs(hold_strain) < 0.1):
        raise InputError(f"hold strain = {hold_strain} is outside (0, 0.1)")
    if not (math.isfinite(spring_n_per_mm) and spring_n_per_mm > 0):
        raise InputError(f"grounding spring stiffness = {spring_n_per_mm} N/mm must be positive")

    # ---- mesh: parts (translated shape meshes), then the four wall strips
    meshes = [part_mesh(b.part, mesh_mm, layout.contact_angles(b.index)) for b in layout.bodies]
    coords, quads, ns, es = [], [], [0], [0]
    for b, m in zip(layout.bodies, meshes):
        coords.append(m.nodes + np.asarray(b.centre))
        quads.append(m.quads + ns[-1])
        ns.append(ns[-1] + len(m.nodes))
        es.append(es[-1] + len(m.quads))
    walls = {w.name: wall_mesh(w, W, H, mesh_mm) for w in layout.walls}
    wall_node0, wall_elem0 = {}, {}
    for name in WALLS:
        wm = walls[name]
        wall_node0[name], wall_elem0[name] = ns[-1], es[-1]
        coords.append(wm.nodes)
        quads.append(wm.quads + ns[-1])
        ns.append(ns[-1] + len(wm.nodes))
        es.append(es[-1] + len(wm.quads))
    X, Q = np.vstack(coords), np.vstack(quads)
    n_parts = len(layout.bodies)
    nodes = [f"{i + 1}, {fmt(x, 15)}, {fmt(y, 15)}" for i, (x, y) in enumerate(X)]

    rows: dict[str, list[str]] = {"E_SOFT": [], "E_HARD": [], "E_WALL": []}
    for p, b in enumerate(layout.bodies):
        name = "E_SOFT" if b.kind == "L" else "E_HARD"
        rows[name] += [f"{e + 1}, {', '.join(str(v + 1) for v in Q[e])}" for e in range(es[p], es[p + 1])]
    rows["E_WALL"] = [f"{e + 1}, {', '.join(str(v + 1) for v in Q[e])}" for e in range(es[n_parts], es[-1])]
    elsets = [{"name": n, "rows": r} for n, r in rows.items() if r]

    wall_set = {name: f"N{name}" for name in WALLS}
    nsets = [{"name": wall_set[name], "rows": id_rows(range(wall_node0[name] + 1, wall_node0[name] + len(walls[name].nodes) + 1))}
             for name in WALLS]
    hold_nodes = [ns[p] + m.hold_node for p, m in enumerate(meshes)]
    nsets.append({"name": "NHOLD", "rows": id_rows(n + 1 for n in hold_nodes)})

    # ---- contact surfaces and pairs
    surfaces, pairs = [], []

    def faces_rows(e0, faces, picked):
        return [f"{e0 + int(faces[i, 0]) + 1}, S{int(faces[i, 1])}" for i in picked]

    dropped, n_particle_pairs = 0, 0
    if contact:
        for c in layout.contacts:
            sel = [(c.slave, meshes[c.slave].arc_faces(c.slave_dir, arc_deg)),
                   (c.master, meshes[c.master].arc_faces(c.master_dir, arc_deg))]
            if any(len(f) == 0 for _, f in sel):
                dropped += 1
                continue
            k = len(pairs) + 1
            names = []
            for role, (p, picked) in zip("SM", sel):
                names.append(f"C{k}{role}")
                surfaces.append({"name": names[-1], "faces": faces_rows(es[p], meshes[p].faces, picked)})
            both_hard = layout.bodies[c.slave].kind == layout.bodies[c.master].kind == "S"
            pairs.append({"slave": names[0], "master": names[1], "interaction": "HARD_HARD" if both_hard else "PARTICLES"})
        n_particle_pairs = len(pairs)
        for wc in layout.wall_contacts:
            w, m = layout.wall(wc.wall), meshes[wc.body]
            picked = np.union1d(m.flat_faces(w.normal), m.arc_faces(w.normal, arc_deg))
            master = walls[wc.wall].faces_within(*wc.window)
            if len(picked) == 0 or len(master) == 0:
                dropped += 1
                continue
            k = len(pairs) - n_particle_pairs + 1
            surfaces.append({"name": f"W{k}S", "faces": faces_rows(es[wc.body], m.faces, picked)})
            surfaces.append({"name": f"W{k}M", "faces": faces_rows(wall_elem0[wc.wall], walls[wc.wall].faces, master)})
            kind = layout.bodies[wc.body].kind
            pairs.append({"slave": f"W{k}S", "master": f"W{k}M", "interaction": "WALL_SOFT" if kind == "L" else "WALL_HARD"})
    n_wall_pairs = len(pairs) - n_particle_pairs

    interactions = [{"name": name, "stiffness": fmt(k), "mu": fmt(m_) if m_ > 0 else "", "stick": fmt(k / 10.0)}
                    for name, k, m_ in (("PARTICLES", K, mu), ("HARD_HARD", K * HARD_PENALTY_FACTOR, mu),
                                        ("WALL_SOFT", K, mu_wall), ("WALL_HARD", K * HARD_PENALTY_FACTOR, mu_wall))
                    if any(p["interaction"] == name for p in pairs)]

    soft_name, hard_name = specimen.soft_material.upper(), specimen.hard_material.upper()
    materials = [material_card(soft, soft_name), material_card(hard, hard_name), wall_material_card()]
    mat_of = {"E_SOFT": soft_name, "E_HARD": hard_name, "E_WALL": "WALL"}
    sections = [{"elset": es_["name"], "material": mat_of[es_["name"]]} for es_ in elsets]

    # ---- grounding springs: two nodes of every part, both directions
    springs, eid = [], es[-1]
    for dof in (1, 2):
        srows = []
        for p, m in enumerate(meshes):
            for local in (m.hold_node, m.side_node):
                eid += 1
                srows.append(f"{eid}, {ns[p] + local + 1}")
        springs.append({"elset": f"E_GROUND{dof}", "dof": dof, "stiffness": fmt(spring_n_per_mm), "rows": srows})

    # ---- steps: ε(t) = t ε over total time 1
    def fixture_bc(e):
        bcs = [f"{wall_set[n]}, 1, 2, 0." for n in WALLS if n != "PLATE"]
        return bcs + [f"{wall_set['PLATE']}, 1, 1, 0.", f"{wall_set['PLATE']}, 2, 2, {fmt(e * H)}"]

    steps, periods = [], []
    e_hold = max(eps, -abs(hold_strain)) if hold else 0.0
    if hold and e_hold > eps:
        tau = e_hold / eps
        bcs = fixture_bc(e_hold)
        for n in hold_nodes:
            bcs += [f"{n + 1}, 1, 1, 0.", f"{n + 1}, 2, 2, {fmt(e_hold * X[n, 1])}"]
        steps.append({"comment": f"hold every part's centre node at its affine position to strain {e_hold:g}",
                      "period": fmt(tau), "dt0": fmt(tau), "dtmin": fmt(tau * 1e-4), "dtmax": fmt(tau),
                      "max_increments": 100, "boundary": bcs})
        periods.append(tau)
    rest = 1.0 - sum(periods)
    steps.append({"comment": f"release the parts, top plate to strain {eps:g} (u = {eps * H:.6g} mm)",
                  "period": fmt(rest), "dt0": fmt(min(max_dt, rest) / 2), "dtmin": fmt(rest * 1e-6),
                  "dtmax": fmt(min(max_dt, rest)), "max_increments": 10000, "boundary": fixture_bc(eps)})
    periods.append(rest)

    d = specimen.design
    meta = {
        "model": "full", "dialect": dialect, "thickness_mm": T, "width_mm": W, "height_mm": H, "strain": eps,
        "periods": periods, "hold_strain": e_hold if len(periods) > 1 else 0.0, "plate_set": wall_set["PLATE"], "wall_sets": wall_set, "mesh_mm": mesh_mm,
        "design": {"pair": d.pair, "chi": d.chi, "theta_deg": d.theta_deg, "strain": d.strain},
        "pattern": specimen.pattern, "cells": list(specimen.cells), "mu": mu, "mu_wall": mu_wall,
        "contact_pairs": len(pairs) - n_wall_pairs, "wall_pairs": n_wall_pairs,
        # same row layout as the unit cell's, so ``cell_result.particle_centroids`` reads it:
        # kind, cx, cy, r, part id, 0, 0, first node, last node, first element, last element (1-based)
        "particles": [[b.kind, b.centre[0], b.centre[1], b.radius, b.part_id, 0, 0, ns[p] + 1, ns[p + 1],
                       es[p] + 1, es[p + 1]] for p, b in enumerate(layout.bodies)],
    }
    context = {
        "title": f"granular full specimen of {d.pair}, chi = {d.chi:g}, {specimen.cells[0]}x{specimen.cells[1]} periods",
        "dialect": dialect, "about": specimen_about(specimen, mesh_mm), "nodes": nodes, "element_type": "CPS4R",
        "elsets": elsets, "nsets": nsets, "surfaces": surfaces, "materials": materials, "sections": sections,
        "thickness": fmt(T), "interactions": interactions, "contact_pairs": pairs, "springs": springs,
        "steps": steps, "print_sets": [wall_set[n] for n in WALLS],
        "contact_controls": ", ".join(CCX_CONTACT_CONTROLS) if dialect == "calculix" and pairs else "",
        "nlgeom": "NLGEOM" if dialect == "calculix" else "NLGEOM=YES",
    }
    stats = {"nodes": len(X), "elements": int(es[n_parts]), "wall_elements": int(es[-1] - es[n_parts]),
             "parts": n_parts, "contact_pairs": len(pairs) - n_wall_pairs, "wall_pairs": n_wall_pairs,
             "dropped_pairs": dropped}
    return Deck(render_deck("full_specimen.inp.j2", context, meta), dialect, meta, stats)
