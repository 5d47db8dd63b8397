"""Effect ``deformable-hard``: hard discs meshed and elastic, below the rigid ratio or on request."""

from __future__ import annotations

import numpy as np
import pytest

from granular_cli.fabrication import make_specimen
from granular_cli.geometry.design import make_design
from granular_cli.materials import shipped_material
from granular_cli.sim import derive_effects, scene_from_design, scene_from_specimen, simulate
from granular_cli.sim.accuracy import line_contact_force
from granular_cli.sim.effects import RIGID_RATIO, UnsupportedEffectError, plane_stress_material
from granular_cli.sim.simulate import build_system

DM60, VERO = shipped_material("DM60"), shipped_material("VeroWhite")


def _hard(E: float, nu: float = 0.4):
    """VeroWhite's record with another modulus (a stiff elastomer or a soft plastic)."""
    return VERO.model_copy(update={"name": f"hard-E{E:g}", "E_MPa": E, "nu": nu})


def _cell(hard, strain=-0.2, mu=0.0, mode="auto", rings=8):
    from granular_cli.documents import SceneResolution

    return scene_from_design(make_design(), DM60, hard, strain=strain, mu=mu, resolution=SceneResolution(rings=rings),
                             hard_particles=mode)


def test_the_effect_follows_the_stiffness_ratio_or_the_request():
    assert "rigid-hard" in derive_effects(_cell(VERO))
    assert "deformable-hard" in derive_effects(_cell(VERO, mode="deformable"))
    E_soft = 2.485                                 # DM60's small-strain modulus, MPa (the database's E0)
    assert "deformable-hard" in derive_effects(_cell(_hard(0.99 * RIGID_RATIO * E_soft)))
    assert "rigid-hard" in derive_effects(_cell(_hard(1.01 * RIGID_RATIO * E_soft)))
    # incompressible: no plane-stress kernel for it — a scene cannot hold it (its material is checked
    # as the database checks one), and derive_effects refuses one made without that check
    with pytest.raises(ValueError, match=r"nu = 0.5 is outside \(-1, 0.5\)"):
        _cell(_hard(25.0, nu=0.5))
    sc = _cell(_hard(25.0))
    unchecked = sc.model_copy(update={"hard_material": sc.hard_material.model_copy(update={"nu": 0.5})})
    with pytest.raises(UnsupportedEffectError, match="ν = 0.5"):
        derive_effects(unchecked)
    from granular_cli.errors import InputError

    with pytest.raises(InputError, match="hard_particles = 'rigid'; valid: auto, deformable"):
        _cell(VERO, mode="rigid")


@pytest.mark.parametrize("E, nu", [(25.0, 0.4), (2000.0, 0.3), (10.0, 0.0)])
def test_a_linear_elastic_disc_gets_its_small_strain_moduli(E, nu):
    """plane_stress_material of a linear-elastic record: simple shear P12 = G γ and equibiaxial
    plane stress P11 = E/(1 − ν) δ at γ = δ = 1e-5 (tolerance 1e-3 relative: the second-order
    terms are O(δ))."""
    m = plane_stress_material(scene_from_design(make_design(), DM60, _hard(E, nu)).hard_material, "hard")
    G = E / (2.0 * (1.0 + nu))
    g = 1e-5
    _, P, _, _ = m.response(np.array([[[1.0, g], [0.0, 1.0]]]), order=1)
    assert P[0, 0, 1] == pytest.approx(G * g, rel=1e-3)
    _, P, _, _ = m.response(np.array([np.eye(2) * (1.0 + g)]), order=1)
    assert P[0, 0, 0] == pytest.approx(E / (1.0 - nu) * g, rel=1e-3)


def test_meshed_hard_discs_are_soft_bodies_in_their_own_material():
    system, x = build_system(_cell(_hard(25.0)))
    L = system.layout
    assert L.n_hard == 0 and L.hard_bodies == 2 and L.n_soft == 3       # the paper's cell: 1 soft, 2 hard discs
    names = [p.name for p in system.pieces]
    assert names.count("soft-hyperelastic") == 1 and names.count("deformable-hard") == 1
    assert "contact" in names and len(names) == 3                        # soft contact only: no rigid circles
    radii = L.hard_disc_radii
    np.testing.assert_allclose(np.linalg.norm(x[L.boundary_nodes()[1]] - x[L.centre_nodes()[1]], axis=1),
                               radii[0], rtol=1e-12)                     # the ring on the radius (jitter: rigid)


def test_a_meshed_hard_disc_as_stiff_as_verowhite_behaves_like_the_rigid_one():
    """The rigid model is the limit of the meshed one: VeroWhite meshed against rigid, to −0.2 —
    the same outcome (pairing, first touch within one increment) and σ_eng(−0.2) within 10 %
    (measured +6.1 %, the meshed disc stiffer: its 48-gon against the soft nodes, with its
    nodes pressing into the soft segments too, sinks less than the exact circle between soft
    nodes; CalculiX's deformable VeroWhite at 0.6 mm gives −0.271 MPa, the rigid −0.274, the
    meshed −0.290)."""
    rigid, meshed = simulate(_cell(VERO)), simulate(_cell(VERO, mode="deformable"))
    assert meshed.converged.all() and "deformable-hard" in meshed.effects
    assert meshed.transformed == rigid.transformed
    assert abs(meshed.first_touch_strain() - rigid.first_touch_strain()) <= 0.0101
    assert meshed.stress_MPa[-1] == pytest.approx(rigid.stress_MPa[-1], rel=0.10)


