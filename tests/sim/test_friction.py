"""Friction (effect ``friction``): the lagged Coulomb potential's derivatives, its Coulomb
bound, its μ → 0 limit and its effect on the paper's cell."""

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from granular_cli.documents import SceneResolution
from granular_cli.geometry.design import make_design
from granular_cli.geometry.loading import applied_gradient
from granular_cli.materials import shipped_material
from granular_cli.sim import build_system, scene_from_design, simulate
from granular_cli.sim.friction import huber
from granular_cli.sim.kernels import turn_sweeps

SOFT, HARD = shipped_material("DM60"), shipped_material("VeroWhite")


def _anchored(mu=0.3, samples=0):
    """A crowded cell (every contact kind pressing) with friction anchored there; ``samples``
    arc points per soft boundary segment against the hard discs."""
    sc = scene_from_design(make_design(), SOFT, HARD, strain=-0.3, mu=mu,
                           resolution=SceneResolution(contact_samples=samples))
    system, x = build_system(sc)
    L = system.layout
    F = applied_gradient(30.0, -0.45)
    X = x.copy()
    x[: L.n_geometric] = X[: L.n_geometric] @ F.T
    for b in range(L.n_soft):
        idx = L.body_nodes(b)
        x[idx] = x[idx[0]] + 0.99 * (X[idx] - X[idx[0]])
    x[: L.n_geometric] += 0.01 * np.random.default_rng(0).standard_normal((L.n_geometric, 2))
    system.F_bar = F
    system.refresh(x)
    system.anchor(x, F)
    friction = next(p for p in system.pieces if p.name == "friction")
    return system, friction, x, F


def test_friction_is_an_effect_and_hard_discs_turn():
    sc = scene_from_design(make_design(), SOFT, HARD, strain=-0.3, mu=0.1)
    system, x = build_system(sc)
    assert "friction" in simulate(sc.model_copy(update={"loading": sc.loading.model_copy(update={"path": (-0.02,)})})).effects
    L = system.layout
    assert L.rotations and L.n_points == L.n_soft_nodes + 2 * L.n_hard
    assert not build_system(scene_from_design(make_design(), SOFT, HARD, strain=-0.3))[0].layout.rotations


@pytest.mark.parametrize("scale", [4e-3, 0.05])          # stuck and slipping; mostly slipping
def test_friction_derivatives_match_finite_differences(scale):
    system, friction, x0, F = _anchored()
    c = friction.c
    assert len(c.lam) > 20 and (c.rot[c.v != 0] >= 0).all()   # node–disc and disc–disc contacts turn discs
    n = x0.size
    rng = np.random.default_rng(2)
    x = x0 + scale * rng.standard_normal(x0.shape)
    x[system.layout.rotation_points(), 1] = 0.0
    u = friction.slip(x, F)
    stick = np.abs(u) <= friction.eps
    assert 0 < stick.sum() < len(u) or scale > 0.01     # both regimes at the small scale
    ev = friction.evaluate(x, F, 2)
    v = rng.standard_normal(n)
    h = 1e-7
    up = friction.evaluate((x.ravel() + h * v).reshape(-1, 2), F, 1)
    dn = friction.evaluate((x.ravel() - h * v).reshape(-1, 2), F, 1)
    # central differences of a C¹, piecewise-quadratic function: exact up to rounding
    assert (up.energy - dn.energy) / (2 * h) == pytest.approx(ev.grad @ v, rel=1e-6)
    if ev.hess is not None:
        H = sp.csr_matrix((ev.hess[2], (ev.hess[0], ev.hess[1])), shape=(n, n))
        assert abs(H - H.T).max() <= 1e-12 * abs(H).max()           # symmetric up to summation rounding
        Hv = H @ v
        assert np.linalg.norm((up.grad - dn.grad) / (2 * h) - Hv) < 1e-5 * np.linalg.norm(Hv)
        assert np.linalg.eigvalsh(H.toarray()[np.ix_(*[np.unique(ev.hess[0])] * 2)]).min() > -1e-9  # convex
    dF = 1e-7 * np.array([[0.3, -0.2], [0.1, 0.4]])
    dW = (friction.evaluate(x, F + dF, 1).energy - friction.evaluate(x, F - dF, 1).energy) / 2
    assert dW == pytest.approx(np.sum(ev.dW_dF * dF), rel=1e-5, abs=1e-14)


