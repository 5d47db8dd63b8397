"""Plane-stress compressible Mooney–Rivlin, vectorised: energy, P and tangent for many F.

U = C10(Ī1 − 3) + C01(Ī2 − 3) + (J − 1)²/D1 (paper §3; ABAQUS form; C01 = 0 is
neo-Hookean).  Plane stress: the 3-D gradient is diag-block(F, λ3) and the thickness
stretch λ3 is eliminated at every quadrature point by Newton on ∂U/∂λ3 = 0
(i.e. S33 = 0), so the in-plane energy is W(F) = U(F, λ3*(F)).

With C = FᵀF (2×2), a = tr C, j = det F, l = λ3:

    J = j l,  I1 = a + l²,  I2 = j² + l² a
    U = C10 (j^-2/3 l^-2/3 a + j^-2/3 l^4/3 − 3) + C01 (j^2/3 l^-4/3 + j^-4/3 l^2/3 a − 3)
        + (j l − 1)²/D1

— a sum of monomials a^p j^q l^r, so every derivative is closed-form.  Reduced
derivatives follow from the envelope theorem and a Schur complement on l; then
P = W_a 2F + W_j cof F and the tangent adds the constant second derivatives of a
and j (2·I and ∂cof/∂F).  No locking: in plane stress the in-plane response of an
incompressible solid has a finite 2-D bulk modulus.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

__all__ = ["MooneyRivlinPS", "plane_stress_response"]

#: Newton on λ3 stops when |∂U/∂λ3| is below this (MPa): far below any stress we report.
_L3_TOL = 1e-12
_L3_MAXIT = 30

# ∂cof(F)/∂F for 2×2 F flattened as (F11, F12, F21, F22): cof = (F22, −F21, −F12, F11)
_DCOF = np.zeros((4, 4))
_DCOF[0, 3] = _DCOF[3, 0] = 1.0
_DCOF[1, 2] = _DCOF[2, 1] = -1.0


@dataclass(frozen=True)
class MooneyRivlinPS:
    """Material constants: C10, C01 in MPa, D1 in 1/MPa (D1 > 0, compressible)."""

    C10: float
    C01: float
    D1: float

    @property
    def shear_modulus(self) -> float:
        return 2.0 * (self.C10 + self.C01)

    def _monomials(self):
        c10, c01 = self.C10, self.C01
        # (coefficient, p, q, r) for a^p j^q l^r
        return ((c10, 1.0, -2 / 3, -2 / 3), (c10, 0.0, -2 / 3, 4 / 3),
                (c01, 0.0, 2 / 3, -4 / 3), (c01, 1.0, -4 / 3, 2 / 3))

    @cached_property
    def _table(self):
        """(coefficients (m,), exponents (m, 3)) of the non-zero monomials a^p j^q l^r."""
        rows = [(c, (p, q, r)) for c, p, q, r in self._monomials() if c != 0.0]
        return np.array([c for c, _ in rows]), np.array([e for _, e in rows], dtype=float)

    def derivatives(self, a: np.ndarray, j: np.ndarray, l: np.ndarray, order: int = 2):
        """U and its derivatives in (a, j, l); arrays of shape (n,).

        Returns U, grad (n, 3) and, for order 2, hess (n, 3, 3).  All monomials at once:
        m_k = c_k exp(e_k · log x), ∂U/∂x_i = Σ_k e_ki m_k / x_i,
        ∂²U/∂x_i∂x_l = Σ_k e_ki (e_kl − δ_il) m_k / (x_i x_l).
        """
        c, E = self._table
        x = np.stack([a, j, l])                                   # (3, n)
        m = c[:, None] * np.exp(E @ np.log(x))                    # (k, n)
        U = m.sum(axis=0) - 3.0 * (self.C10 + self.C01)
        g = (E.T @ m) / x                                         # (3, n)
        s = j * l - 1.0
        k2 = 2.0 / self.D1
        U = U + s * s / self.D1
        g[1] += k2 * s * l
        g[2] += k2 * s * j
        H = None
        if order >= 2:
            EE = E[:, :, None] * E[:, None, :] - E[:, :, None] * np.eye(3)[None]   # e_i (e_l − δ_il)
            H = np.einsum("kil,kn->nil", EE, m) / np.einsum("in,ln->nil", x, x)
            H[:, 1, 1] += k2 * l * l
            H[:, 2, 2] += k2 * j * j
            cross = k2 * (2.0 * j * l - 1.0)
            H[:, 1, 2] += cross
            H[:, 2, 1] += cross
        return U, g.T, H

    def thickness_stretch(self, a: np.ndarray, j: np.ndarray, l0: np.ndarray | None = None) -> np.ndarray:
        """λ3 with ∂U/∂λ3 = 0 (plane stress), Newton from ``l0`` (default 1/√j)."""
        l = np.ones_like(a) if l0 is None or np.shape(l0) != a.shape else np.array(l0, dtype=float)
        # only ∂U/∂l and ∂²U/∂l² are needed: the monomials' l-parts, in closed form
        c, E = self._table
        A = c[:, None] * np.exp(E[:, :2] @ np.log(np.stack([a, j])))     # (k, n): c a^p j^q
        r = E[:, 2][:, None]
        k2 = 2.0 / self.D1
        for _ in range(_L3_MAXIT):
            t = A * np.exp(r * np.log(l))                                # c a^p j^q l^r
            g = k2 * (j * l - 1.0) * j + (r * t).sum(axis=0) / l
            h = k2 * j * j + (r * (r - 1.0) * t).sum(axis=0) / (l * l)
            l_new = l - g / h
            # keep λ3 positive (Newton from 1 never needs this for |strain| < 0.6)
            l = np.where(l_new > 0.1 * l, l_new, 0.5 * l)
            if np.max(np.abs(g)) < _L3_TOL:
                break
        return l

    def response(self, F: np.ndarray, order: int = 2, l0: np.ndarray | None = None):
        """In-plane energy density W (n,), first Piola P (n, 2, 2) and tangent (n, 4, 4).

        ``F`` : (n, 2, 2) in-plane deformation gradients.  W in MPa (energy per reference
        volume), P in MPa, tangent dP/dF in MPa with F flattened row-major.  Returns
        (W, P, A, λ3); A is None for order < 2.
        """
        F = np.asarray(F, dtype=float)
        a = np.einsum("nij,nij->n", F, F)
        j = F[:, 0, 0] * F[:, 1, 1] - F[:, 0, 1] * F[:, 1, 0]
        if np.any(j <= 0):
            bad = float(j.min())
            raise FloatingPointError(f"element inverted: det F = {bad:.3g} ≤ 0")
        l = self.thickness_stretch(a, j, l0)
        U, g, H = self.derivatives(a, j, l, order=order)
        Wa, Wj = g[:, 0], g[:, 1]
        cof = np.stack([F[:, 1, 1], -F[:, 1, 0], -F[:, 0, 1], F[:, 0, 0]], axis=1)
        Ff = F.reshape(-1, 4)
        P = (2.0 * Wa[:, None] * Ff + Wj[:, None] * cof).reshape(-1, 2, 2)
        if order < 2:
            return U, P, None, l
        Hll = H[:, 2, 2]
        Waa = H[:, 0, 0] - H[:, 0, 2] ** 2 / Hll
        Waj = H[:, 0, 1] - H[:, 0, 2] * H[:, 1, 2] / Hll
        Wjj = H[:, 1, 1] - H[:, 1, 2] ** 2 / Hll
        da = 2.0 * Ff
        A = (Waa[:, None, None] * np.einsum("ni,nk->nik", da, da)
             + Waj[:, None, None] * (np.einsum("ni,nk->nik", da, cof) + np.einsum("ni,nk->nik", cof, da))
             + Wjj[:, None, None] * np.einsum("ni,nk->nik", cof, cof)
             + 2.0 * Wa[:, None, None] * np.eye(4)[None]
             + Wj[:, None, None] * _DCOF[None])
        return U, P, A, l


def plane_stress_response(material: MooneyRivlinPS, F2x2) -> np.ndarray:
    """P (2, 2) in MPa for one in-plane gradient (convenience for checks)."""
    _, P, _, _ = material.response(np.asarray(F2x2, dtype=float)[None], order=1)
    return P[0]
