"""The fabrication, verification and simulation stages of ``granular make``.

Each stage calls the library function that owns the work (fabrication, decks, sim)
and writes its files into the staging folder; the summary lines feed the report.
"""

from __future__ import annotations

import json

__all__ = ["stage_specimen", "stage_print", "stage_fixture", "stage_decks", "stage_simulation"]


def stage_specimen(ctx):
    from ..fabrication import make_specimen, to_png, to_svg

    o, d = ctx.options, ctx.objects["design"]
    if o.width_mm is not None:
        spec = make_specimen(d, size_mm=(o.width_mm, o.height_mm))
    else:
        spec = make_specimen(d, o.cells or (5, 3))
    ctx.objects["specimen"] = spec
    _check_decks(d, spec, o.mesh_mm)
    ctx.write_text("specimen.json", spec.to_json() + "\n")
    ctx.write_bytes("preview/specimen.svg", to_svg(spec))
    ctx.write_bytes("preview/specimen.png", to_png(spec))
    parts = [{"material": b.material, "kind": b.kind, "shape": b.shape, "count": b.count,
              "height_mm": b.height_mm if b.shape != "full" else None, "radius_mm": b.radius_mm}
             for b in spec.bill_of_materials]
    ctx.summary["parts"] = parts
    ctx.summary["fixture"] = {"width_mm": spec.width_mm, "height_mm": spec.height_mm, "cells": list(spec.cells)}
    rows = ["| material | kind | shape | count | radius (mm) | height (mm) |", "|---|---|---|---|---|---|"]
    rows += [f"| {p['material']} | {p['kind']} | {p['shape']} | {p['count']} | {p['radius_mm']:.3f} | "
             + (f"{p['height_mm']:.2f}" if p["height_mm"] else "—") + " |" for p in parts]
    ctx.summary["specimen"] = {"title": "Specimen and parts to print", "images": ["preview/specimen.png"], "lines": [
        f"- fixture cavity **{spec.width_mm:.3f} × {spec.height_mm:.3f} mm** ({spec.cells[0]} × {spec.cells[1]} "
        f"rectangular periods), thickness T = {spec.thickness_mm:g} mm; the compressive direction θ is vertical",
        f"- {len(spec.parts)} parts; pieces thinner than {spec.min_piece_mm:g} mm are not printed "
        f"({len(spec.dropped)} dropped); hard particles are never trimmed",
        *[f"- warning: {w}" for w in spec.warnings], "", *rows]}
    return [("specimen.json", "specimen document: every part with outline (granular specimen)"),
            ("preview/specimen.svg", "specimen preview (hard and soft coloured, trimmed parts visible)"),
            ("preview/specimen.png", "specimen preview (PNG)")]


def stage_print(ctx):
    from ..fabrication import print_set
    from ..fabrication.stl import default_chord_error

    spec = ctx.objects["specimen"]
    ps = print_set(spec, default_chord_error(spec))
    out = []
    for rel, data in ps.files():
        ctx.write_bytes(f"stl/{rel}", bytes(data))
        out.append((f"stl/{rel}", "STL: " + ("assembled specimen (viewing)" if "assembled" in rel
                                             else "build plate" if "plate_" in rel else "one part shape")))
    summ = ps.summary()
    ctx.write_text("stl/print_set.json", json.dumps(summ, indent=2) + "\n")
    out.append(("stl/print_set.json", "print set: shapes, counts, plates, tessellation"))
    segs = ", ".join(f"{m}: {n} segments per circle" for m, n in summ["segments_per_circle"].items())
    ctx.summary["print"] = {"title": "Print settings", "lines": [
        f"- tessellation chord error ≤ {summ['chord_error_mm'] * 1000:.0f} µm ({segs})",
        f"- tray {summ['tray_mm'][0]:g} × {summ['tray_mm'][1]:g} mm, spacing {summ['spacing_mm']:g} mm: "
        f"{len(summ['plates'])} build plate(s): " + ", ".join(f"`{p['file']}` ({p['parts']} parts)" for p in summ["plates"]),
        "- one STL per material and distinct shape (print it as many times as the parts list says), "
        "plus `stl/specimen_assembled.stl` for viewing"]}
    ctx.summary["assembly"] = {"title": "Assembly notes", "lines": [
        "- coat every particle with mineral oil and line the fixture with PTFE tape: the paper's FE used "
        f"Coulomb friction μ = {ctx.objects.get('mu', 0.1):g} particle–particle and particle–fixture",
        "- place halves against the top and bottom walls and circular segments against the side walls, flat "
        "face on the wall; the positioning jig layers of `fixture.dxf` show every outline and id",
        "- particles touch each other and the walls but are uncompressed; load at 0.02 mm/s (paper §2) to "
        f"ε = {ctx.objects['design'].strain:g} (this package's target strain; the paper's: −0.2)"]}
    return out


