"""Quadratic (6-node) triangles for the soft bodies of the full specimen: a diagnostic, not a
production element (docs/sim-history.md, "Fifteenth session").

Run:  python benchmarks/quadratic_triangles.py [--check] [bench_fixture.py's options]
e.g.  python benchmarks/quadratic_triangles.py --strain -0.2 --mu 0.1 --rings 2 --d-strain 0.005 --seed 0 \\
          --ccx ccx_1.25.json

It replaces, in this process only, the fixture builder's soft-body meshes and their elasticity
piece (``sim.fixture._bodies`` and ``elastic_pieces``) with 6-node triangles — the ring mesh's
edges given mid-side nodes, on the circle at the boundary (on the chord for a trimmed piece), a
3-point rule, and the plane-stress Mooney–Rivlin of ``MooneyRivlinPS.response`` at every point —
then runs ``bench_fixture.py`` with the options given.  T6 on n rings has the nodes, the boundary
and the Hessian entries of the linear mesh on 2n rings, so it costs about the same per iteration
(it is numpy here, not the compiled loop: its wall times are not comparable).

``--check`` runs, instead, the element's own tests on the specimen at 2 rings and prints them:
the patch test (an affine map gives the same F at every point), and the gradient and the Hessian
against central differences of the energy.
"""

from __future__ import annotations

import runpy
import sys
from pathlib import Path

import numpy as np

import granular_cli.sim.fixture as FX
from granular_cli.sim.effects import plane_stress_material
from granular_cli.sim.evaluation import Evaluation, block_triplets, point_dofs
from granular_cli.sim.mesh import DiscMesh, disc_mesh
from granular_cli.sim.piece_mesh import piece_mesh

#: the 3-point rule of the reference triangle (weights 1/6 each): exact for quadratics
_GAUSS = np.array([[1 / 6, 1 / 6], [2 / 3, 1 / 6], [1 / 6, 2 / 3]])