def test_slipping_contacts_carry_exactly_the_coulomb_force():
    system, friction, x0, F = _anchored(mu=0.25)
    x = x0 + 0.5 * np.random.default_rng(3).standard_normal(x0.shape)   # slip ≫ ε everywhere
    u = friction.slip(x, F)
    c = friction.c
    assert np.all(np.abs(u) > friction.eps)
    ev = friction.evaluate(x, F, 2)
    assert ev.energy == pytest.approx(np.sum(c.mu * c.lam * (np.abs(u) - 0.5 * friction.eps)), rel=1e-12)
    assert ev.hess is None                                   # no stick stiffness once slipping
    H, dH, d2H = huber(np.array([-2.0, -1.0, 0.0, 0.5, 1.0, 3.0]), 1.0)
    np.testing.assert_allclose(dH, [-1.0, -1.0, 0.0, 0.5, 1.0, 1.0])   # |force| ≤ μλ, = μλ in slip
    np.testing.assert_allclose(H, [1.5, 0.5, 0.0, 0.125, 0.5, 2.5])   # C¹ at |u| = ε


def test_mu_to_zero_is_frictionless_and_friction_stiffens_the_cell():
    def run(mu):                   # one increment for all (the default is finer with friction)
        sc = scene_from_design(make_design(), SOFT, HARD, strain=-0.1, mu=mu, d_strain=0.01,
                               resolution=SceneResolution(rings=6))
        return simulate(sc)

    r0, tiny, r1 = run(0.0), run(1e-9), run(0.1)
    assert r0.converged.all() and tiny.converged.all() and r1.converged.all()
    # μ = 1e-9: forces differ by 1e-9 μλ, far inside the Newton tolerance (1e-6 G0 h)
    np.testing.assert_allclose(tiny.stress_MPa, r0.stress_MPa, rtol=1e-4, atol=1e-7)
    # sliding at the contacts costs work: the stress is higher from the first increments on
    assert np.all(r1.stress_MPa[2:] < r0.stress_MPa[2:])
    for hist in r1.energy_histories:                        # Newton lowers E + D in every increment
        for e in hist:
            assert np.all(np.diff(e) <= 1e-12 * max(1.0, abs(e[0])))


def _hard_pair_distance(centroids, kinds, L):
    """Smallest centre distance between the two hard discs of a 1×1 cell over lattice images."""
    h = np.asarray(centroids)[[k == "S" for k in kinds]]
    return min(np.linalg.norm(h[0] - h[1] - L @ np.array([i, j])) for i in range(-2, 3) for j in range(-2, 3))


def test_friction_cell_pairs_like_calculix_with_the_same_mu(tmp_path):
    """The paper's cell with μ = 0.1 in the built-in simulator and in CalculiX (1.2 mm mesh, ≈ 10 s):
    both pair the hard discs by ε = −0.2 and agree on σ_eng(−0.2) to 20 % — the 1.2 mm mesh is itself
    ≈ 12 % softer than the 0.6 mm one there (docs/sim.md), the built-in is within 2 % of the latter."""
    from granular_cli.decks import run_unit_cell

    design = make_design()
    ccx = run_unit_cell(design, workdir=tmp_path, cells=(1, 1), mesh_mm=1.2, strain=-0.2, mu=0.1, timeout_s=240)
    assert ccx.converged, ccx.message
    r = simulate(scene_from_design(design, SOFT, HARD, strain=-0.2, mu=0.1))
    assert r.converged.all()
    L0 = np.column_stack([design.initial_cell.a1, design.initial_cell.a2])
    F = applied_gradient(design.theta_deg, float(ccx.centroid_strain[-1]))
    two_r = 2.0 * design.small_radius_mm
    assert _hard_pair_distance(ccx.centroids[-1], ccx.kinds, F @ L0) <= 1.02 * two_r     # CalculiX: a dimer
    assert r.order_parameter[-1] == 1.0 and r.min_hard_gap_mm[-1] <= 0.0              # built-in: dimers
    assert r.stress_MPa[-1] == pytest.approx(float(ccx.stress_MPa[-1]), rel=0.2)


