"""Constitutive laws as plain numpy functions, vectorised over leading batch axes.

Every function takes a material document and a deformation gradient ``F`` of shape
``(..., 3, 3)``; a ``(..., 2, 2)`` ``F`` is read as *plane strain* (F33 = 1, no
out-of-plane shear) and the in-plane ``(..., 2, 2)`` block of the stress is returned.
For *plane stress* (the paper's CPS4R particles) use ``plane_stress_first_piola``.
Energies are per unit reference volume (MPa = MJ/m³); stresses are in MPa.

- Mooney–Rivlin (paper, section 3): U = C10(Ī1 − 3) + C01(Ī2 − 3) + (J − 1)²/D1 with
  Ī1 = J^(−2/3) I1, Ī2 = J^(−4/3) I2, I1 = tr C, I2 = ½(I1² − tr C²), C = FᵀF.
- neo-Hookean: the same with C01 = 0 (ABAQUS form).
- linear elastic at large strain: St Venant–Kirchhoff, U = ½λ(tr E)² + μ E:E with the
  Green–Lagrange strain E = ½(C − I) and the Lamé constants of (E, ν); S = λ tr(E) I + 2μE.
  It equals linear elasticity to first order and is meant for the stiff VeroWhite
  particles, whose strains stay small (it softens unphysically in strong compression).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError, SolverError
from .models import LinearElastic, Material, MooneyRivlin

__all__ = [
    "energy",
    "first_piola",
    "cauchy",
    "plane_stress_thickness_stretch",
    "plane_stress_first_piola",
    "uniaxial_stretches",
    "uniaxial_plane_stress",
]

# Newton tolerances for the plane-stress solves (kept here beside their one use).
#: |residual stress| / K0 below which S33 = 0 (or P22 = 0) counts as solved: round-off
#: in a stress of order K0·|J − 1| is ~1e-16·K0, so 1e-12 is reached in a few steps.
_STRESS_RTOL = 1e-12
#: relative step of the finite-difference slope inside Newton (only the speed of
#: convergence depends on it, not the converged root).
_SLOPE_STEP = 1e-7
_MAX_NEWTON = 60


def _as_3d(F) -> tuple[np.ndarray, bool]:
    F = np.asarray(F, dtype=float)
    if F.shape[-2:] == (3, 3):
        return F, False
    if F.shape[-2:] == (2, 2):
        F3 = np.zeros(F.shape[:-2] + (3, 3))
        F3[..., :2, :2] = F
        F3[..., 2, 2] = 1.0
        return F3, True
    raise InputError(f"deformation gradient has shape {F.shape}; valid: (..., 3, 3) or (..., 2, 2)")


def _jacobian(F3: np.ndarray) -> np.ndarray:
    J = np.linalg.det(F3)
    if np.any(~np.isfinite(J)) or np.any(J <= 0):
        bad = J[~(J > 0)] if J.ndim else J
        raise InputError(f"det F = {np.ravel(bad)[0]:g} must be > 0 (the deformation inverts or is not finite)")
    return J


def _invariants(F3: np.ndarray):
    C = np.swapaxes(F3, -1, -2) @ F3
    I1 = np.trace(C, axis1=-2, axis2=-1)
    I2 = 0.5 * (I1**2 - np.sum(C * C, axis=(-2, -1)))
    return C, I1, I2


def _mr_coefficients(m: Material) -> tuple[float, float, float]:
    if isinstance(m, MooneyRivlin):
        return m.C10_MPa, m.C01_MPa, m.D1_per_MPa
    return m.C10_MPa, 0.0, m.D1_per_MPa


def _lame(m: LinearElastic) -> tuple[float, float]:
    lam = m.E_MPa * m.nu / ((1.0 + m.nu) * (1.0 - 2.0 * m.nu))
    return lam, m.G0_MPa


def _green(F3: np.ndarray) -> np.ndarray:
    return 0.5 * (np.swapaxes(F3, -1, -2) @ F3 - np.eye(3))


def _energy3(m: Material, F3: np.ndarray) -> np.ndarray:
    if isinstance(m, LinearElastic):
        lam, mu = _lame(m)
        E = _green(F3)
        trE = np.trace(E, axis1=-2, axis2=-1)
        return 0.5 * lam * trE**2 + mu * np.sum(E * E, axis=(-2, -1))
    c10, c01, d1 = _mr_coefficients(m)
    J = _jacobian(F3)
    _, I1, I2 = _invariants(F3)
    return c10 * (J ** (-2.0 / 3.0) * I1 - 3.0) + c01 * (J ** (-4.0 / 3.0) * I2 - 3.0) + (J - 1.0) ** 2 / d1


def _piola3(m: Material, F3: np.ndarray) -> np.ndarray:
    if isinstance(m, LinearElastic):
        lam, mu = _lame(m)
        E = _green(F3)
        trE = np.trace(E, axis1=-2, axis2=-1)[..., None, None]
        return F3 @ (lam * trE * np.eye(3) + 2.0 * mu * E)
    c10, c01, d1 = _mr_coefficients(m)
    J = _jacobian(F3)
    C, I1, I2 = _invariants(F3)
    FiT = np.swapaxes(np.linalg.inv(F3), -1, -2)
    j, i1, i2 = J[..., None, None], I1[..., None, None], I2[..., None, None]
    dI1b = j ** (-2.0 / 3.0) * (2.0 * F3 - (2.0 / 3.0) * i1 * FiT)  # ∂Ī1/∂F
    dI2b = j ** (-4.0 / 3.0) * (2.0 * (i1 * F3 - F3 @ C) - (4.0 / 3.0) * i2 * FiT)  # ∂Ī2/∂F
    return c10 * dI1b + c01 * dI2b + (2.0 / d1) * (j - 1.0) * j * FiT


def energy(material: Material, F) -> np.ndarray:
    """Strain energy per reference volume U(F), shape ``(...)``, MPa; ``F`` (..., 3, 3) or (..., 2, 2) plane strain."""
    F3, _ = _as_3d(F)
    return _energy3(material, F3)


def first_piola(material: Material, F) -> np.ndarray:
    """First Piola–Kirchhoff stress P = ∂U/∂F, MPa, same shape as ``F`` (2x2 = in-plane block, plane strain)."""
    F3, planar = _as_3d(F)
    P = _piola3(material, F3)
    return P[..., :2, :2] if planar else P


def cauchy(material: Material, F) -> np.ndarray:
    """Cauchy stress σ = P Fᵀ / J, MPa, same shape as ``F`` (2x2 = in-plane block, plane strain)."""
    F3, planar = _as_3d(F)
    J = np.linalg.det(F3)[..., None, None]
    s = _piola3(material, F3) @ np.swapaxes(F3, -1, -2) / J
    return s[..., :2, :2] if planar else s


def _embed(F2: np.ndarray, lam3: np.ndarray) -> np.ndarray:
    F3 = np.zeros(F2.shape[:-2] + (3, 3))
    F3[..., :2, :2] = F2
    F3[..., 2, 2] = lam3
    return F3


def _newton(residual, x0: np.ndarray, scale: float, what: str) -> np.ndarray:
    """Solve residual(x) = 0 elementwise for x > 0 (stretches) by damped Newton."""
    x = np.array(x0, dtype=float)
    for _ in range(_MAX_NEWTON):
        r = residual(x)
        if np.all(np.abs(r) <= _STRESS_RTOL * scale):
            return x
        h = _SLOPE_STEP * x
        slope = (residual(x + h) - residual(x - h)) / (2.0 * h)
        step = np.where(slope > 0, -r / np.where(slope > 0, slope, 1.0), 0.0)
        x_new = x + step
        x = np.where(x_new > 0.1 * x, x_new, 0.5 * x)  # keep stretches positive
        x = np.where(slope > 0, x, x * np.where(r > 0, 0.9, 1.1))  # no slope: bisect-like nudge
    raise SolverError(f"{what}: Newton did not converge in {_MAX_NEWTON} steps (max |residual| = {np.max(np.abs(residual(x))):.3g} MPa)")


def plane_stress_thickness_stretch(material: Material, F2) -> np.ndarray:
    """Thickness stretch λ3 making S33 = 0 for the in-plane ``F2`` (..., 2, 2); shape ``(...)``.

    Linear elastic (St Venant–Kirchhoff): closed form E33 = −λ(E11 + E22)/(λ + 2μ).
    Hyperelastic: Newton from the small-strain guess λ3 = det(F2)^(−ν0/(1−ν0)).
    """
    F2 = np.asarray(F2, dtype=float)
    if F2.shape[-2:] != (2, 2):
        raise InputError(f"plane-stress F has shape {F2.shape}; valid: (..., 2, 2)")
    det2 = np.linalg.det(F2)
    if np.any(~(det2 > 0)):
        raise InputError(f"det F = {np.ravel(det2[~(det2 > 0)])[0]:g} must be > 0 (in-plane deformation inverts)")
    if isinstance(material, LinearElastic):
        lam, mu = _lame(material)
        C2 = np.swapaxes(F2, -1, -2) @ F2
        e_in = 0.5 * (np.trace(C2, axis1=-2, axis2=-1) - 2.0)
        stretch2 = 1.0 - 2.0 * lam * e_in / (lam + 2.0 * mu)
        if np.any(stretch2 <= 0):
            raise InputError("in-plane stretch too large for St Venant–Kirchhoff plane stress (no real thickness)")
        return np.sqrt(stretch2)
    nu = material.nu0
    guess = det2 ** (-nu / (1.0 - nu))
    return _newton(lambda l3: _piola3(material, _embed(F2, l3))[..., 2, 2], guess, material.K0_MPa, "plane stress S33 = 0")


def plane_stress_first_piola(material: Material, F2) -> np.ndarray:
    """In-plane first Piola–Kirchhoff stress (..., 2, 2), MPa, in plane stress (S33 = 0 solved).

    Cross-check (CalculiX periodic DM60 cell, ``shared/reference/calculix.md``):
    F = diag(1, 0.9) gives P11 = −0.167097 MPa, P22 = −0.385650 MPa.
    """
    F2 = np.asarray(F2, dtype=float)
    lam3 = plane_stress_thickness_stretch(material, F2)
    return _piola3(material, _embed(F2, lam3))[..., :2, :2]


def _uniaxial_F2(lam1: np.ndarray, lam2: np.ndarray) -> np.ndarray:
    F2 = np.zeros(np.shape(lam1) + (2, 2))
    F2[..., 0, 0] = lam1
    F2[..., 1, 1] = lam2
    return F2


def uniaxial_stretches(material: Material, strains) -> tuple[np.ndarray, np.ndarray]:
    """Lateral and thickness stretches (λ2, λ3) in uniaxial plane stress, each of ``strains``' shape.

    ``strains``: engineering strain ε along axis 1 (λ1 = 1 + ε; compression < 0).
    λ2 solves P22 = 0 with λ3 from S33 = 0 at each step; isotropy makes λ2 = λ3.
    """
    eps = np.asarray(strains, dtype=float)
    if np.any(~np.isfinite(eps)) or np.any(eps <= -1.0):
        raise InputError("strains must be finite engineering strains > -1 (λ1 = 1 + ε > 0)")
    lam1 = 1.0 + eps
    nu = material.nu0

    def p22(lam2):
        return plane_stress_first_piola(material, _uniaxial_F2(lam1, lam2))[..., 1, 1]

    lam2 = _newton(p22, lam1 ** (-nu), material.K0_MPa, "uniaxial plane stress P22 = 0")
    return lam2, plane_stress_thickness_stretch(material, _uniaxial_F2(lam1, lam2))


def uniaxial_plane_stress(material: Material, strains) -> np.ndarray:
    """Nominal (first Piola) stress P11, MPa, for uniaxial stress in plane stress.

    ``strains``: engineering strain ε along axis 1 (compression < 0), any shape; the
    result has the same shape and sign (negative in compression).  Both lateral
    stresses (P22 and P33) vanish.  The slope at ε = 0 is E0 (``material.E0_MPa``).
    """
    eps = np.asarray(strains, dtype=float)
    lam2, _ = uniaxial_stretches(material, eps)
    return plane_stress_first_piola(material, _uniaxial_F2(1.0 + eps, lam2))[..., 0, 0]