def stage_fixture(ctx):
    from ..fabrication import dxf_text

    ctx.write_text("fixture.dxf", dxf_text(ctx.objects["specimen"]))
    return [("fixture.dxf", "DXF fixture: cavity, plate, bolt holes, particle outlines by layer, title block")]


def _check_decks(design, spec, mesh_mm: float) -> None:
    """The decks' own checks of ``--mesh`` (a size the particles hold, an element count within
    the budget), as soon as the specimen exists: a mesh size the decks would refuse is refused
    before the print sets, the fixture drawing and the rest are built for nothing."""
    from ..decks.full_specimen import check_specimen_deck
    from ..decks.unit_cell import check_cell_budget

    check_cell_budget(design, (1, 1), mesh_mm)
    check_specimen_deck(spec, mesh_mm)


def stage_decks(ctx):
    from ..decks import full_specimen_deck, unit_cell_deck
    from ..decks.geo import specimen_geo, unit_cell_geo

    o, d = ctx.options, ctx.objects["design"]
    soft, hard = ctx.objects["soft"], ctx.objects["hard"]
    out = []
    for dialect, rel in (("abaqus", "decks/unit_cell_abaqus.inp"), ("calculix", "decks/unit_cell_ccx.inp")):
        deck = unit_cell_deck(d, cells=(1, 1), mesh_mm=o.mesh_mm, dialect=dialect, soft=soft, hard=hard)
        ctx.write_text(rel, deck.text)
        out.append((rel, f"{dialect} unit-cell deck (periodic, ghost boundary layer, mesh {o.mesh_mm:g} mm)"))
    ctx.write_text("decks/unit_cell.geo", unit_cell_geo(d, cells=(1, 1), mesh_mm=o.mesh_mm))
    out.append(("decks/unit_cell.geo", "gmsh geometry script of the unit cell (open in gmsh's GUI)"))
    spec = ctx.objects["specimen"]
    for dialect, rel in (("abaqus", "decks/full_specimen_abaqus.inp"), ("calculix", "decks/full_specimen_ccx.inp")):
        deck = full_specimen_deck(spec, mesh_mm=o.mesh_mm, dialect=dialect, soft=soft, hard=hard)
        ctx.write_text(rel, deck.text)
        out.append((rel, f"{dialect} full-size deck: specimen in its fixture, walls, top plate, wall friction"))
    ctx.write_text("decks/full_specimen.geo", specimen_geo(spec, mesh_mm=o.mesh_mm))
    out.append(("decks/full_specimen.geo", "gmsh geometry script of the full-size specimen and fixture"))
    ctx.summary["decks"] = {"title": "FE verification decks", "lines": [
        "- `decks/unit_cell_abaqus.inp`: `abaqus job=unit_cell_abaqus` (ABAQUS/Standard, CPS4R, NLGEOM)",
        "- `decks/unit_cell_ccx.inp`: `OMP_NUM_THREADS=2 ccx -i unit_cell_ccx` or `granular verify decks/unit_cell_ccx.inp`",
        "- `decks/unit_cell.geo`: `gmsh decks/unit_cell.geo` to inspect or re-mesh",
        "- `decks/full_specimen_abaqus.inp`, `decks/full_specimen_ccx.inp`, `decks/full_specimen.geo`: the "
        "specimen in its fixture (fixed side and bottom walls, displacement-controlled top plate, wall friction); "
        "σ_eng = plate force / (W0 T0) (paper §2)",
        f"- mesh size {o.mesh_mm:g} mm (the paper converged at 0.3 mm: `granular make --mesh 0.3`); measured on the "
        "paper's cell (docs/decks.md), σ_eng at 1.0–1.2 mm is 15–20 % below the Richardson estimate, at 0.3 mm 4–5 %",
        ]}
    return out