@pytest.mark.parametrize("samples", [0, 2])
@pytest.mark.parametrize("delta", [1e-3, 1e-4])
def test_rigid_motions_do_not_slip(delta, samples):
    """Translating everything, or turning everything (positions, cell and every hard disc) by δ,
    slides no node–disc or disc–disc contact: slip 0 for a translation, O(δ²) for a rotation — a
    check of the sign and lever of every rotation term, in a crowded state with deep overlaps.
    (A node pressed a depth g into a soft segment slips by δ·g under such a rotation: the lagged
    segment point is on the boundary, not under the node — ≤ 1e-4 mm at the working penetration.)
    With arc samples each slips as the chord point under it, with that point's lever."""
    from granular_cli.sim.friction import Friction

    system, _, x0, F = _anchored(samples=samples)
    disc_pieces = [p for p in system.pieces if type(p).__name__ in ("NodeCircleContact", "HardHardContact")]
    friction = Friction(system.space, [(p, 0.3) for p in disc_pieces], eps=0.01)
    friction.anchor(x0, F)
    assert (friction.c.v != 0).sum() > 20
    # with samples, some pressing contacts are samples (two nodes with chord weights in slots 0 and 1)
    nc = next(p for p in disc_pieces if type(p).__name__ == "NodeCircleContact")
    n_sampled = int((nc.frictional_contacts(x0, F).w[:, 1] != 0).sum())
    assert (n_sampled > 10) if samples else (n_sampled == 0)
    L = system.layout
    rot = L.rotation_points()
    x = x0.copy()
    x[: L.n_geometric] += np.array([0.3, -0.2])
    assert np.abs(friction.slip(x, F)).max() < 1e-12
    c, s = np.cos(delta), np.sin(delta)
    R = np.array([[c, -s], [s, c]])
    x = x0.copy()
    x[: L.n_geometric] = x0[: L.n_geometric] @ R.T
    x[rot, 0] = x0[rot, 0] + L.hard_radii * delta          # arc length r·δ turned by each disc
    # second order: |u| ≤ d·δ²/2 with d ≤ 10 mm the lever; a sign or lever error would be O(δ·r)
    assert np.abs(friction.slip(x, R @ F)).max() < 10.0 * delta**2


def _turn_energy(u, rot, v, scale, eps, delta):
    """D = Σ scale H_ε(u + Σ_j v_j δ[rot_j]) for turn changes δ (numpy, the definition)."""
    return float(scale @ huber(u + np.sum(v * delta[rot], axis=1), eps)[0])


def _scan_minimum(u, rot, v, scale, eps, delta, p):
    """The lowest D along turn p (the others held at delta): a dense scan, spacing 1e-3 ε."""
    scan = np.linspace(-20 * eps, 20 * eps, 40001)
    trial = np.repeat(delta[None, :], len(scan), axis=0)
    trial[:, p] += scan
    return float(np.min(huber(u + np.sum(v * trial[:, rot], axis=2), eps)[0] @ scale))


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(1, 12), st.integers(1, 4), st.booleans())
def test_turn_sweeps_set_each_turn_to_its_exact_minimum(seed, k, n_turns, coupled):
    """Random contacts on 1–4 turns.  Each turn set in a sweep is at the exact minimum of D
    along it with the others held — checked on the last turn of the sweep against a dense
    scan (spacing 1e-3 ε): no scanned point is lower, up to 1e-6 relative for rounding (an exact
    minimum cannot be beaten; a root found a scan step off would lose (scale/2ε)(1e-3 ε)² ≈ 1e-7
    relative, and a wrong interpolation or slot far more).  Uncoupled turns (each contact turns one disc) reach the joint minimum in one sweep:
    every turn passes the scan.  Coupled ones (a hard–hard contact turns two discs; both slots
    on one turn — a disc against its own image — included) are a Gauss–Seidel iteration:
    D never rises from one sweep count to the next."""
    rng = np.random.default_rng(seed)
    eps = 0.02
    n_points = n_turns + 3                               # turns at points 3 …; points 0–2 have none
    rot = rng.integers(3, n_points, size=(k, 2))
    v = rng.uniform(-1.0, 1.0, size=(k, 2)) * (rng.random((k, 2)) < (0.7 if coupled else 0.0))
    v[:, 0] = rng.uniform(0.1, 1.0, size=k) * rng.choice([-1.0, 1.0], size=k)
    u = rng.normal(0.0, 5 * eps, size=k)
    scale = rng.uniform(0.1, 2.0, size=k)
    energies = []
    for sweeps in (1, 2, 3):
        delta = turn_sweeps(u, rot, v, scale, eps, n_points, sweeps, 0.0)
        assert np.all(delta[:3] == 0.0)                  # only the turns move
        energies.append(_turn_energy(u, rot, v, scale, eps, delta))
        turns = np.unique(rot[v != 0.0])
        for p in (turns if not coupled else turns[-1:]):
            lowest = _scan_minimum(u, rot, v, scale, eps, delta, p)
            assert energies[-1] <= lowest + 1e-6 * max(energies[-1], 1e-12) + 1e-12
    before = _turn_energy(u, rot, v, scale, eps, np.zeros(n_points))
    assert energies[0] <= before * (1 + 1e-12) + 1e-15
    assert all(b <= a * (1 + 1e-12) + 1e-15 for a, b in zip(energies, energies[1:]))


