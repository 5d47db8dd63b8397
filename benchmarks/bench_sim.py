"""Built-in simulator: time of the paper's unit cell to ε = −0.3, and accuracy vs time.

Run:  python benchmarks/bench_sim.py [--ccx RESULT.json ...] [--cells 1x1] [--mu 0.1] [--perturbation 0] [--no-levels]

CalculiX references: ``python benchmarks/ccx_reference.py --mesh 0.6 --mu 0 -o RESULT.json``.

1. The paper's scene (P8'->P7', χ = 0.4, θ = 30°, periodic primitive cell, default
   resolution) to ε = −0.3: wall time (best of 3, time.perf_counter), Newton
   iterations, first hard–hard touch, σ_eng(−0.3).
2. Levels of resolution (mesh rings, strain increment) to ε = −0.2: wall time and the
   RMS error of σ_eng over ε ∈ [0, −0.2] relative to the RMS of the reference, the
   reference being the finest built-in level, and every CalculiX result given with
   --ccx (a JSON with "strain", "stress_MPa", "mesh_mm", "wall_s" — the decks'
   ``run_unit_cell`` result; see docs/sim.md for how the figures there were made).
"""

from __future__ import annotations

import argparse
import json
import time

from granular_cli import one_blas_thread

one_blas_thread()                                   # one core; before numpy loads its BLAS

import numpy as np  # noqa: E402

from granular_cli.decks.cell_result import stress_at  # noqa: E402
from granular_cli.documents import SceneResolution  # noqa: E402
from granular_cli.geometry.design import make_design  # noqa: E402
from granular_cli.materials import shipped_material  # noqa: E402
from granular_cli.sim import scene_from_design, simulate  # noqa: E402
from granular_cli.sim.scene import default_d_strain  # noqa: E402

SOFT, HARD = shipped_material("DM60"), shipped_material("VeroWhite")


def _scene(cells, strain, rings=8, d_strain=None, mu=0.0, perturbation=None):
    """The paper's scene; ``d_strain`` None: the scene's default (``default_d_strain``)."""
    sc = scene_from_design(make_design(), SOFT, HARD, cells=cells, strain=strain, d_strain=d_strain, mu=mu,
                           resolution=SceneResolution(rings=rings))
    return sc if perturbation is None else sc.model_copy(update={"perturbation_mm": perturbation})


def _best_of(scene, n=3):
    """(best wall time, its Result, median wall time) of n runs."""
    best, times = None, []
    for _ in range(n):
        t = time.perf_counter()
        r = simulate(scene)
        dt = time.perf_counter() - t
        times.append(dt)
        best = (dt, r) if best is None or dt < best[0] else best
    return best[0], best[1], float(np.median(times))


def _at(strain, stress, e):
    """σ_eng at ε = e along a run (strain decreasing), NaN outside it."""
    return stress_at(np.asarray(strain), np.asarray(stress), e)


def _rms(strain, stress, ref_strain, ref_stress, lo=-0.2):
    e = np.concatenate([[0.0], strain])
    s = np.concatenate([[0.0], stress])
    sel = (ref_strain >= lo - 1e-9) & (ref_strain < 0)
    ours = np.interp(ref_strain[sel], e[::-1], s[::-1])
    return float(np.sqrt(np.mean((ours - ref_stress[sel]) ** 2)) / np.sqrt(np.mean(ref_stress[sel] ** 2)))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--ccx", nargs="*", default=[], help="CalculiX unit-cell results (JSON)")
    ap.add_argument("--cells", default="1x1")
    ap.add_argument("--mu", type=float, default=0.0, help="particle friction (compare with CalculiX runs of the same μ)")
    ap.add_argument("--perturbation", type=float, default=None, help="seeded jitter, mm (default: the scene's 1e-3)")
    ap.add_argument("--no-levels", action="store_true", help="only the timed run to -0.3 (e.g. for a 2x2 cell)")
    args = ap.parse_args()
    cells = tuple(int(c) for c in args.cells.split("x"))

    dt, r, med = _best_of(_scene(cells, -0.3, mu=args.mu, perturbation=args.perturbation), n=5)
    print(f"paper unit cell {args.cells} to ε = -0.3: {dt:.3f} s best, {med:.3f} s median of 5, {r.n_dof} dof, "
          f"{int(r.iterations.sum())} Newton iterations in {len(r.strain)} increments, "
          f"first hard-hard touch ε = {r.first_touch_strain()}, σ_eng(-0.3) = {r.stress_MPa[-1]:.4f} MPa, "
          f"transformed = {r.transformed}, all converged = {bool(r.converged.all())}")
    print("  time shares: " + ", ".join(f"{k} {100 * v:.0f} %" for k, v in r.time_shares().items()))
    marks = (-0.01, -0.05, -0.1, -0.15, -0.2, -0.3)
    print("  σ_eng MPa at ε " + ", ".join(f"{e:g}: {_at(r.strain, r.stress_MPa, e):.4f}" for e in marks))
    if args.no_levels:
        return

    default = (8, default_d_strain(cells, args.mu))            # the scene's defaults: 8 rings, its Δε
    levels = [(4, 0.02), (6, 0.02), (6, 0.01), (8, 0.02), (8, 0.01), (8, 0.005), (12, 0.01), (16, 0.005)]
    runs = {}
    for rings, de in levels:
        t, res, _ = _best_of(_scene(cells, -0.2, rings, de, mu=args.mu), n=1 if (rings, de) != default else 3)
        runs[(rings, de)] = (t, res)
    fine = runs[levels[-1]][1]
    refs = [("built-in finest (rings 16, Δε 0.005)", fine.strain, fine.stress_MPa)]
    default_time = runs[default][0]
    for path in args.ccx:
        c = json.load(open(path))
        refs.append((f"CalculiX mesh {c['mesh_mm']} mm ({c['wall_s']:.0f} s)",
                     np.array(c["strain"]), np.array(c["stress_MPa"])))
        print(f"ratio to CalculiX {c['mesh_mm']} mm (same scene to ε = -0.2): {c['wall_s']:.1f} s / "
              f"{default_time:.3f} s (default level: 8 rings, Δε {default[1]:g}; best of 3) = "
              f"{c['wall_s'] / default_time:.0f}x")
        ce, cs = np.array(c["strain"]), np.array(c["stress_MPa"])
        print("  its σ_eng MPa at ε " + ", ".join(f"{e:g}: {_at(ce, cs, e):.4f}" for e in marks[:-1]))
    print("\naccuracy vs time, ε to -0.2 (RMS error of σ_eng over [0, -0.2] / RMS of the reference)")
    head = f"{'rings':>5} {'Δε':>6} {'dof':>6} {'time s':>7} " + " ".join(f"{name[:30]:>31}" for name, _, _ in refs)
    print(head)
    for (rings, de), (t, res) in runs.items():
        errs = " ".join(f"{100 * _rms(res.strain, res.stress_MPa, e, s):30.1f}%" for _, e, s in refs)
        print(f"{rings:5d} {de:6.3f} {res.n_dof:6d} {t:7.3f} {errs}")


if __name__ == "__main__":
    main()
