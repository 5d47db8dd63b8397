"""Where the full specimen's Newton iterations go: per increment, how far the solve has to move
the specimen and in what steps it gets there.

Run:  python benchmarks/iterations.py [--strain -0.2] [--rings 4] [--d-strain 0.02] [--mu 0.1] [--seed 0]

A diagnostic, not a timing (the ≥ 100× goal on the specimen needs about half today's iterations,
docs/sim.md).  It wraps ``minimiser.init``, ``minimiser.step`` and ``minimiser.Factor.solve``
and keeps every iterate of every solve.  Per increment it prints:

- its: Newton iterations;
- full: the share of steps the line search accepted at α ≥ 1;
- fact/it: LDLᵀ factorisations per iteration (more than one when the damping μ had to rise
  for the step to stay within ``System.max_step``);
- net max / mean: the largest and the mean distance (mm) a point moves from Newton's start
  (the predictor) to the converged state — the non-affine rearrangement of that increment;
- path/net: the summed length of the iterates' steps over the straight distance, for the
  whole dof vector (1 for a solve that goes straight there);
- cos: the median cosine between successive steps (near 1: the solve keeps going the same way
  in short steps);
- step: the median longest point move of a step, in units of ``max_step``;
- near: the first iteration from which no point is further than 0.05 mm from the solution.
"""

from __future__ import annotations

import argparse
import sys

from granular_cli import one_blas_thread

one_blas_thread()

import numpy as np  # noqa: E402

from granular_cli.documents import SceneResolution  # noqa: E402
from granular_cli.fabrication import make_specimen  # noqa: E402
from granular_cli.geometry.design import make_design  # noqa: E402
from granular_cli.materials import shipped_material  # noqa: E402
from granular_cli.sim import (FIXTURE_D_STRAIN, FIXTURE_MAX_ITERATIONS, FIXTURE_RINGS, minimiser,  # noqa: E402
                              scene_from_specimen, simulate)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--strain", type=float, default=-0.2)
    ap.add_argument("--rings", type=int, default=FIXTURE_RINGS)
    ap.add_argument("--d-strain", type=float, default=FIXTURE_D_STRAIN)
    ap.add_argument("--mu", type=float, default=0.1, help="particle and wall friction")
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    for bad, text in ((not (np.isfinite(a.strain) and -0.5 <= a.strain < 0), f"--strain {a.strain}: must be in [-0.5, 0)"),
                      (a.rings < 2, f"--rings {a.rings}: must be at least 2"),
                      (not 0 < a.d_strain <= 0.1, f"--d-strain {a.d_strain}: must be in (0, 0.1]"),
                      (not (np.isfinite(a.mu) and a.mu >= 0), f"--mu {a.mu}: must be a finite friction coefficient ≥ 0")):
        if bad:
            print(f"iterations.py: {text}", file=sys.stderr)
            raise SystemExit(2)

    solves = []                       # per solve: {"x": iterates, "alpha": [...], "factor": count, "limit": mm}
    init, step, solve = minimiser.init, minimiser.step, minimiser.Factor.solve

    def watched_init(x, *args, **kwargs):
        state = init(x, *args, **kwargs)
        solves.append({"x": [state.x.copy()], "full": [], "factor": 0, "limit": np.inf})
        return state

    def watched_step(state, energy_fn, max_step=np.inf):
        new = step(state, energy_fn, max_step)
        rec = solves[-1]
        rec["limit"] = max_step
        if not new.failed:
            rec["x"].append(new.x.copy())
            rec["full"].append(new.full)
        return new

    def watched_solve(self, A, b):
        solves[-1]["factor"] += 1
        return solve(self, A, b)

    minimiser.init, minimiser.step, minimiser.Factor.solve = watched_init, watched_step, watched_solve
    try:
        spec = make_specimen(make_design(), (5, 3))
        scene = scene_from_specimen(spec, shipped_material("DM60"), shipped_material("VeroWhite"), strain=a.strain,
                                    d_strain=a.d_strain, mu=a.mu, mu_wall=a.mu, seed=a.seed,
                                    resolution=SceneResolution(rings=a.rings, max_iterations=FIXTURE_MAX_ITERATIONS))
        r = simulate(scene)
    finally:
        minimiser.init, minimiser.step, minimiser.Factor.solve = init, step, solve

    print(f"full specimen, {a.rings} rings, μ = {a.mu:g}, Δε {a.d_strain:g}, seed {a.seed}, to ε = {a.strain:g}: "
          f"{int(r.iterations.sum())} iterations in {len(solves)} solves")
    print(f"{'solve':>5} {'its':>4} {'full':>5} {'fact/it':>7} {'net max':>8} {'mean':>6} {'path/net':>8} "
          f"{'cos':>5} {'step':>5} {'near':>5}")
    totals = {"its": 0, "full": 0, "factor": 0}
    for k, rec in enumerate(solves):
        X = np.array(rec["x"])
        its = len(X) - 1
        if its == 0:
            continue
        steps = np.diff(X, axis=0)
        net = (X[-1] - X[0]).reshape(-1, 2)
        net_pt = np.hypot(net[:, 0], net[:, 1])
        lengths = np.linalg.norm(steps, axis=1)
        path_net = lengths.sum() / max(float(np.linalg.norm(X[-1] - X[0])), 1e-300)
        cos = [float(steps[i] @ steps[i + 1]) / max(lengths[i] * lengths[i + 1], 1e-300) for i in range(its - 1)]
        longest = np.hypot(steps[:, 0::2], steps[:, 1::2]).max(axis=1) / rec["limit"]
        off = X - X[-1]
        far = np.hypot(off[:, 0::2], off[:, 1::2]).max(axis=1)
        near = int(np.argmax(far < 0.05))
        full = float(np.mean(rec["full"]))
        print(f"{k:5d} {its:4d} {full:5.2f} {rec['factor'] / its:7.2f} {net_pt.max():8.3f} {net_pt.mean():6.3f} "
              f"{path_net:8.2f} {np.median(cos) if cos else float('nan'):5.2f} {np.median(longest):5.2f} {near:5d}")
        totals["its"] += its
        totals["full"] += int(np.sum(rec["full"]))
        totals["factor"] += rec["factor"]
    n = max(totals["its"], 1)
    print(f"all: {totals['its']} iterations, {totals['full'] / n:.2f} of the steps full, "
          f"{totals['factor'] / n:.2f} factorisations per iteration")


if __name__ == "__main__":
    main()
