"""Soft particles: linear-triangle (CST) finite elements, plane-stress Mooney–Rivlin.

Per element e with reference shape-function gradients ∇N_a (3, 2) and area A_e:
F = Σ_a x_a ⊗ ∇N_a,  W_e = A_e W(F),  ∂W_e/∂x_a = A_e P ∇N_a,
∂²W_e/∂x_a∂x_b = A_e ∇N_a · 𝔸 · ∇N_b   with 𝔸 = ∂P/∂F (hyperelastic.py).
All elements of all soft discs are evaluated in one compiled loop (``kernels``); the
vectorised numpy form (``reference_evaluate``) is its reference.
"""

from __future__ import annotations

import numpy as np

from .evaluation import Evaluation, block_triplets, point_dofs
from .hyperelastic import _L3_MAXIT, _L3_TOL, MooneyRivlinPS
from .kernels import element_loop, element_stiffness
from .effects import plane_stress_material
from .layout import Layout

__all__ = ["SoftElasticity", "elastic_pieces"]


_NO_SINK = (np.zeros(0, dtype=np.int64), np.zeros(0))     # element_loop's (slots, out): return the blocks


def _thirds(E: np.ndarray) -> np.ndarray:
    """(p, 3q, 3r) as integers for the monomials a^p j^q l^r of ``MooneyRivlinPS._table`` —
    what the compiled loop takes its powers from (``kernels.element_loop``); the Mooney–Rivlin
    exponents are whole for a and thirds for j and λ3."""
    T = np.rint(E * np.array([1.0, 3.0, 3.0])).astype(np.int64)
    if not (np.allclose(T / np.array([1.0, 3.0, 3.0]), E, rtol=0.0, atol=1e-12)
            and np.all((T[:, 0] >= 0) & (T[:, 0] <= 2)) and np.all(np.abs(T[:, 1:]) <= 6)):
        raise ValueError(f"element_loop takes a^p j^q l^r with p in 0..2 and q, r thirds within ±2, not {E.tolist()}")
    return T