def t6_unit(n_rings: int):
    """(the unit disc's T6 mesh, the linear mesh's unique edges (k, 2), its node count): the
    linear ring mesh with a node at the middle of every edge, those of the boundary on the circle;
    triangles (m, 6) as corners then mid-sides 01, 12, 20; the boundary corner, mid, corner, …"""
    base = disc_mesh(1.0, n_rings)
    tri, nc, b = base.triangles, len(base.nodes), base.boundary
    edges, inv = np.unique(np.sort(np.vstack([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1),
                           axis=0, return_inverse=True)
    mids = 0.5 * (base.nodes[edges[:, 0]] + base.nodes[edges[:, 1]])
    index = {(int(u), int(v)): k for k, (u, v) in enumerate(edges)}
    ring = [index[tuple(sorted((int(b[i]), int(b[(i + 1) % len(b)]))))] for i in range(len(b))]
    mids[ring] /= np.linalg.norm(mids[ring], axis=1)[:, None]
    boundary = np.ravel(np.column_stack([b, nc + np.array(ring)]))
    mesh = DiscMesh(nodes=np.vstack([base.nodes, mids]), triangles=np.hstack([tri, inv.ravel().reshape(3, -1).T + nc]),
                    boundary=boundary)
    return mesh, edges, nc


def _bodies(scene, n_rings: int):
    """``sim.fixture._bodies`` with T6 meshes: whole discs scaled, trimmed pieces given chord mids."""
    unit, edges, _ = t6_unit(n_rings)
    soft, hard_c, hard_r = FX.scattered_bodies(scene, n_rings)
    bodies = []
    for c, r, outline in soft:
        if outline is None:
            bodies.append(c + r * unit.nodes)
        else:
            p = piece_mesh(outline, tuple(c), r, n_rings).nodes
            bodies.append(np.vstack([p, 0.5 * (p[edges[:, 0]] + p[edges[:, 1]])]))
    return bodies, hard_c, hard_r, unit


def _dN_dxi(xi: float, eta: float) -> np.ndarray:
    """(6, 2) derivatives of the T6 shape functions in the reference triangle."""
    l1, l2, l3 = 1 - xi - eta, xi, eta
    return np.array([[-(4 * l1 - 1), -(4 * l1 - 1)], [4 * l2 - 1, 0], [0, 4 * l3 - 1],
                     [4 * (l1 - l2), -4 * l2], [4 * l3, 4 * l2], [-4 * l3, 4 * (l1 - l3)]])


class T6Elasticity:
    """The soft bodies' energy piece with 6-node triangles (the interface of ``SoftElasticity``)."""

    fixed_pattern = True
    name = "soft-hyperelastic"

    def __init__(self, layout, material, bodies):
        self.material, self.n_dof = material, layout.n_dof
        X = layout.reference_points()
        self.tri = (bodies[:, None, None] * layout.n_mesh + layout.mesh.triangles[None]).reshape(-1, 6)
        Xe = X[self.tri]
        dN, w = [], []
        for xi, eta in _GAUSS:
            d = _dN_dxi(xi, eta)
            J = np.einsum("mai,ak->mik", Xe, d)
            dN.append(np.einsum("ak,mkj->maj", d, np.linalg.inv(J)))
            w.append(np.linalg.det(J) / 6.0)
        self.dN, self.w = np.stack(dN, axis=1), np.stack(w, axis=1)       # (m, 3, 6, 2), (m, 3)
        if not (self.w > 0).all():
            raise ValueError("a T6 element is inverted in the reference configuration")
        m = len(self.tri)
        B = np.zeros((m, 3, 4, 12))
        for a in range(6):
            for i in range(2):
                for j in range(2):
                    B[:, :, 2 * i + j, 2 * a + i] = self.dN[:, :, a, j]
        self.B = B.reshape(3 * m, 4, 12)
        self.BTw = np.swapaxes(self.B, 1, 2) * self.w.reshape(-1)[:, None, None]
        self.dofs = point_dofs(self.tri)
        self._rows, self._cols, _ = block_triplets(self.dofs, np.zeros((m, 12, 12)))
        self._l3 = None

    def deformation(self, x: np.ndarray) -> np.ndarray:
        """(m, 3, 2, 2) deformation gradients at the points of every element."""
        return np.einsum("mai,mgaj->mgij", x[self.tri], self.dN)

    def evaluate(self, x, F_bar, order: int = 2) -> Evaluation:
        m = len(self.tri)
        W, P, A, self._l3 = self.material.response(self.deformation(x).reshape(-1, 2, 2), order=order, l0=self._l3)
        ge = np.matmul(self.BTw, P.reshape(-1, 4, 1))[..., 0].reshape(m, 3, 12).sum(axis=1)
        grad = np.bincount(self.dofs.ravel(), weights=ge.ravel(), minlength=self.n_dof)
        hess = None
        if order >= 2:
            K = np.matmul(np.matmul(self.BTw, A), self.B).reshape(m, 3, 12, 12).sum(axis=1)
            hess = (self._rows, self._cols, K.reshape(-1))
        return Evaluation(float(self.w.reshape(-1) @ W), grad, hess, np.zeros((2, 2)))

    def thickness_stretch(self):
        return None if self._l3 is None else self._l3.copy()


def _pieces(scene, layout):
    return [T6Elasticity(layout, plane_stress_material(scene.soft_material), np.arange(layout.n_soft_bodies))]


def _check() -> None:
    """The patch test and central differences of the energy, on the paper's specimen at 2 rings."""
    import scipy.sparse as sp

    from granular_cli.documents import SceneResolution
    from granular_cli.fabrication import make_specimen
    from granular_cli.geometry.design import make_design
    from granular_cli.materials import shipped_material
    from granular_cli.sim import scene_from_specimen
    from granular_cli.sim.simulate import build_system

    scene = scene_from_specimen(make_specimen(make_design(), (5, 3)), shipped_material("DM60"),
                                shipped_material("VeroWhite"), mu=0.1, resolution=SceneResolution(rings=2))
    system, x = build_system(scene)
    el = system.pieces[0]
    n = system.layout.n_geometric
    Fa = np.array([[1.02, 0.03], [-0.01, 0.95]])
    xa = x.copy()
    xa[:n] = x[:n] @ Fa.T
    print(f"T6, 2 rings: {el.tri.shape[0]} elements, {system.layout.n_dof} dofs")
    print(f"patch test: max |F − F_affine| = {np.abs(el.deformation(xa) - Fa).max():.2e}")
    rng = np.random.default_rng(1)
    xp = x + 0.02 * rng.standard_normal(x.shape)
    ev = el.evaluate(xp, np.eye(2), 2)
    d, h = rng.standard_normal(x.size), 1e-6
    at = lambda s: el.evaluate((xp.ravel() + s * d).reshape(-1, 2), np.eye(2), 1)      # noqa: E731
    plus, minus = at(h), at(-h)
    slope = ev.grad @ d
    print(f"gradient against central differences: relative error {abs((plus.energy - minus.energy) / (2 * h) - slope) / abs(slope):.1e}")
    r, c, v = ev.hess
    Hd = sp.coo_matrix((v, (r, c)), shape=(x.size, x.size)).tocsr() @ d
    print(f"Hessian against central differences: relative error "
          f"{np.linalg.norm((plus.grad - minus.grad) / (2 * h) - Hd) / np.linalg.norm(Hd):.1e}")


def main() -> None:
    FX._bodies, FX.elastic_pieces = _bodies, _pieces
    if "--check" in sys.argv[1:]:
        return _check()
    sys.argv = [str(Path(__file__).with_name("bench_fixture.py"))] + sys.argv[1:]
    runpy.run_path(sys.argv[0], run_name="__main__")


if __name__ == "__main__":
    main()
