"""Constitutive laws against closed forms, finite differences and invariance.

Finite-difference tolerance: central differences with step h = 1e-6 have truncation
error ~h²|∂³U| (~1e-12 K) and round-off ~ε|U|/h (~1e-10 |U|); |P − P_fd| below
1e-6 (|P|max + G0 + K0·|J − 1|) leaves a wide margin yet fails for any wrong term (a
wrong factor is an O(1) relative error).
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from granular_cli.errors import InputError
from granular_cli.materials import (
    MooneyRivlin,
    NeoHookean,
    cauchy,
    energy,
    first_piola,
    plane_stress_first_piola,
    plane_stress_thickness_stretch,
    shipped_material,
    uniaxial_plane_stress,
    uniaxial_stretches,
)

DM60 = shipped_material("DM60")
VW = shipped_material("VeroWhite")
NH = NeoHookean(name="nh", C10_MPa=0.3, D1_per_MPa=0.2)
MATERIALS = [DM60, VW, NH, MooneyRivlin(name="neg", C10_MPa=0.5, C01_MPa=-0.1, D1_per_MPa=0.01)]
IDS = [m.name for m in MATERIALS]

near_identity = arrays(np.float64, (3, 3), elements=st.floats(-0.3, 0.3)).map(lambda a: np.eye(3) + a).filter(
    lambda F: np.linalg.det(F) > 0.3
)


def rotation(angles):
    a, b, c = angles
    rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    rx = np.array([[1, 0, 0], [0, np.cos(c), -np.sin(c)], [0, np.sin(c), np.cos(c)]])
    return rz @ ry @ rx


def test_calculix_plane_stress_cell():
    # shared/reference/calculix.md: periodic DM60 cell, F = diag(1, 0.9), plane stress
    P = plane_stress_first_piola(DM60, np.diag([1.0, 0.9]))
    assert P[1, 1] == pytest.approx(-0.385650, abs=6e-7)
    assert P[0, 0] == pytest.approx(-0.167097, abs=6e-7)
    assert abs(P[0, 1]) < 1e-14 and abs(P[1, 0]) < 1e-14


@pytest.mark.parametrize("m", MATERIALS, ids=IDS)
@settings(max_examples=40, deadline=None)
@given(F=near_identity)
def test_piola_is_derivative_of_energy(m, F):
    h = 1e-6
    P_fd = np.zeros((3, 3))
    for i in range(3):
        for j in range(3):
            dF = np.zeros((3, 3))
            dF[i, j] = h
            P_fd[i, j] = (energy(m, F + dF) - energy(m, F - dF)) / (2 * h)
    P = first_piola(m, F)
    scale = np.abs(P).max() + m.G0_MPa + m.K0_MPa * abs(np.linalg.det(F) - 1)
    assert np.abs(P - P_fd).max() <= 1e-6 * scale


@pytest.mark.parametrize("m", MATERIALS, ids=IDS)
@settings(max_examples=30, deadline=None)
@given(F=near_identity, angles=st.tuples(*[st.floats(-np.pi, np.pi)] * 3))
def test_objectivity_and_isotropy(m, F, angles):
    Q = rotation(angles)
    s = cauchy(m, F)
    assert energy(m, Q @ F) == pytest.approx(energy(m, F), rel=1e-9, abs=1e-12 * m.K0_MPa)
    assert energy(m, F @ Q) == pytest.approx(energy(m, F), rel=1e-9, abs=1e-12 * m.K0_MPa)  # isotropy
    tol = 1e-9 * (np.abs(s).max() + m.G0_MPa)
    assert np.abs(first_piola(m, Q @ F) - Q @ first_piola(m, F)).max() <= tol * np.abs(np.linalg.inv(F)).max() * 10
    assert np.abs(cauchy(m, Q @ F) - Q @ s @ Q.T).max() <= tol
    assert np.abs(s - s.T).max() <= tol  # balance of angular momentum


@pytest.mark.parametrize("m", MATERIALS, ids=IDS)
def test_cauchy_is_P_FT_over_J_batched(m):
    rng = np.random.default_rng(1)
    F = np.eye(3) + 0.2 * rng.uniform(-1, 1, (4, 5, 3, 3))
    P = first_piola(m, F)
    assert P.shape == (4, 5, 3, 3) and energy(m, F).shape == (4, 5)
    J = np.linalg.det(F)[..., None, None]
    assert np.allclose(cauchy(m, F), P @ np.swapaxes(F, -1, -2) / J, rtol=1e-13, atol=1e-13)
    # batch result equals one-by-one
    assert np.allclose(P[2, 3], first_piola(m, F[2, 3]), rtol=1e-14, atol=0)


@pytest.mark.parametrize("m", MATERIALS, ids=IDS)
def test_stress_free_at_identity_and_small_strain_moduli(m):
    assert energy(m, np.eye(3)) == pytest.approx(0, abs=1e-15)
    assert np.abs(first_piola(m, np.eye(3))).max() < 1e-12
    # σ ≈ 2 G0 dev ε + K0 tr ε I to first order: ties the G0_MPa/K0_MPa properties to the laws
    H = np.array([[0.3, 0.7, -0.2], [0.1, -0.5, 0.4], [0.6, 0.2, 0.9]])
    t = 1e-7
    eps = 0.5 * (H + H.T) * t
    lin = 2 * m.G0_MPa * (eps - np.trace(eps) / 3 * np.eye(3)) + m.K0_MPa * np.trace(eps) * np.eye(3)
    assert np.allclose(cauchy(m, np.eye(3) + t * H), lin, rtol=1e-5, atol=1e-5 * np.abs(lin).max())


@pytest.mark.parametrize("gamma", [0.05, 0.3, 1.0])
def test_mooney_rivlin_simple_shear_closed_form(gamma):
    F = np.eye(3)
    F[0, 1] = gamma
    s = cauchy(DM60, F)
    c10, c01 = DM60.C10_MPa, DM60.C01_MPa
    assert s[0, 1] == pytest.approx(2 * (c10 + c01) * gamma, rel=1e-12)
    assert s[0, 0] - s[2, 2] == pytest.approx(2 * c10 * gamma**2, rel=1e-10)
    assert s[1, 1] - s[2, 2] == pytest.approx(-2 * c01 * gamma**2, rel=1e-10)


def test_plane_strain_input_is_the_in_plane_block():
    F2 = np.array([[0.9, 0.1], [-0.05, 1.1]])
    F3 = np.eye(3)
    F3[:2, :2] = F2
    for m in MATERIALS:
        assert np.array_equal(first_piola(m, F2), first_piola(m, F3)[:2, :2])
        assert energy(m, F2) == energy(m, F3)


@pytest.mark.parametrize("m", MATERIALS, ids=IDS)
@settings(max_examples=30, deadline=None)
@given(F2=arrays(np.float64, (2, 2), elements=st.floats(-0.25, 0.25)).map(lambda a: np.eye(2) + a))
def test_plane_stress_solves_s33_zero(m, F2):
    if np.linalg.det(F2) < 0.5:
        return
    lam3 = plane_stress_thickness_stretch(m, F2)
    F3 = np.eye(3)
    F3[:2, :2] = F2
    F3[2, 2] = lam3
    assert abs(first_piola(m, F3)[2, 2]) <= 1e-10 * m.K0_MPa
    assert np.array_equal(plane_stress_first_piola(m, F2), first_piola(m, F3)[:2, :2])


def test_uniaxial_incompressible_limit_closed_form():
    # D1 → 0: P = 2(λ − λ⁻²)(C10 + C01/λ); compressibility corrections are O(G0/K0) = O(1e-6)
    m = MooneyRivlin(name="inc", C10_MPa=0.174, C01_MPa=0.243, D1_per_MPa=1e-6)
    eps = np.linspace(-0.3, 0.2, 11)
    lam = 1 + eps
    exact = 2 * (lam - lam**-2) * (m.C10_MPa + m.C01_MPa / lam)
    assert np.allclose(uniaxial_plane_stress(m, eps), exact, rtol=1e-5, atol=1e-9)
    lam2, lam3 = uniaxial_stretches(m, eps)
    assert np.allclose(lam2, lam**-0.5, rtol=1e-5)


def test_uniaxial_st_venant_kirchhoff_closed_form():
    # uniaxial S: E11 = S11/E, E22 = E33 = −ν E11 exactly (S linear in E), so P11 = λ E (λ² − 1)/2
    eps = np.linspace(-0.3, 0.0, 7)
    lam = 1 + eps
    assert np.allclose(uniaxial_plane_stress(VW, eps), lam * VW.E_MPa * (lam**2 - 1) / 2, rtol=1e-12, atol=1e-9)
    lam2, lam3 = uniaxial_stretches(VW, eps)
    assert np.allclose(lam2**2, 1 - 2 * VW.nu * (lam**2 - 1) / 2, rtol=1e-12)


@pytest.mark.parametrize("m", MATERIALS, ids=IDS)
def test_uniaxial_lateral_stresses_vanish_and_initial_slope_is_E0(m):
    eps = -np.linspace(0, 0.3, 31)
    P11 = uniaxial_plane_stress(m, eps)
    lam2, lam3 = uniaxial_stretches(m, eps)
    assert np.allclose(lam2, lam3, rtol=1e-9)  # isotropy: both lateral stretches equal
    F2 = np.zeros((31, 2, 2))
    F2[:, 0, 0], F2[:, 1, 1] = 1 + eps, lam2
    assert np.abs(plane_stress_first_piola(m, F2)[:, 1, 1]).max() <= 1e-10 * m.K0_MPa
    assert np.all(np.diff(P11) < 0)  # stiffer and stiffer in compression
    h = 1e-6
    slope = (uniaxial_plane_stress(m, h) - uniaxial_plane_stress(m, -h)) / (2 * h)
    assert slope == pytest.approx(m.E0_MPa, rel=1e-6)


def test_dm60_compression_curve_shape():
    # in the batch and one by one the same; 30 % compression of DM60 needs about 1.39 MPa
    eps = np.array([-0.1, -0.2, -0.3])
    P = uniaxial_plane_stress(DM60, eps)
    assert [float(uniaxial_plane_stress(DM60, e)) for e in eps] == pytest.approx(P.tolist(), rel=1e-12)
    assert P[-1] == pytest.approx(-1.3857, rel=1e-3)


def test_bad_inputs():
    with pytest.raises(InputError, match=r"det F = -1 must be > 0"):
        energy(DM60, np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(InputError, match=r"shape \(4,\); valid: \(\.\.\., 3, 3\) or \(\.\.\., 2, 2\)"):
        first_piola(DM60, np.ones(4))
    with pytest.raises(InputError, match="engineering strains > -1"):
        uniaxial_plane_stress(DM60, [-1.0])