def stage_simulation(ctx):
    import numpy as np

    from ..sim import scene_from_design, simulate

    d = ctx.objects["design"]
    scene = scene_from_design(d, ctx.objects["soft"], ctx.objects["hard"], cells=(1, 1), strain=d.strain)
    r = simulate(scene)
    res = r.to_dict()
    ctx.write_text("simulation/result.json", json.dumps(res, indent=2) + "\n")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.0, 3.8))
    ax.plot(-r.strain, -r.stress_MPa, "o-", ms=3, label="built-in simulator (unit cell, frictionless)")
    touch = r.first_touch_strain()
    if touch is not None:
        ax.axvline(-touch, color="0.5", ls="--", lw=0.8, label=f"first hard–hard contact, ε = {touch:.2f}")
    ax.set_xlabel("compressive engineering strain −ε")
    ax.set_ylabel("−σ_eng (MPa)")
    ax.set_title(f"{d.pair}, χ = {d.chi:g}, θ = {d.theta_deg:.1f}°")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    from ..figures import figure_bytes

    ctx.write_bytes("simulation/stress_strain.png", figure_bytes(fig, "png", dpi=130, tight=False))
    from ..sim.snapshots import snapshot

    ctx.write_bytes("simulation/pattern_start.png", snapshot(r, 0, "png", images=1))
    ctx.write_bytes("simulation/pattern_final.png", snapshot(r, len(r.frames) - 1, "png", images=1))
    k = int(np.argmin(r.strain))
    ctx.summary["simulation"] = {"title": "Quick simulation (built-in, unit cell)",
        "images": ["simulation/stress_strain.png", "simulation/pattern_start.png", "simulation/pattern_final.png"],
        "lines": [
            f"- effects: {', '.join(r.effects)}; {len(r.strain)} increments in {r.wall_time_s:.2f} s "
            f"({int(np.sum(~r.converged))} not converged"
            + ("; the time includes compiling the simulator's kernels, once: later runs are faster)" if r.compiled
               else ")"),
            f"- σ_eng at ε = {r.strain[k]:.4g}: {r.stress_MPa[k]:.4f} MPa; first hard–hard contact at ε = "
            + (f"{touch:.3f}" if touch is not None else "none"),
            f"- predicted pattern at ε = {r.strain[k]:.4g}: "
            + (f"transformed into {d.final}" if r.transformed else f"not transformed into {d.final}")
            + (f" (pattern match s = {r.pattern_match[k]:.2f}; " if r.pattern_match is not None else " (")
            + f"dimer fraction {r.order_parameter[k]:.2f})",
            "- accuracy (measured on the paper's design, docs/sim.md): σ_eng within 7.8 % RMS of a CalculiX unit cell "
            "(0.6 mm mesh, frictionless) over ε ∈ [0, −0.2], the stiffness jump at the same strain (−0.16); "
            "the simulator is frictionless (the paper's FE used μ = 0.1); for other designs run "
            "`granular bench accuracy design.json`",
            f"- transformation criterion: {r.criterion}"]}
    return [("simulation/result.json", "built-in simulation: σ_eng(ε), P̄(ε), order parameter"),
            ("simulation/stress_strain.png", "simulated stress–strain curve"),
            ("simulation/pattern_start.png", "unit cell with its periodic images at ε = 0"),
            ("simulation/pattern_final.png", "predicted pattern at the largest strain")]