@pytest.mark.parametrize("tilt", [0.0, 1e-15, 1e-13])
def test_a_flat_stretch_leaves_the_turn_where_it_is(tilt):
    """Two contacts slipping in opposite senses with equal force (up to rounding, ``tilt``): D is
    flat along the turn between their stick zones, every point of the stretch a minimum, and the
    sweep takes the one nearest δ = 0 — the turn does not move (it used to jump to the stretch's
    edge, onto a stick–slip kink, when the two forces differed in the last bits)."""
    eps = 0.02
    u = np.array([-0.5, 0.5])                              # both far beyond the stick width
    rot = np.array([[3, 3], [3, 3]])
    v = np.array([[1.0, 0.0], [1.0, 0.0]])
    scale = np.array([1.0, 1.0 + tilt])
    delta = turn_sweeps(u, rot, v, scale, eps, 4, 4, 0.0)
    assert np.all(delta == 0.0)
    # both slipping the same way: the turn moves back to the near edge of the stretch where the two
    # forces balance in opposite slip, δ = −(0.5 + ε), and no further
    moved = turn_sweeps(np.array([0.5, 0.7]), rot, v, scale, eps, 4, 4, 0.0)
    assert moved[3] == pytest.approx(-(0.5 + eps), abs=1e-12)


def test_relaxed_turns_lower_the_total_energy_and_move_nothing_else():
    """On the crowded, anchored cell: relax_turns changes only the rotation points' x, and the
    whole system's energy (every piece) does not rise — the turns enter only friction."""
    system, friction, x0, F = _anchored(mu=0.3)
    L = system.layout
    x = x0.copy()
    x[L.rotation_points(), 0] += 0.05 * np.random.default_rng(5).standard_normal(L.n_hard)
    xr = friction.relax_turns(x, F)
    assert xr is not None
    moved = np.any(xr != x, axis=1)
    assert set(np.flatnonzero(moved)) <= set(L.rotation_points()) and np.all(xr[:, 1] == x[:, 1])
    assert system.energy(xr.ravel(), 1)[0] < system.energy(x.ravel(), 1)[0]
    assert friction.relax_turns(xr, F) is None          # relaxed again, no turn moves more than 1e-3 ε


def test_friction_passes_give_the_increments_own_contacts_friction_and_converge():
    """SceneResolution.friction_passes: the first increment, from the stress-free start, lags
    no contacts (its σ is the frictionless one, exactly); a pass re-solves it with the
    friction lagged from its own end, so its contacts now rub (measured: σ_eng(−0.02)
    −0.01177 → −0.01287 MPa); more passes converge — the fixed point contracts (3 passes move
    σ by under a fifth of what the first did; measured 5 %) — and every solve's energy falls."""
    d = make_design()

    def run(mu, passes):
        sc = scene_from_design(d, SOFT, HARD, strain=-0.04, d_strain=0.02, mu=mu,
                               resolution=SceneResolution(friction_passes=passes))
        return simulate(sc)

    free, lagged, one, three = run(0.0, 0), run(0.1, 0), run(0.1, 1), run(0.1, 3)
    assert lagged.stress_MPa[0] == pytest.approx(free.stress_MPa[0], rel=1e-12)     # same path, no friction
    assert one.stress_MPa[0] < 1.03 * free.stress_MPa[0]                            # compression: more negative
    step1 = abs(one.stress_MPa - lagged.stress_MPa).max()
    assert abs(three.stress_MPa - one.stress_MPa).max() < 0.2 * step1
    for r in (one, three):
        assert r.converged.all() and not r.warnings
        for solves in r.energy_histories:
            assert len(solves) >= 2                                 # the increment's solve and its pass(es)
            assert all(np.all(np.diff(h) <= 1e-12 * max(1.0, abs(h[0]))) for h in solves)


