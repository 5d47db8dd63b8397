"""The LDLᵀ of the Newton steps: the block factor (``ldl.BlockLDL``) against qdldl, on the
full specimen's own damped Hessians.

Run:  python benchmarks/bench_ldl.py [--strain -0.06] [--rings 4] [--mu 0.1] [--seed 0] [--repeat 7]

Runs the specimen (``bench_fixture.py``'s scene) to ``--strain`` while recording every
matrix the minimiser factors on a new pattern (a contact outside the kept pattern), then
times on those matrices, best of ``--repeat`` rounds of each (time.perf_counter):

- qdldl fresh: ``qdldl.Solver`` (AMD ordering + symbolic + numeric) — what a new pattern
  cost until the eighth session;
- qdldl numeric: ``Solver.update`` on the same pattern;
- block analyse (kept ordering): elimination tree, counts and entry map on the ordering of
  the solve's first pattern; block analyse + order: the same with a fresh AMD ordering;
- block numeric, and both solves;

and the fill: nnz(L) below the diagonal (blocks × 4) for qdldl's own ordering, the block
factor's fresh ordering and its kept one.
"""

from __future__ import annotations

import argparse
import time

from granular_cli import one_blas_thread

one_blas_thread()

import numpy as np  # noqa: E402
import qdldl  # noqa: E402
import scipy.sparse as sp  # noqa: E402

from granular_cli.documents import SceneResolution  # noqa: E402
from granular_cli.fabrication import make_specimen  # noqa: E402
from granular_cli.geometry.design import make_design  # noqa: E402
from granular_cli.materials import shipped_material  # noqa: E402
from granular_cli.sim import FIXTURE_RINGS, scene_from_specimen, simulate  # noqa: E402
from granular_cli.sim import minimiser  # noqa: E402
from granular_cli.sim.ldl import BlockLDL  # noqa: E402


def record(strain: float, rings: int, mu: float, seed: int):
    """(matrix, the ordering its solve started with) for every new pattern of the run."""
    seen = []
    solve = minimiser.Factor.solve

    def recording(self, A, b):
        fresh = self._pattern is None
        out = solve(self, A, b)
        if fresh or self._pattern[1].shape[0] != recording.last.get(id(self), -1):
            seen.append((A.copy(), self._ldl.perm.copy()))
            recording.last[id(self)] = self._pattern[1].shape[0]
        return out

    recording.last = {}
    minimiser.Factor.solve = recording
    try:
        spec = make_specimen(make_design(), (5, 3))
        scene = scene_from_specimen(spec, shipped_material("DM60"), shipped_material("VeroWhite"), strain=strain,
                                    mu=mu, mu_wall=mu, seed=seed, resolution=SceneResolution(rings=rings))
        simulate(scene)
    finally:
        minimiser.Factor.solve = solve
    return seen


def best(fn, repeat: int, inner: int = 5) -> float:
    t_best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        for _ in range(inner):
            fn()
        t_best = min(t_best, (time.perf_counter() - t) / inner)
    return t_best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--strain", type=float, default=-0.06)
    ap.add_argument("--rings", type=int, default=FIXTURE_RINGS)
    ap.add_argument("--mu", type=float, default=0.1)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--matrices", type=int, default=12, help="how many of the recorded matrices to time")
    a = ap.parse_args()
    seen = record(a.strain, a.rings, a.mu, a.seed)
    pick = np.unique(np.linspace(0, len(seen) - 1, min(a.matrices, len(seen))).round().astype(int))
    print(f"{len(seen)} new patterns recorded to ε = {a.strain:g}; timing {len(pick)} of them "
          f"(best of {a.repeat}), ms:")
    cols = ["qdldl fresh", "qdldl numeric", "block analyse", "block analyse+order", "block numeric",
            "qdldl solve", "block solve"]
    print(f"{'n':>6} " + " ".join(f"{c:>14}" for c in cols) + f" {'nnzL qdldl':>11} {'block fresh':>11} {'block kept':>11}")
    rows = []
    for k in pick:
        A, perm = seen[k]
        n = A.shape[0]
        upper = sp.triu(A, format="csc")
        b = np.random.default_rng(k).normal(size=n)
        q = qdldl.Solver(upper, upper=True)
        kept = BlockLDL(n)
        kept.perm, kept.pinv = perm, np.argsort(perm).astype(np.int32)
        kept.analyse(A.indptr, A.indices)
        kept.factor(A.data)
        fresh = BlockLDL(n)
        fresh.analyse(A.indptr, A.indices)
        t = [best(lambda: qdldl.Solver(upper, upper=True), a.repeat),
             best(lambda: q.update(upper, upper=True), a.repeat),
             best(lambda: kept.analyse(A.indptr, A.indices), a.repeat),
             best(lambda: fresh.analyse(A.indptr, A.indices, reorder=True), a.repeat)]
        kept.analyse(A.indptr, A.indices)
        t += [best(lambda: kept.factor(A.data), a.repeat), best(lambda: q.solve(b), a.repeat),
              best(lambda: kept.solve(b), a.repeat)]
        x = kept.solve(b)
        res = np.linalg.norm(A @ x - b) / np.linalg.norm(b)
        res_q = np.linalg.norm(A @ q.solve(b) - b) / np.linalg.norm(b)
        fills = (q.factors()[0].nnz, 4 * fresh.fill, 4 * kept.fill)
        rows.append(t + list(fills))
        print(f"{n:6d} " + " ".join(f"{1e3 * v:14.3f}" for v in t) + " " + " ".join(f"{v:11d}" for v in fills)
              + f"  (residuals: block {res:.0e}, qdldl {res_q:.0e})")
    med = np.median(np.array(rows), axis=0)
    print(f"{'median':>6} " + " ".join(f"{1e3 * v:14.3f}" for v in med[:7]) + " " + " ".join(f"{v:11.0f}" for v in med[7:]))
    print(f"a new pattern: qdldl {1e3 * med[0]:.2f} ms, block (kept ordering) {1e3 * (med[2] + med[4]):.2f} ms "
          f"({med[0] / (med[2] + med[4]):.1f}x); a numeric refactor: qdldl {1e3 * med[1]:.2f} ms, block "
          f"{1e3 * med[4]:.2f} ms ({med[1] / med[4]:.1f}x)")


if __name__ == "__main__":
    main()