class SoftElasticity:
    """Energy piece of the meshed bodies ``bodies`` of ``layout`` (default: every one) in
    ``material``: the soft discs (effect ``soft-hyperelastic``), or with ``name =
    "deformable-hard"`` the meshed hard discs in theirs."""

    fixed_pattern = True        # the same Hessian index arrays every evaluation (System caches their pattern)
    accumulates = True          # evaluate(..., out=(data, slots)) adds its blocks into the Hessian's values

    def __init__(self, layout: Layout, material: MooneyRivlinPS, bodies=None, name: str = "soft-hyperelastic"):
        self.material, self.name = material, name
        self._thirds = _thirds(material._table[1])       # the loop's integer powers
        self.n_dof = layout.n_dof
        X = layout.reference_points()
        bodies = np.arange(layout.n_soft) if bodies is None else np.asarray(bodies, dtype=np.int64)
        tri = (bodies[:, None, None] * layout.n_mesh + layout.mesh.triangles[None]).reshape(-1, 3)
        Xe = X[tri]                                   # (m, 3, 2)
        D = np.stack([Xe[:, 1] - Xe[:, 0], Xe[:, 2] - Xe[:, 0]], axis=2)   # (m, 2, 2) columns = edges
        Dinv = np.linalg.inv(D)
        self.area = 0.5 * np.abs(np.linalg.det(D))
        # ∇N for N1 = 1 − ξ − η, N2 = ξ, N3 = η:  ∇N_a = Dinvᵀ ∇_ξ N_a
        dxi = np.array([[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]])
        self.dN = np.einsum("ak,mkj->maj", dxi, Dinv)   # (m, 3, 2)
        self.tri = tri
        self.dofs = point_dofs(tri)                       # (m, 6)
        # B (m, 4, 6): flattened F (row-major) = B · element dofs (x1, y1, x2, y2, x3, y3)
        B = np.zeros((len(tri), 4, 6))
        for a in range(3):
            for i in range(2):
                for j in range(2):
                    B[:, 2 * i + j, 2 * a + i] = self.dN[:, a, j]
        self.B = B
        self.BT_area = np.swapaxes(B, 1, 2) * self.area[:, None, None]
        self._rows, self._cols, _ = block_triplets(self.dofs, np.zeros((len(tri), 6, 6)))   # fixed connectivity
        self._dof_flat = self.dofs.ravel()
        self._l3 = None
        self._l3_lin = None           # (m, 5) the compiled loop's λ3 linearisation (kernels.element_loop)
        self._w = np.empty((2, len(tri), 5))   # the loop's (W_a, W_j, W_aa, W_aj, W_jj) per element, two buffers
        self._recent = []             # [(x, energy, grad, buffer)] of the last two compiled evaluations, newest last

    def deformation(self, x: np.ndarray) -> np.ndarray:
        """(m, 2, 2) element deformation gradients for positions x (n_points, 2)."""
        return np.matmul(np.swapaxes(x[self.tri], 1, 2), self.dN)     # F_ij = Σ_a x_ai ∂N_a/∂X_j

    def evaluate(self, x: np.ndarray, F_bar: np.ndarray, order: int = 2, out=None) -> Evaluation:
        """The compiled element loop (``kernels.element_loop``) and, at order 2, the stiffness
        from the derivatives it left (``kernels.element_stiffness``).  ``out`` = (data, slots):
        the Hessian's CSC values and this piece's slots in them — the blocks are added there
        (``System``'s assembly) and the Evaluation's hess carries no values (rows, cols, None).

        The last two evaluations' derivatives are kept: at order 2 at the very x of one of
        them (a line search's accepted point — its last trial, or the full step before a
        refused extension — whose Hessian the next Newton step asks for) only the stiffness is
        computed, with that evaluation's energy and gradient."""
        if self._l3 is None or self._l3_lin is None:
            self._l3 = np.ones(len(self.tri)) if self._l3 is None else self._l3
            self._l3_lin = np.zeros((len(self.tri), 5))       # no linearisation yet
            self._recent = []
        assert len(self._l3) == len(self.tri) and self._l3_lin.shape == (len(self.tri), 5)
        x = np.ascontiguousarray(x, dtype=float)
        known = next((r for r in reversed(self._recent) if np.array_equal(x, r[0])), None) if order >= 2 else None
        if known is None:
            k = 1 - self._recent[-1][3] if self._recent else 0          # the buffer the newest does not use
            self._recent = [r for r in self._recent if r[3] != k]     # it is rewritten: valid only if the loop ends
            c, E = self.material._table
            U0 = 3.0 * (self.material.C10 + self.material.C01)           # U's monomials at F = I
            energy, grad, jmin = element_loop(x, self.tri, self.dN, self.area, c, E, self._thirds, U0,
                                              self.material.D1, self._l3, self._l3_lin, _L3_TOL, _L3_MAXIT,
                                              self.n_dof, self._w[k])
            if jmin <= 0.0:
                raise FloatingPointError(f"element inverted: det F = {jmin:.3g} ≤ 0")
            known = (x.copy(), energy, grad, k)
            self._recent.append(known)
        hess = None
        if order >= 2:
            slots, data = _NO_SINK if out is None else (out[1], out[0])
            K = element_stiffness(x, self.tri, self.dN, self.area, self._w[known[3]], slots, data)
            hess = (self._rows, self._cols, None if out is not None else K.reshape(-1))
        return Evaluation(known[1], known[2], hess, np.zeros((2, 2)))

    def reference_evaluate(self, x: np.ndarray, F_bar: np.ndarray, order: int = 2) -> Evaluation:
        """The same with numpy over all elements at once (``MooneyRivlinPS.response``): the
        reference the compiled loop is tested against."""
        F = self.deformation(x)
        W, P, A, l3 = self.material.response(F, order=order, l0=self._l3)
        self._l3, self._l3_lin, self._recent = l3, None, []
        energy = float(self.area @ W)
        ge = np.matmul(self.BT_area, P.reshape(-1, 4, 1))[..., 0]          # (m, 6)
        grad = np.bincount(self._dof_flat, weights=ge.ravel(), minlength=self.n_dof)
        hess = None
        if order >= 2:
            K = np.matmul(np.matmul(self.BT_area, A), self.B)                 # (m, 6, 6)
            hess = (self._rows, self._cols, K.reshape(-1))
        return Evaluation(energy, grad, hess, np.zeros((2, 2)))

    def thickness_stretch(self) -> np.ndarray | None:
        """(m,) λ3 of the last evaluation (plane stress): a copy — the loop overwrites its own."""
        return None if self._l3 is None else self._l3.copy()


def elastic_pieces(scene, layout: Layout) -> list[SoftElasticity]:
    """The soft bodies in the soft material (``soft-hyperelastic``) and, when the hard discs
    are meshed (``layout.hard_bodies``), those in the hard one (``deformable-hard``)."""
    pieces = [SoftElasticity(layout, plane_stress_material(scene.soft_material), np.arange(layout.n_soft_bodies))]
    if layout.hard_bodies:
        pieces.append(SoftElasticity(layout, plane_stress_material(scene.hard_material, "hard"),
                                     np.arange(layout.n_soft_bodies, layout.n_soft), name="deformable-hard"))
    return pieces