def test_a_failed_friction_pass_is_dropped_and_its_lag_restored():
    """_friction_passes: a pass whose solve fails leaves the state and the friction lag as they
    were before it (the very arrays, not a lag rebuilt from candidate lists the pass moved), and
    says so; a successful pass lags the friction from the increment's solution."""
    from granular_cli.sim.friction import Friction
    from granular_cli.sim.simulate import _friction_passes

    sc = scene_from_design(make_design(), SOFT, HARD, strain=-0.02, d_strain=0.02, mu=0.1)
    r = simulate(sc)
    eps, x1, F1 = r.frames[-1]
    system, x0 = build_system(sc)
    F0 = np.eye(2)
    system.F_bar = F1
    system.refresh(x1)
    friction = next(p for p in system.pieces if isinstance(p, Friction))
    system.anchor(x0, F0, at_rest=True)
    before = friction.lagged()
    x, its, hists, note = _friction_passes(system, 2, x0, F0, x1, F1, lambda xs: (xs + 1.0, False, 3, np.zeros(4)))
    assert x is x1 and its == 3 and len(hists) == 1 and "did not converge" in note
    assert all(a is b for a, b in zip(friction.lagged(), before))
    x, its, hists, note = _friction_passes(system, 1, x0, F0, x1, F1, lambda xs: (xs, True, 0, np.zeros(1)))
    assert note is None and its == 0 and len(friction.lagged()[0].lam) > 0      # contacts lagged from x1


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), scale=st.sampled_from([1e-3, 4e-3, 0.05]), order=st.sampled_from([1, 2]))
def test_compiled_friction_loop_is_the_numpy_model(seed, scale, order):
    """Friction.evaluate (kernels.friction_loop) against Friction.reference_evaluate (numpy):
    work, gradient, Hessian and virial on perturbed anchored states — sticking, slipping and
    both — to summation rounding (1e-12 relative)."""
    system, friction, x0, F = _anchored()
    rng = np.random.default_rng(seed)
    x = x0 + scale * rng.standard_normal(x0.shape)
    x[system.layout.rotation_points(), 1] = 0.0
    np.testing.assert_allclose(friction.slip(x, F), friction.reference_slip(x, F), rtol=1e-12, atol=1e-15)
    a, b = friction.evaluate(x, F, order), friction.reference_evaluate(x, F, order)
    assert a.energy == pytest.approx(b.energy, rel=1e-12)
    np.testing.assert_allclose(a.grad, b.grad, rtol=1e-12, atol=1e-12 * np.abs(b.grad).max())
    np.testing.assert_allclose(a.dW_dF, b.dW_dF, rtol=1e-12, atol=1e-12 * max(np.abs(b.dW_dF).max(), 1e-300))
    assert (a.hess is None) == (b.hess is None)
    if a.hess is not None:
        n = x0.size
        Ha = sp.csr_matrix((a.hess[2], (a.hess[0], a.hess[1])), shape=(n, n)).toarray()
        Hb = sp.csr_matrix((b.hess[2], (b.hess[0], b.hess[1])), shape=(n, n)).toarray()
        np.testing.assert_allclose(Ha, Hb, rtol=1e-12, atol=1e-12 * np.abs(Hb).max())


def test_contact_hessians_are_kept_from_the_gradients_evaluation_until_the_energy_changes():
    """System keeps the Evaluations of the pieces whose Hessian costs nothing beyond their
    gradient (contacts, walls, friction: ``hessian_with_gradient``) at the last two points it
    evaluated: the Newton step's order-2 call at a line search's accepted point reuses them —
    the values an evaluation there gives afresh — and after a friction lag set or restored, a
    refresh of the lists or another F̄ it evaluates them again."""
    system, friction, y, F = _anchored(mu=0.3)
    kept = [i for i, p in enumerate(system.pieces) if getattr(p, "hessian_with_gradient", False)]
    fi = system.pieces.index(friction)
    assert fi in kept and len(kept) >= 3
    x = y + 1e-3 * np.random.default_rng(1).standard_normal(y.shape)       # slipped from the lag at y
    first = system.evaluate(x, 1)
    system.evaluate(y, 1)                                   # the last two points: x, then y
    again = system.evaluate(x, 2)
    assert all(again[i] is first[i] for i in kept)
    for i in kept:
        fresh = system.pieces[i].evaluate(x, F, 2)
        assert fresh.energy == first[i].energy and np.array_equal(fresh.grad, first[i].grad)
        assert (fresh.hess is None) == (first[i].hess is None)
        if fresh.hess is not None:
            assert all(np.array_equal(a, b) for a, b in zip(fresh.hess, first[i].hess))
    assert first[fi].energy > 0.0                           # slipped: a lag anchored at x changes it
    lag = friction.lagged()
    friction.anchor(x, F)                                   # straight on the piece, as a friction pass does
    moved = system.evaluate(x, 2)
    assert moved[fi] is not first[fi] and moved[fi].energy != first[fi].energy
    friction.restore(lag)
    back = system.evaluate(x, 2)
    assert back[fi] is not moved[fi] and back[fi].energy == first[fi].energy
    before = system.evaluate(x, 1)
    system.refresh(x)
    assert all(system.evaluate(x, 2)[i] is not before[i] for i in kept)
    before = system.evaluate(x, 1)
    system.F_bar = applied_gradient(30.0, -0.44)
    assert all(system.evaluate(x, 2)[i] is not before[i] for i in kept)
