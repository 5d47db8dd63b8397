"""Which energy piece makes the line search cut Newton's step, on the paper's full specimen.

Run:  python benchmarks/cut_steps.py [--strain -0.1] [--from-strain -0.055] [--rings 4] [--mu 0.1]

For every step the line search accepts with α < 1 at plate strains beyond ``--from-strain``,
each piece's energy at the full step x + d is compared with its own quadratic model there,
E_p(x) + ∇E_p·d + ½ dᵀ∇²E_p d; the piece whose excess is largest is counted as the cause.
Prints the count per piece and each piece's median excess (N·mm per mm).  A diagnostic, not a
timing: it wraps ``minimiser._line_search`` and re-evaluates every piece at the cut steps.
"""

from __future__ import annotations

import argparse
import collections
import sys

import numpy as np
import scipy.sparse as sp

from granular_cli.documents import SceneResolution
from granular_cli.fabrication import make_specimen
from granular_cli.geometry.design import make_design
from granular_cli.materials import shipped_material
from granular_cli.sim import minimiser, scene_from_specimen, simulate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--strain", type=float, default=-0.1)
    ap.add_argument("--from-strain", type=float, default=-0.055, help="count cut steps beyond this plate strain")
    ap.add_argument("--rings", type=int, default=4)
    ap.add_argument("--mu", type=float, default=0.1)
    a = ap.parse_args()
    sim_module = sys.modules["granular_cli.sim.simulate"]
    systems = []
    build = sim_module.build_system

    def keep_system(scene):
        system, x = build(scene)
        systems.append(system)
        return system, x

    excess = collections.defaultdict(list)
    search = minimiser._line_search

    def watched(state, d, energy_fn, extend, max_alpha=np.inf):
        trial = search(state, d, energy_fn, extend, max_alpha)
        system = systems[-1]
        if trial is not None and trial[3] < 1.0 and system.F_bar[1, 1] - 1.0 < a.from_strain:
            n = len(state.x)
            before = system.evaluate(state.x.reshape(-1, 2), 2)
            after = system.evaluate((state.x + d).reshape(-1, 2), 1)
            for piece, e0, e1 in zip(system.pieces, before, after):
                model = e0.grad @ d
                if e0.hess is not None:
                    H = sp.coo_matrix((e0.hess[2], (e0.hess[0], e0.hess[1])), shape=(n, n)).tocsr()
                    model += 0.5 * d @ (H @ d)
                excess[type(piece).__name__].append((e1.energy - e0.energy) - model)
        return trial

    sim_module.build_system, minimiser._line_search = keep_system, watched
    spec = make_specimen(make_design(), (5, 3))
    scene = scene_from_specimen(spec, shipped_material("DM60"), shipped_material("VeroWhite"), strain=a.strain,
                                mu=a.mu, mu_wall=a.mu, resolution=SceneResolution(rings=a.rings, max_iterations=200))
    r = simulate(scene)
    names = list(excess)
    if not names:
        print("no cut steps in that range")
        return
    table = np.array([excess[k] for k in names])
    cause = collections.Counter(names[i] for i in np.argmax(table, axis=0))
    print(f"full specimen, {a.rings} rings, μ = {a.mu}, to ε = {a.strain:g}: {int(r.iterations.sum())} iterations, "
          f"{table.shape[1]} cut steps beyond ε = {a.from_strain:g}")
    for k in names:
        print(f"  {k:20s} largest excess in {cause[k]:4d} cut steps; median excess {np.median(excess[k]):.2e}")


if __name__ == "__main__":
    main()
