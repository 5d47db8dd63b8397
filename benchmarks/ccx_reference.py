"""CalculiX reference run of the paper's unit cell (or its full specimen), written as JSON.

Run:  python benchmarks/ccx_reference.py --mesh 0.6 --mu 0 [--cells 1x1] [--strain -0.2] [--threads 1]
      [--hard-modulus E] [--restrain-rotation | --free-rotation] [--jitter 0.001 --seed 0] -o RESULT.json
      python benchmarks/ccx_reference.py --specimen --mesh 2.5 --mu 0.1 --strain -0.2 [--threads 1] [--jitter 0.001 --seed 0] -o RESULT.json

``--specimen``: the 111-part specimen in its fixture (``run_full_specimen(make_specimen(make_design(),
(5, 3)), mesh_mm=, strain=, mu=, mu_wall=μ)``; ``--jitter``: its full parts moved by a seeded rigid jitter first, ``fabrication.perturbed_specimen``), for ``bench_fixture.py --ccx``; the
JSON holds strain, stress_MPa, wall_s, converged, message and hold_strain (σ_eng before it is
carried partly by the held part centres).

The deck is ``granular_cli.decks.run_unit_cell(make_design(), cells=, mesh_mm=, strain=, mu=)``
(the decks' CPS4R-type plane-stress cell); the JSON holds strain, stress_MPa, mesh_mm, mu, wall_s
(time.perf_counter around the whole run: deck, mesh, solve, read-back), converged, message and
the deformed centroids with their kinds.  The figures in docs/sim.md (0.6 mm, μ = 0 and 0.1; the
2×2 cell at 1.2 mm to −0.3) were made this way.
"""

from __future__ import annotations

import argparse
import json
import math
import time

from granular_cli.decks import run_unit_cell
from granular_cli.decks.unit_cell import restrains_rotation
from granular_cli.errors import InputError
from granular_cli.fabrication import check_jitter
from granular_cli.geometry.design import make_design
from granular_cli.materials import shipped_material


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mesh", type=float, default=0.6, help="element size, mm")
    ap.add_argument("--mu", type=float, default=0.0, help="particle friction (with --specimen also the walls')")
    ap.add_argument("--cells", default="1x1")
    ap.add_argument("--strain", type=float, default=-0.2)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--specimen", action="store_true", help="the full specimen in its fixture")
    ap.add_argument("--jitter", type=float, default=0.0, help="move every (full) part rigidly by a seeded normal "
                    "jitter of this std, mm (the built-in scene's perturbation_mm is 1e-3)")
    ap.add_argument("--seed", type=int, default=0, help="the jitter's seed")
    ap.add_argument("--hard-modulus", type=float, default=None, help="unit cell: the hard discs are VeroWhite's "
                    "record with this Young's modulus, MPa (below 100x DM60's the built-in meshes them too)")
    turn = ap.add_mutually_exclusive_group()
    turn.add_argument("--restrain-rotation", action="store_true", help="unit cell with friction: hold the hard discs' "
                      "rotation by the springs the frictionless deck has (unit_cell_deck(restrain_rotation=True))")
    turn.add_argument("--free-rotation", action="store_true", help="unit cell without friction: leave out those "
                      "springs (the decks before the twelfth session)")
    ap.add_argument("--timeout", type=float, default=3600.0, help="seconds")
    ap.add_argument("-o", "--output", required=True)
    a = ap.parse_args()
    if a.hard_modulus is not None and not (math.isfinite(a.hard_modulus) and a.hard_modulus > 0):
        ap.error(f"--hard-modulus {a.hard_modulus}: valid is a finite modulus > 0 MPa")
    if a.specimen:
        if a.hard_modulus is not None or a.restrain_rotation or a.free_rotation:
            ap.error("--hard-modulus, --restrain-rotation and --free-rotation are for the unit cell")
        if a.cells != "1x1":
            ap.error("--cells is for the unit cell; the specimen is the paper's 5x3")
    try:
        check_jitter(a.jitter, "--jitter")
    except InputError as exc:
        ap.error(str(exc))
    if a.seed < 0:
        ap.error(f"--seed {a.seed}: valid is an integer ≥ 0")
    if a.specimen:
        return _specimen(a)
    cells = tuple(int(c) for c in a.cells.split("x"))
    t = time.perf_counter()
    hard = None
    if a.hard_modulus is not None:
        vero = shipped_material("VeroWhite")
        hard = vero.model_copy(update={"name": f"VeroWhite-E{a.hard_modulus:g}", "E_MPa": a.hard_modulus})
    restrain = restrains_rotation(a.mu, True if a.restrain_rotation else False if a.free_rotation else None)
    r = run_unit_cell(make_design(), cells=cells, mesh_mm=a.mesh, strain=a.strain, mu=a.mu, threads=a.threads,
                      timeout_s=a.timeout, hard=hard, restrain_rotation=restrain, jitter_mm=a.jitter, seed=a.seed)
    out = {"mesh_mm": a.mesh, "mu": a.mu, "cells": a.cells, "hard_E_MPa": a.hard_modulus,
           "jitter_mm": a.jitter, "seed": a.seed,
           "restrain_rotation": restrain, "wall_s": time.perf_counter() - t,
           "converged": r.converged, "message": r.message, "strain": r.strain.tolist(),
           "stress_MPa": r.stress_MPa.tolist(), "kinds": list(r.kinds),
           "centroid_strain": r.centroid_strain.tolist(), "centroids": r.centroids.tolist()}
    with open(a.output, "w") as f:
        json.dump(out, f)
    print(f"CalculiX {a.cells} cell, {a.mesh} mm, μ = {a.mu}, to ε = {a.strain}: {out['wall_s']:.1f} s, "
          f"converged = {r.converged} ({r.message}) -> {a.output}")


def _specimen(a) -> None:
    from granular_cli.decks import run_full_specimen
    from granular_cli.fabrication import make_specimen, perturbed_specimen

    t = time.perf_counter()
    spec = perturbed_specimen(make_specimen(make_design(), (5, 3)), a.jitter, a.seed)
    r = run_full_specimen(spec, mesh_mm=a.mesh, strain=a.strain, mu=a.mu,
                          mu_wall=a.mu, threads=a.threads, timeout_s=a.timeout)
    out = {"model": "full", "mesh_mm": a.mesh, "mu": a.mu, "jitter_mm": a.jitter, "seed": a.seed,
           "wall_s": time.perf_counter() - t,
           "converged": r.converged, "message": r.message, "strain": r.strain.tolist(),
           "stress_MPa": r.stress_MPa.tolist(), "hold_strain": r.hold_strain,
           # the parts' deformed centroids per frd increment (kinds "L" soft, "S" hard), the cavity
           # and the hard radius: enough to score the outcome (the hard discs' pairing) as the
           # built-in simulator does (bench_fixture.py --ccx)
           "centroids": r.to_dict()["centroids"], "cavity_mm": [spec.width_mm, spec.height_mm],
           "hard_radius_mm": spec.design.small_radius_mm}
    with open(a.output, "w") as f:
        json.dump(out, f)
    print(f"CalculiX full specimen, {a.mesh} mm, μ = {a.mu}, jitter {a.jitter:g} mm (seed {a.seed}), "
          f"to ε = {a.strain}: {out['wall_s']:.1f} s, "
          f"converged = {r.converged} ({r.message}) -> {a.output}")


if __name__ == "__main__":
    main()
