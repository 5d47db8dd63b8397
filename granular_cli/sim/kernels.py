"""Compiled element loop of the soft discs (numba): the same model as ``hyperelastic`` and
``elasticity``, one triangle at a time.

The vectorised numpy version spends most of its time in call overhead: about fifty array
operations on arrays of a few hundred to a few thousand triangles per evaluation.  This
loop does the same arithmetic per triangle — deformation gradient, plane-stress λ3 by
Newton on ∂U/∂λ3 = 0, the monomial derivatives, the Schur complement on λ3, P and the
tangent, Bᵀ P and Bᵀ 𝔸 B — in one pass.  ``MooneyRivlinPS.response`` stays the
reference: tests hold the two to 1e-10 relative.  ``cache=True`` keeps the machine code
beside the module, so only the first run on a machine pays the compile (a few seconds).
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["element_loop"]


@njit(cache=True, fastmath=False)
def element_loop(x, tri, dN, area, coef, expo, U0, D1, l3, order, l_tol, l_maxit, n_dof):
    """Energy, gradient (n_dof,), element stiffness blocks (m, 36) (order 2; else (0, 36))
    and the smallest det F of the plane-stress Mooney–Rivlin triangles.

    x (n_points, 2); tri (m, 3); dN (m, 3, 2); area (m,); coef (k,), expo (k, 3): the
    monomials c a^p j^q l^r of U, U0 their value at F = I (3 (C10 + C01)); D1 (1/MPa); l3 (m,): λ3 of the last evaluation, the
    Newton start, overwritten with the new λ3.  On an inverted element (det F ≤ 0) the
    loop stops and returns that det F as the smallest; the caller raises."""
    m = tri.shape[0]
    nk = coef.shape[0]
    k2 = 2.0 / D1
    grad = np.zeros(n_dof)
    K = np.zeros((m if order >= 2 else 0, 36))
    energy = 0.0
    jmin = np.inf
    F = np.empty(4)
    cof = np.empty(4)
    mono = np.empty(nk)
    A = np.empty((4, 4))
    for e in range(m):
        # F_ij = Σ_a x_ai ∂N_a/∂X_j, flattened row-major
        for q in range(4):
            F[q] = 0.0
        for a in range(3):
            p = tri[e, a]
            for i in range(2):
                for j in range(2):
                    F[2 * i + j] += x[p, i] * dN[e, a, j]
        aa = F[0] * F[0] + F[1] * F[1] + F[2] * F[2] + F[3] * F[3]
        jj = F[0] * F[3] - F[1] * F[2]
        if jj < jmin:
            jmin = jj
        if jj <= 0.0:
            return energy, grad, K, jmin
        # λ3: Newton on ∂U/∂l = 0 from the last λ3
        la, lj = np.log(aa), np.log(jj)
        l = l3[e] if l3[e] > 0.0 else 1.0
        for _ in range(l_maxit):
            g = k2 * (jj * l - 1.0) * jj
            h = k2 * jj * jj
            ll = np.log(l)
            for k in range(nk):
                r = expo[k, 2]
                t = coef[k] * np.exp(expo[k, 0] * la + expo[k, 1] * lj + r * ll)
                g += r * t / l
                h += r * (r - 1.0) * t / (l * l)
            l_new = l - g / h
            l = l_new if l_new > 0.1 * l else 0.5 * l
            if abs(g) < l_tol:
                break
        l3[e] = l
        # U and its derivatives in (a, j, l)
        xs = (aa, jj, l)
        ll = np.log(l)
        U = -U0
        ga = gj = gl = 0.0
        for k in range(nk):
            mono[k] = coef[k] * np.exp(expo[k, 0] * la + expo[k, 1] * lj + expo[k, 2] * ll)
            U += mono[k]
            ga += expo[k, 0] * mono[k] / aa
            gj += expo[k, 1] * mono[k] / jj
            gl += expo[k, 2] * mono[k] / l
        s = jj * l - 1.0
        U += s * s / D1
        gj += k2 * s * l
        energy += area[e] * U
        cof[0], cof[1], cof[2], cof[3] = F[3], -F[2], -F[1], F[0]
        # P = 2 W_a F + W_j cof F;  ∂W_e/∂x_a = A_e P ∇N_a
        for a in range(3):
            p = tri[e, a]
            for i in range(2):
                gi = 0.0
                for j in range(2):
                    gi += (2.0 * ga * F[2 * i + j] + gj * cof[2 * i + j]) * dN[e, a, j]
                grad[2 * p + i] += area[e] * gi
        if order < 2:
            continue
        Haa = Haj = Hal = Hjj = Hjl = Hll = 0.0
        for k in range(nk):
            p_, q_, r_ = expo[k, 0], expo[k, 1], expo[k, 2]
            mk = mono[k]
            Haa += p_ * (p_ - 1.0) * mk / (aa * aa)
            Haj += p_ * q_ * mk / (aa * jj)
            Hal += p_ * r_ * mk / (aa * l)
            Hjj += q_ * (q_ - 1.0) * mk / (jj * jj)
            Hjl += q_ * r_ * mk / (jj * l)
            Hll += r_ * (r_ - 1.0) * mk / (l * l)
        Hjj += k2 * l * l
        Hll += k2 * jj * jj
        Hjl += k2 * (2.0 * jj * l - 1.0)
        Waa = Haa - Hal * Hal / Hll
        Waj = Haj - Hal * Hjl / Hll
        Wjj = Hjj - Hjl * Hjl / Hll
        for r in range(4):
            dr = 2.0 * F[r]
            for c in range(4):
                dc = 2.0 * F[c]
                A[r, c] = Waa * dr * dc + Waj * (dr * cof[c] + cof[r] * dc) + Wjj * cof[r] * cof[c]
            A[r, r] += 2.0 * ga
        # ∂cof/∂F: (F11, F22) and (F12, F21) pairs
        A[0, 3] += gj
        A[3, 0] += gj
        A[1, 2] -= gj
        A[2, 1] -= gj
        # K_(2a+i)(2b+k) = A_e Σ_jl ∂N_a/∂X_j 𝔸_(2i+j)(2k+l) ∂N_b/∂X_l
        for a in range(3):
            for i in range(2):
                row = 2 * a + i
                for b in range(3):
                    for kk in range(2):
                        v = 0.0
                        for j in range(2):
                            for l_ in range(2):
                                v += dN[e, a, j] * A[2 * i + j, 2 * kk + l_] * dN[e, b, l_]
                        K[e, 6 * row + 2 * b + kk] = area[e] * v
    return energy, grad, K, jmin
