"""Compiled kernels against their numpy references, and qdldl against SuperLU.

Run:  python benchmarks/bench_kernels.py [--repeat 50]

1. The soft discs' element loop on the paper's unit cell (438 dof), order 1 and 2:
   ``SoftElasticity.evaluate`` (numba) against ``reference_evaluate`` (numpy).
2. The Hessian of the paper's full specimen (4 rings, μ = 0.1, 5754 dof) pressed to
   ε = −0.05 and damped by 1e-4 of its diagonal: SuperLU's LU (minimum degree on AᵀA + A,
   the solver's former settings) against qdldl's LDLᵀ, a full factorisation and a numeric
   refactor on the same pattern.
3. The element loop on the specimen's soft pieces (4 rings, 4320 triangles) alternating
   between two states 0.01 mm apart (as the line search's trial points do): λ3's Newton
   started from the last evaluation's λ3 moved along its linearisation (the simulator's)
   against the last λ3 alone (the linearisation cleared before every call).
Each figure is the mean of ``--repeat`` calls after a warm-up (time.perf_counter).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import qdldl
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from granular_cli.documents import SceneResolution
from granular_cli.fabrication import make_specimen
from granular_cli.geometry.design import make_design
from granular_cli.geometry.loading import applied_gradient
from granular_cli.materials import shipped_material
from granular_cli.sim import build_system, scene_from_design, scene_from_specimen

SOFT, HARD = shipped_material("DM60"), shipped_material("VeroWhite")


def _ms(f, repeat: int) -> float:
    f()
    t = time.perf_counter()
    for _ in range(repeat):
        f()
    return (time.perf_counter() - t) / repeat * 1e3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=50)
    a = ap.parse_args()
    system, x = build_system(scene_from_design(make_design(), SOFT, HARD, strain=-0.3))
    el = system.pieces[0]
    F = applied_gradient(30.0, -0.2)
    y = x @ F.T + 0.01 * np.random.default_rng(0).standard_normal(x.shape)
    for order in (1, 2):
        fast = _ms(lambda: el.evaluate(y, F, order), a.repeat)
        ref = _ms(lambda: el.reference_evaluate(y, F, order), a.repeat)
        print(f"element loop, unit cell, order {order}: compiled {fast:.3f} ms, numpy {ref:.3f} ms ({ref / fast:.1f}x)")

    spec = make_specimen(make_design(), (5, 3))
    scene = scene_from_specimen(spec, SOFT, HARD, strain=-0.1, mu=0.1, mu_wall=0.1,
                                resolution=SceneResolution(rings=4))
    system, x = build_system(scene)
    Fs = np.diag([1.0, 0.95])
    system.F_bar = Fs
    y = x.copy()
    n = system.layout.n_geometric
    y[:n] = x[:n] @ Fs.T
    system.refresh(y)
    system.anchor(x, np.eye(2))
    _, _, H = system.energy(y.ravel(), 2)
    A = (H + sp.diags(1e-4 * np.maximum(np.abs(H.diagonal()), 1e-3 * np.abs(H.diagonal()).mean()))).tocsc()
    A.sort_indices()
    U = sp.triu(A, format="csc")
    lu = _ms(lambda: spla.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.01,
                               options={"SymmetricMode": True}), max(a.repeat // 5, 3))
    full = _ms(lambda: qdldl.Solver(U, upper=True), max(a.repeat // 5, 3))
    s = qdldl.Solver(U, upper=True)
    numeric = _ms(lambda: s.update(U, upper=True), max(a.repeat // 5, 3))
    print(f"factorisation, specimen {A.shape[0]} unknowns, {A.nnz} entries: SuperLU {lu:.2f} ms, "
          f"qdldl {full:.2f} ms full, {numeric:.2f} ms numeric refactor")

    el = system.pieces[0]
    pair = (y, y + 0.01 * np.random.default_rng(1).standard_normal(y.shape))
    for order in (1, 2):
        flip = [0]

        def call(clear: bool):
            flip[0] ^= 1
            if clear:
                el._l3_lin[:] = 0.0                     # no linearisation: start from the last λ3
            el.evaluate(pair[flip[0]], Fs, order)

        warm = _ms(lambda: call(False), a.repeat)
        plain = _ms(lambda: call(True), a.repeat)
        print(f"element loop, specimen {len(el.tri)} triangles, order {order}, states 0.01 mm apart: "
              f"linearised λ3 start {warm:.3f} ms, last λ3 {plain:.3f} ms ({plain / warm:.2f}x)")


if __name__ == "__main__":
    main()
