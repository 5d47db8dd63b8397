"""Is the built-in path a minimum?  The lowest eigenvalues of the Hessian along the paper's unit cell.

Run:  python benchmarks/stability.py [--strain -0.08] [--rings 6] [--cells 1x1]

Frictionless (the energy is then a function of the positions alone).  At every converged
increment: the three lowest eigenvalues of the Hessian's free block (dense, N/mm per mm), the
median diagonal entry for scale, and how much of the lowest mode is a rigid rotation of the
soft discs (share of the mode's norm).  A negative lowest eigenvalue means Newton converged to
a saddle: a small perturbation along that mode lowers the energy.
"""

from __future__ import annotations

import argparse

import numpy as np

from granular_cli.documents import SceneResolution
from granular_cli.geometry.design import make_design
from granular_cli.materials import shipped_material
from granular_cli.sim import build_system, scene_from_design, simulate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--strain", type=float, default=-0.08)
    ap.add_argument("--rings", type=int, default=8)
    ap.add_argument("--cells", default="1x1")
    a = ap.parse_args()
    cells = tuple(int(c) for c in a.cells.split("x"))
    scene = scene_from_design(make_design(), shipped_material("DM60"), shipped_material("VeroWhite"),
                              strain=a.strain, cells=cells, resolution=SceneResolution(rings=a.rings))
    scene = scene.model_copy(update={"snapshot_every": 1})
    r = simulate(scene)
    system, _ = build_system(scene)
    L = system.layout
    free = system.space.free_dofs(L.n_dof)
    system.pinned = np.flatnonzero(~free)
    print(f"{'ε':>6} {'λ1':>10} {'λ2':>10} {'λ3':>10} {'median diag':>11} {'soft-rotation share':>19}")
    for eps, x, F in r.frames[1:]:
        system.F_bar = F
        system.refresh(x)
        _, _, H = system.energy(x.ravel(), 2)
        Hf = H.toarray()[np.ix_(free, free)]
        w, V = np.linalg.eigh(Hf)
        v = np.zeros(L.n_dof)
        v[free] = V[:, 0]
        v = v.reshape(-1, 2)
        rot = 0.0
        for b in range(L.n_soft):
            idx = L.body_nodes(b)
            rel = x[idx] - x[idx].mean(axis=0)
            t = np.column_stack([-rel[:, 1], rel[:, 0]])
            t /= np.linalg.norm(t)
            rot += float(np.sum(v[idx] * t)) ** 2
        print(f"{eps:6.3f} {w[0]:10.5f} {w[1]:10.5f} {w[2]:10.5f} {np.median(np.abs(np.diag(Hf))):11.3f} "
              f"{rot / float(np.sum(v * v)):19.2f}")


if __name__ == "__main__":
    main()
