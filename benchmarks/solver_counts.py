"""What the full specimen's Newton solves do, counted: the figures behind docs/sim.md's "where the
time goes" (sixteenth session).

Run:  python benchmarks/solver_counts.py [bench_fixture.py options, e.g. --seed 0 --rings 5 --d-strain 0.01]

Runs ``bench_fixture.py`` (to ε = −0.2, μ = 0.1 unless told) with counters wrapped around the
solver's own functions, and prints: Newton iterations; factorisations (``minimiser.Factor.solve``;
those beyond one per iteration refactor a more damped matrix); symbolic analyses of a new
Hessian pattern (``ldl.BlockLDL.analyse``) and L's fill in blocks (median, max); the iterations
that start without the Hessian of their point (the line search accepted it from an evaluation
without one, so ``step`` evaluates it again); and the evaluations by order.  Counting only: the
run's iterates are those of ``bench_fixture.py`` itself.
"""

from __future__ import annotations

import collections
import runpy
import sys
from pathlib import Path

from granular_cli import one_blas_thread

one_blas_thread()

import numpy as np  # noqa: E402

from granular_cli.sim import ldl, minimiser, system  # noqa: E402


def main() -> None:
    n = collections.Counter()
    fills = []

    analyse, solve, step, energy = ldl.BlockLDL.analyse, minimiser.Factor.solve, minimiser.step, system.System.energy

    def counted_analyse(self, indptr, indices, reorder=False):
        analyse(self, indptr, indices, reorder)
        fills.append(self.fill)

    def counted_solve(self, A, b):
        n["factorisations"] += 1
        return solve(self, A, b)

    def counted_step(state, energy_fn, max_step=np.inf):
        n["iterations"] += 1
        n["iterations without their point's Hessian"] += state.hess is None
        return step(state, energy_fn, max_step)

    def counted_energy(self, xflat, order=2):
        n[f"evaluations of order {order}"] += 1
        return energy(self, xflat, order)

    ldl.BlockLDL.analyse, minimiser.Factor.solve = counted_analyse, counted_solve
    minimiser.step, system.System.energy = counted_step, counted_energy
    sys.argv = ["bench_fixture.py", "--strain", "-0.2", "--mu", "0.1", *sys.argv[1:]]
    runpy.run_path(str(Path(__file__).with_name("bench_fixture.py")), run_name="__main__")
    print("\nsolver counts:")
    for k in ("iterations", "factorisations", "iterations without their point's Hessian",
              "evaluations of order 1", "evaluations of order 2"):
        print(f"  {k}: {n[k]}")
    f = np.array(fills) if fills else np.zeros(1)
    print(f"  symbolic analyses: {len(fills)}; L's fill, blocks: median {np.median(f):.0f}, max {f.max():.0f}")


if __name__ == "__main__":
    main()
