"""Built-in simulator: the paper's full specimen (111 parts) in its fixture — goal < 10 s on one core.

Run:  python benchmarks/bench_fixture.py [--strain -0.2] [--rings 6] [--d-strain 0.01] [--mu 0.1] [--force-tol 1e-6]
      [--perturbation 0] [--json out.json] [--ccx ccx.json]

The specimen is ``make_specimen(make_design(), (5, 3))`` (66 hard discs, 27 soft full discs,
12 halves, 6 segments), the scene ``scene_from_specimen`` with its defaults unless told
(frictionless walls, plate to ε = plate displacement / H0).  Prints the wall time of one run
(time.perf_counter, single process), dof, Newton iterations, the share per effect, and
per increment σ_eng (plate force per mm / W0), the dimer fraction, the minimal hard–hard
gap and the interior pattern match; then whether the < 10 s goal was met.
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")       # one core

from granular_cli.documents import SceneResolution  # noqa: E402
from granular_cli.fabrication import make_specimen  # noqa: E402
from granular_cli.geometry.design import make_design  # noqa: E402
from granular_cli.materials import shipped_material  # noqa: E402
from granular_cli.sim import FIXTURE_MAX_ITERATIONS, FIXTURE_RINGS, scene_from_specimen, simulate  # noqa: E402

GOAL_S = 10.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--strain", type=float, default=-0.2)
    ap.add_argument("--rings", type=int, default=FIXTURE_RINGS)
    ap.add_argument("--d-strain", type=float, default=0.01)
    ap.add_argument("--max-iterations", type=int, default=FIXTURE_MAX_ITERATIONS)
    ap.add_argument("--force-tol", type=float, default=None, help="Newton's force tolerance, units of G0·h "
                    "(default: the scene's)")
    ap.add_argument("--penalty", type=float, default=None, help="soft contact stiffness, units of G0 per node")
    ap.add_argument("--penalty-hard", type=float, default=None, help="hard–hard contact stiffness, units of G0")
    ap.add_argument("--smoothing", type=float, default=None, help="contact onset width, units of h/penalty")
    ap.add_argument("--mu", type=float, default=0.0, help="particle and wall friction")
    ap.add_argument("--perturbation", type=float, default=None, help="seeded jitter, mm (default: the scene's 1e-3)")
    ap.add_argument("--seed", type=int, default=0, help="the jitter's seed")
    ap.add_argument("--json", default=None, help="also write the result's to_dict() here")
    ap.add_argument("--ccx", default=None, help="a CalculiX result (ccx_reference.py --specimen -o R.json): "
                    "print the RMS difference of σ_eng and the wall-time ratio")
    a = ap.parse_args()
    spec = make_specimen(make_design(), (5, 3))
    scene = scene_from_specimen(spec, shipped_material("DM60"), shipped_material("VeroWhite"), strain=a.strain,
                                d_strain=a.d_strain, mu=a.mu, mu_wall=a.mu, seed=a.seed,
                                resolution=SceneResolution(rings=a.rings, max_iterations=a.max_iterations,
                                                           **{k: v for k, v in (("force_tol", a.force_tol),
                                                                                 ("penalty", a.penalty),
                                                                                 ("penalty_hard", a.penalty_hard),
                                                                                 ("smoothing", a.smoothing))
                                                              if v is not None}))
    if a.perturbation is not None:
        scene = scene.model_copy(update={"perturbation_mm": a.perturbation})
    t = time.perf_counter()
    r = simulate(scene)
    wall = time.perf_counter() - t
    print(f"full specimen {spec.width_mm:.2f} x {spec.height_mm:.2f} mm, {len(spec.parts)} parts, "
          f"{r.n_dof} dof, rings {a.rings}, Δε {a.d_strain:g}, to ε = {a.strain:g}")
    print(f"wall time {wall:.1f} s, {int(r.iterations.sum())} Newton iterations, "
          f"{int((~r.converged).sum())} increments not converged")
    print("time shares: " + ", ".join(f"{k} {100 * v:.0f} %" for k, v in r.time_shares().items()))
    print(f"{'ε':>7} {'σ_eng MPa':>10} {'dimer':>6} {'paired':>6} {'min gap mm':>10} {'match s':>7} {'its':>4} conv")
    for k in range(len(r.strain)):
        s = r.pattern_match[k] if r.pattern_match is not None else float("nan")
        print(f"{r.strain[k]:7.3f} {r.stress_MPa[k]:10.4f} {r.order_parameter[k]:6.2f} {r.paired_fraction[k]:6.2f} "
              f"{r.min_hard_gap_mm[k]:10.4f} {s:7.2f} {int(r.iterations[k]):4d} {'yes' if r.converged[k] else 'NO'}")
    print(f"first hard–hard touch: {r.first_touch_strain()}; transformed ({r.criterion}): {r.transformed}")
    print(f"goal < {GOAL_S:g} s: {'met' if wall < GOAL_S else 'NOT met'} ({wall:.1f} s)")
    if a.ccx:
        _against_ccx(a.ccx, r, wall)
    if a.json:
        out = r.to_dict()
        out["bench_wall_s"] = wall
        with open(a.json, "w", encoding="utf-8") as f:
            json.dump(out, f, indent=1)


def _against_ccx(path: str, r, wall: float) -> None:
    """σ_eng against CalculiX's over the CalculiX increments after its holding step (before it
    the held part centres carry load), RMS difference / RMS of CalculiX's (sim.accuracy), and
    the ratio of the wall times."""
    import numpy as np

    from granular_cli.sim.accuracy import relative_rms

    with open(path, encoding="utf-8") as f:
        ref = json.load(f)
    e, s = np.asarray(ref["strain"], float), np.asarray(ref["stress_MPa"], float)
    lo = float(min(r.strain.min(), e.min()))
    keep = e <= float(ref.get("hold_strain", 0.0)) - 1e-9
    err = relative_rms(r.strain, r.stress_MPa, e[keep], s[keep], lo=lo)
    print(f"CalculiX {ref.get('mesh_mm')} mm, μ = {ref.get('mu')}: {ref['wall_s']:.0f} s, converged "
          f"{ref.get('converged')}, to ε = {e.min():.3f}; RMS difference of σ_eng over ε ∈ [{lo:g}, "
          f"{float(ref.get('hold_strain', 0.0)):g}) {100 * err:.1f} %; CalculiX / built-in wall time "
          f"{ref['wall_s'] / wall:.0f}×")
    oc, ob = np.argsort(e), np.argsort(r.strain)
    for eps in (-0.03, -0.05, -0.1, -0.15, -0.2):
        if e.min() <= eps + 1e-9 and r.strain.min() <= eps + 1e-9:
            print(f"  σ_eng at ε = {eps:g}: CalculiX {np.interp(eps, e[oc], s[oc]):.4f}, "
                  f"built-in {np.interp(eps, r.strain[ob], r.stress_MPa[ob]):.4f} MPa")


if __name__ == "__main__":
    main()