def test_softer_hard_discs_carry_less_and_deform():
    """A hard material 10x stiffer than DM60 (E = 25 MPa): every increment converged, the
    energy non-increasing within each, and the cell softer after the hard discs touch than
    with rigid ones (the discs flatten where they press)."""
    rigid, soft = simulate(_cell(VERO, strain=-0.25)), simulate(_cell(_hard(25.0), strain=-0.25))
    assert soft.converged.all() and np.all(np.isfinite(soft.stress_MPa))
    for hist in soft.energy_histories:                 # each increment's solves (a cut-back has several)
        for h in hist:
            assert np.all(np.diff(h) <= 1e-12 * max(1.0, abs(h[0])))
    assert abs(soft.stress_MPa[-1]) < abs(rigid.stress_MPa[-1])
    assert soft.timings["deformable-hard"] > 0.0


def test_a_fixture_with_meshed_hard_discs_runs():
    """A 2x1 specimen in its fixture with meshed hard discs (and wall friction) to ε = −0.03."""
    spec = make_specimen(make_design(), (2, 1))
    sc = scene_from_specimen(spec, DM60, _hard(25.0), strain=-0.03, d_strain=0.01, mu=0.1)
    r = simulate(sc)
    assert "deformable-hard" in r.effects and "walls" in r.effects and "friction" in r.effects
    assert r.converged.all() and np.all(np.isfinite(r.stress_MPa)) and r.stress_MPa[-1] < 0
    assert r.layout.hard_bodies == sum(d.kind == "S" for d in sc.discs)


def test_a_meshed_hard_disc_between_two_plates_follows_the_line_contact_compliance():
    """A meshed hard disc (E = 25 MPa, ν = 0.4, R = 6 mm) alone between rigid frictionless
    plates: the plate force against Johnson's plane-stress line contact (Contact Mechanics
    §5.6, as the soft disc's test in test_fixture.py), δ = (2f/πE)(2 ln(4R/a) − 1) with
    a = √(4fR/πE) — with the hard material's E, so a wrong modulus in the hard disc's
    kernel shows as a factor.  Tolerance 15 % on f at a given δ, as for the soft disc."""
    from granular_cli.documents import DiscDoc, Scene, SceneLoading, SceneResolution
    from granular_cli.sim.scene import scene_material

    R, E = 6.0, 25.0
    sc = Scene(geometry="fixture", a1=(4 * R, 0.0), a2=(0.0, 2 * R), discs=(DiscDoc(kind="S", x=2 * R, y=R, radius=R),),
               thickness_mm=1.0, soft_material=scene_material(DM60), hard_material=scene_material(_hard(E)),
               loading=SceneLoading(theta_deg=90.0, path=(-0.02,), d_strain=0.005),
               resolution=SceneResolution(rings=8, max_iterations=200), snapshot_every=1)
    r = simulate(sc)
    assert "deformable-hard" in r.effects and r.converged.all()
    force = -r.stress_MPa * 4 * R
    assert np.all(force > 0) and np.all(np.diff(force) > 0)
    for eps, f in zip(r.strain, force):
        johnson = line_contact_force(-eps * 2 * R, R, E)
        assert f == pytest.approx(johnson, rel=0.15), (eps, f, johnson)


def test_contact_stiffness_of_meshed_hard_nodes_scales_with_their_modulus_up_to_the_rigid_cap():
    from granular_cli.sim.contacts import node_stiffness
    from granular_cli.sim.effects import soft_shear_modulus

    for E, nu in ((10.0, 0.4), (2000.0, 0.4)):
        sc = _cell(_hard(E, nu))  if E < 100 else _cell(VERO, mode="deformable")
        system, _ = build_system(sc)
        L, res = system.layout, sc.resolution
        k = node_stiffness(sc, L, res.penalty, res.penalty_hard)
        G0 = soft_shear_modulus(sc.soft_material)
        assert k.shape == (L.n_soft, len(L.mesh.boundary))
        np.testing.assert_allclose(k[: L.n_soft_bodies], res.penalty * G0, rtol=1e-12)
        expected = min(res.penalty * E / (2 * (1 + nu)), res.penalty_hard * G0)
        np.testing.assert_allclose(k[L.n_soft_bodies:], expected, rtol=1e-12)
    assert res.penalty * 2000.0 / 2.8 > res.penalty_hard * G0 > res.penalty * 10.0 / 2.8   # both branches seen


def test_at_the_rigid_ratio_the_hard_discs_compliance_costs_under_three_percent():
    """RIGID_RATIO's claim, measured: meshed hard discs just below the ratio (E = 0.998 × 100 ×
    E0_soft) against meshed VeroWhite — the same discretisation, so only the compliance
    differs — change σ_eng(−0.2) by less than 3 % (measured −1.8 %), and in the softer
    direction; at 10:1 by more (measured −15 %)."""
    E0 = 2.485
    stiff = simulate(_cell(VERO, mode="deformable")).stress_MPa[-1]
    at_ratio = simulate(_cell(_hard(0.998 * RIGID_RATIO * E0))).stress_MPa[-1]
    soft = simulate(_cell(_hard(10 * E0))).stress_MPa[-1]
    assert stiff < at_ratio < soft < 0                       # compressive, softer with softer discs
    assert abs(at_ratio / stiff - 1) < 0.03
    assert abs(soft / stiff - 1) > 0.1
