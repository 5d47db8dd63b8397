"""Energy pieces: gradients and Hessians are the derivatives of the energy; the
virial is ∂W/∂F̄; the disc mesh is conforming."""

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import example, given, settings
from hypothesis import strategies as st

from granular_cli.documents import SceneResolution
from granular_cli.geometry.design import make_design
from granular_cli.geometry.loading import applied_gradient
from granular_cli.materials import shipped_material
from granular_cli.sim import build_system, disc_mesh, scene_from_design
from granular_cli.sim.contact_laws import smooth_penalty


@pytest.mark.parametrize("rings", [1, 2, 5, 8])
def test_disc_mesh_is_conforming_and_ccw(rings):
    m = disc_mesh(1.0, rings)
    p = m.nodes[m.triangles]
    area = 0.5 * ((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1]))
    b = m.nodes[m.boundary]
    poly = 0.5 * np.sum(b[:, 0] * np.roll(b[:, 1], -1) - np.roll(b[:, 0], -1) * b[:, 1])
    assert area.min() > 0
    assert area.sum() == pytest.approx(poly, rel=1e-12)       # no overlap, no hole
    assert len(m.boundary) == 6 * rings and len(m.nodes) == 1 + 3 * rings * (rings + 1)


def test_smooth_penalty_is_c2():
    k, w = 3.0, 0.01
    g = np.array([-w - 1e-9, -w + 1e-9, -1e-12, 1e-12])
    e, de, d2 = smooth_penalty(g, k, w)
    assert d2[0] == pytest.approx(d2[1], rel=1e-6) and de[0] == pytest.approx(de[1], rel=1e-6)
    assert d2[2] == pytest.approx(0.0, abs=1e-8) and e[3] == de[3] == d2[3] == 0.0


def _crowded_state(samples=0):
    """Discs pushed into each other (every contact piece active), randomly jiggled; ``samples``
    arc points per soft boundary segment against the hard discs."""
    sc = scene_from_design(make_design(), shipped_material("DM60"), shipped_material("VeroWhite"), strain=-0.3,
                           resolution=SceneResolution(contact_samples=samples))
    system, x = build_system(sc)
    L = system.layout
    F = applied_gradient(30.0, -0.45)
    X = x.copy()
    x = X @ F.T
    for b in range(L.n_soft):
        idx = L.body_nodes(b)
        x[idx] = x[idx[0]] + 0.99 * (X[idx] - X[idx[0]])
    x += 0.01 * np.random.default_rng(0).standard_normal(x.shape)
    system.F_bar = F
    system.refresh(x)
    return system, x, F


@pytest.mark.parametrize("samples", [0, 2])
def test_every_piece_derivatives_match_finite_differences(samples):
    system, x, F = _crowded_state(samples)
    n = x.size
    v = np.random.default_rng(1).standard_normal(n)
    h = 1e-6
    active = 0
    for piece in system.pieces:
        ev = piece.evaluate(x, F, 2)
        if ev.energy == 0.0:
            continue
        active += 1
        H = sp.csr_matrix((ev.hess[2], (ev.hess[0], ev.hess[1])), shape=(n, n))
        assert abs(H - H.T).max() < 1e-9
        up = piece.evaluate((x.ravel() + h * v).reshape(-1, 2), F, 1)
        dn = piece.evaluate((x.ravel() - h * v).reshape(-1, 2), F, 1)
        dE = (up.energy - dn.energy) / (2 * h)
        assert dE == pytest.approx(ev.grad @ v, rel=1e-6), piece
        Hv = H @ v
        assert np.linalg.norm((up.grad - dn.grad) / (2 * h) - Hv) < 1e-5 * np.linalg.norm(Hv), piece
        dF = 1e-7 * np.array([[0.3, -0.2], [0.1, 0.4]])
        dW = (piece.evaluate(x, F + dF, 1).energy - piece.evaluate(x, F - dF, 1).energy) / 2
        assert dW == pytest.approx(np.sum(ev.dW_dF * dF), rel=1e-5, abs=1e-14), piece
    assert active == 4       # elasticity, soft–hard, hard–hard and soft–soft contact all exercised
    nc = next(p for p in system.pieces if type(p).__name__ == "NodeCircleContact")
    pressing = np.linalg.norm(nc.sample_points(x) - x[nc.sq] - system.space.shifts(F, nc.sn), axis=1) < nc.sreach
    assert (pressing.sum() > 10) if samples else (len(nc.sa) == 0)         # the samples' terms were exercised


@settings(max_examples=25, deadline=None)
@given(strain=st.floats(-0.45, 0.1), noise=st.floats(0.0, 0.05), seed=st.integers(0, 2**16), order=st.sampled_from([1, 2]))
def test_compiled_element_loop_is_the_numpy_model(strain, noise, seed, order):
    """The soft discs' compiled loop (kernels.element_loop) against the vectorised numpy
    form over random deformed states: energy, gradient and stiffness agree to 1e-10
    relative — both do the same arithmetic in another order, so only rounding (≈1e-14)
    separates them, with λ3 converged to 1e-12 in each."""
    system, x0, _ = _crowded_state()
    el = system.pieces[0]
    F = applied_gradient(30.0, strain)
    x = x0 @ F.T + noise * np.random.default_rng(seed).standard_normal(x0.shape)
    el._l3 = None
    a = el.evaluate(x, F, order)
    el._l3 = None
    b = el.reference_evaluate(x, F, order)
    assert a.energy == pytest.approx(b.energy, rel=1e-10)
    assert np.abs(a.grad - b.grad).max() <= 1e-10 * np.abs(b.grad).max()
    if order == 2:
        assert np.abs(a.hess[2] - b.hess[2]).max() <= 1e-10 * np.abs(b.hess[2]).max()
        assert a.hess[0] is b.hess[0] and a.hess[1] is b.hess[1]    # the same cached pattern
    else:
        assert a.hess is None and b.hess is None


def test_element_loop_linearisation_of_lambda3_is_its_derivative():
    """l3_lin's ∂λ3/∂a, ∂λ3/∂j are the derivatives of the converged λ3 (implicit function
    theorem): after a small change of the positions (λ3 moves by up to ≈ 1e-4) the new λ3
    equals the linear prediction to second order — within 10 × the change squared (measured
    ≈ 1.3e-8 against a change of 1.1e-4), and so within 1 % of the change: a wrong derivative
    would leave an error of the order of the change itself."""
    system, x, F = _crowded_state()
    el = system.pieces[0]
    el._l3 = None
    el.evaluate(x, F, 1)
    l0, lin = el._l3.copy(), el._l3_lin.copy()
    y = x + 1e-5 * np.random.default_rng(3).standard_normal(x.shape)
    el.evaluate(y, F, 1)
    Fe = el.deformation(y).reshape(-1, 4)
    a, j = (Fe**2).sum(axis=1), Fe[:, 0] * Fe[:, 3] - Fe[:, 1] * Fe[:, 2]
    predicted = l0 + lin[:, 2] * (a - lin[:, 0]) + lin[:, 3] * (j - lin[:, 1])
    change = np.abs(el._l3 - l0)
    assert change.max() > 1e-9                                        # the step moved λ3
    err = np.abs(el._l3 - predicted).max()
    assert err <= 10.0 * change.max() ** 2 and err <= 1e-2 * change.max()


def test_element_loop_recovers_from_a_nearly_flat_trial():
    """A rejected line-search trial that flattens an element (det F → 0⁺, λ3 → 1e18) must not
    poison the next start: evaluated at such a trial and then back at a good state, the loop
    gives the numpy model's values there (1e-10)."""
    system, x, F = _crowded_state()
    el = system.pieces[0]
    L = system.layout
    idx = L.body_nodes(L.n_soft // 2)
    y = x.copy()
    y[idx[1]] = y[idx[0]] + 10.0 * (y[idx[2]] - y[idx[0]])          # stretches its triangles flat or inside out
    el._l3 = None
    el.evaluate(x, F, 2)
    try:
        el.evaluate(y, F, 2)
    except FloatingPointError:
        pass
    a = el.evaluate(x, F, 2)
    el._l3 = None
    b = el.reference_evaluate(x, F, 2)
    assert a.energy == pytest.approx(b.energy, rel=1e-10)
    assert np.abs(a.grad - b.grad).max() <= 1e-10 * np.abs(b.grad).max()


@settings(max_examples=25, deadline=None)
@given(strain=st.floats(-0.45, 0.1), jump=st.floats(0.0, 0.05), seed=st.integers(0, 2**16))
def test_compiled_element_loop_warm_started_elsewhere_is_the_numpy_model(strain, jump, seed):
    """The loop starts λ3 from the last evaluation moved along its linearisation and stops
    on a step below 1e-10 λ3 (kernels.element_loop): evaluated first at another state — a
    line-search trial a jump away, or the other side of an increment — and then at x, it
    still gives the reference's energy, gradient and stiffness at x to 1e-10 relative."""
    system, x0, _ = _crowded_state()
    el = system.pieces[0]
    F = applied_gradient(30.0, strain)
    x = x0 @ F.T
    y = x + jump * np.random.default_rng(seed).standard_normal(x0.shape)
    el._l3 = None
    el.evaluate(y, F, 2)                                 # warm: λ3 and its linearisation from y
    a = el.evaluate(x, F, 2)
    el._l3 = None
    b = el.reference_evaluate(x, F, 2)
    assert a.energy == pytest.approx(b.energy, rel=1e-10)
    assert np.abs(a.grad - b.grad).max() <= 1e-10 * np.abs(b.grad).max()
    assert np.abs(a.hess[2] - b.hess[2]).max() <= 1e-10 * np.abs(b.hess[2]).max()


def test_stiffness_at_a_recent_point_is_completed_not_evaluated_again():
    """Order 2 at the very x of one of the last two evaluations (a line search's accepted point:
    its last trial, or the full step before a refused extension) builds only the stiffness, from
    the derivatives that evaluation left (kernels.element_stiffness): the energy and gradient are
    that evaluation's own (no λ3 Newton again), and the blocks equal bit for bit those of an
    order-2 evaluation from the same state — the same arithmetic on the same numbers.  Older
    points, and a point whose derivatives a failed evaluation overwrote, are evaluated in full."""
    system, x0, _ = _crowded_state()
    F = applied_gradient(30.0, -0.1)
    rng = np.random.default_rng(5)
    x = x0 @ F.T + 0.02 * rng.standard_normal(x0.shape)
    y, y2 = (x + 0.01 * rng.standard_normal(x0.shape) for _ in range(2))
    a, b = (type(system.pieces[0])(system.layout, system.pieces[0].material) for _ in range(2))
    for el in (a, b):
        el.evaluate(y, F, 1)                                  # the same warm state in both
    first = a.evaluate(x, F, 1)
    done = a.evaluate(x, F, 2)
    full = b.evaluate(x, F, 2)
    assert done.grad is first.grad and done.energy == first.energy     # not evaluated again
    assert np.array_equal(done.hess[2], full.hess[2])
    assert np.array_equal(done.grad, full.grad) and done.energy == full.energy
    ref = b.reference_evaluate(x, F, 2)

    def close(ev):
        return (np.abs(ev.hess[2] - ref.hess[2]).max() <= 1e-10 * np.abs(ref.hess[2]).max()
                and np.abs(ev.grad - ref.grad).max() <= 1e-10 * np.abs(ref.grad).max())

    assert close(done)
    a.evaluate(y, F, 1)                                       # one other point since: x still known
    kept = a.evaluate(x, F, 2)
    assert kept.grad is first.grad and close(kept)
    a.evaluate(y, F, 1)
    a.evaluate(y2, F, 1)                                      # two: x evaluated in full
    again = a.evaluate(x, F, 2)
    assert again.grad is not first.grad and close(again)
    # a failed evaluation at y2 with the last triangle turned inside out: the loop stops there,
    # having rewritten the derivatives of every element before it in the buffer x's were in
    t = a.tri[-1]
    z = y2.copy()
    z[t[0]] = z[t[1]] + 10.0 * (z[t[2]] - z[t[1]])
    Fz = a.deformation(z).reshape(-1, 4)
    assert np.flatnonzero(Fz[:, 0] * Fz[:, 3] - Fz[:, 1] * Fz[:, 2] <= 0).min() > len(a.tri) // 2
    a.evaluate(x, F, 1)
    a.evaluate(y, F, 1)
    with pytest.raises(FloatingPointError):
        a.evaluate(z, F, 1)
    assert close(a.evaluate(x, F, 2))


def test_compiled_element_loop_reports_an_inverted_element():
    system, x, F = _crowded_state()
    el = system.pieces[0]
    L = system.layout
    idx = L.body_nodes(0)
    y = x.copy()
    y[idx[1]] = y[idx[0]] + 10.0 * (y[idx[2]] - y[idx[0]])   # a node thrown across its neighbours
    with pytest.raises(FloatingPointError):
        el.reference_evaluate(y, F, 1)
    with pytest.raises(FloatingPointError, match="element inverted"):
        el.evaluate(y, F, 1)


def test_ldlt_factor_survives_a_failed_rebuild_and_rejects_a_singular_update():
    """minimiser.Factor (block LDLᵀ with a kept pattern): a matrix outside the pattern with a
    singular pivot block raises, and the next solve is right; a numeric refactor of the same
    pattern with a singular pivot block raises too."""
    from granular_cli.sim.minimiser import Factor

    b = np.ones(4)
    f = Factor()
    f.solve(_csc([[4, 0, 0, 0], [0, 4, 1, 0], [0, 1, 4, 0], [0, 0, 0, 4]]), b)
    with pytest.raises(RuntimeError):          # new entries (0, 1), (2, 3); the first block [[1, 1], [1, 1]]
        f.solve(_csc([[1, 1, 0, 0], [1, 1, 1, 0], [0, 1, 4, 1], [0, 0, 1, 4]]), b)
    A3 = _csc([[4, 1, 0, 0], [1, 4, 1, 0], [0, 1, 4, 1], [0, 0, 1, 4]])
    np.testing.assert_allclose(f.solve(A3, b), np.linalg.solve(A3.toarray(), b), rtol=1e-12)
    g = Factor()
    g.solve(_csc([[2, 1], [1, 3]]), b[:2])
    with pytest.raises(RuntimeError):
        g.solve(_csc([[2, 1], [1, 0.5]]), b[:2])                 # same pattern: numeric refactor only
    A5 = _csc([[2, 1], [1, 5]])
    np.testing.assert_allclose(g.solve(A5, b[:2]), np.linalg.solve(A5.toarray(), b[:2]), rtol=1e-12)


def _csc(rows):
    """A CSC matrix with sorted rows and the whole diagonal stored, zeros included, as
    System assembles it."""
    dense = np.array(rows, dtype=float)
    n = len(dense)
    A = sp.csc_matrix(((dense != 0) | np.eye(n, dtype=bool)).astype(float))
    A.sort_indices()
    A.data = dense[A.indices, np.repeat(np.arange(n), np.diff(A.indptr))]
    return A


def _random_point_matrix(rng, n_pts, density, shift):
    """A symmetric matrix on n_pts points (2 dofs each) whose points are coupled at random,
    with the diagonal shifted by ``shift`` times its largest Gershgorin radius."""
    C = sp.random(n_pts, n_pts, density=density, random_state=rng)
    G = ((C + C.T + sp.eye(n_pts)) != 0).astype(float)     # the points' graph, each point with itself
    dofs = sp.kron(G, np.ones((2, 2))).toarray()
    M = np.where(dofs != 0, rng.normal(size=dofs.shape), 0.0)
    M = M + M.T
    M += np.eye(2 * n_pts) * shift * np.abs(M).sum(axis=1).max()
    return _csc(M)


@given(st.integers(0, 10_000), st.integers(1, 40), st.floats(0.0, 0.3))
@settings(max_examples=60, deadline=None)
def test_block_ldlt_solves_like_a_dense_solve_on_any_pattern_and_a_kept_ordering(seed, n_pts, density):
    """ldl.BlockLDL against numpy's dense solve, on random point graphs with a diagonal
    dominant matrix (so no pivoting is needed), and after a second pattern analysed on the
    first one's ordering.  Tolerance: the residual at 1e-12 of |A||x| (condition ≤ ~20)."""
    from granular_cli.sim.ldl import BlockLDL

    rng = np.random.default_rng(seed)
    f = BlockLDL(2 * n_pts)
    for A in (_random_point_matrix(rng, n_pts, density, 1.1), _random_point_matrix(rng, n_pts, density, 1.1)):
        f.analyse(A.indptr, A.indices)
        assert f.factor(A.data)
        b = rng.normal(size=2 * n_pts)
        x = f.solve(b)
        dense = A.toarray()
        assert np.abs(dense @ x - b).max() <= 1e-12 * np.abs(dense).sum(axis=1).max() * np.abs(x).max()
        np.testing.assert_allclose(x, np.linalg.solve(dense, b), rtol=1e-9, atol=1e-12 * np.abs(x).max())


@given(st.integers(0, 10_000), st.integers(2, 40), st.floats(0.05, 0.3))
@settings(max_examples=40, deadline=None)
def test_the_factor_of_an_indefinite_matrix_is_accurate_or_refused(seed, n_pts, density):
    """minimiser.Factor on indefinite matrices (a diagonal shift of 0.05 of the Gershgorin
    radius: 2×2 pivots of either sign, no pivoting): it returns a solve whose residual is
    within the 1e-8 |b| it promises (after its one refinement step), or raises RuntimeError
    — the minimiser then damps more — never an inaccurate answer."""
    from granular_cli.sim.minimiser import Factor

    rng = np.random.default_rng(seed)
    A = _random_point_matrix(rng, n_pts, density, 0.05)
    b = rng.normal(size=2 * n_pts)
    try:
        x = Factor().solve(A, b)
    except RuntimeError:
        return
    assert np.linalg.norm(A @ x - b) <= 1e-8 * np.linalg.norm(b)


def test_the_factor_mends_a_grown_solve_by_refinement_and_refuses_an_overflowing_one():
    """Two points with tiny pivot blocks δ coupled by C: [[δI, C], [Cᵀ, δS]] is well
    conditioned (≈ 2.8) but LDLᵀ without pivoting grows by 1/δ.  At δ = 1e-14 the block
    factor's own solve has a residual ~1e-2 (measured 1.7e-2) and the factor's one refinement
    step brings it under its 1e-8 (measured 4e-17); at δ = 1e-300 the growth overflows and
    the factor raises — it never returns an inaccurate answer."""
    from granular_cli.sim.ldl import BlockLDL
    from granular_cli.sim.minimiser import Factor

    def arrow(d):
        C, S = np.array([[1.0, 0.3], [0.7, 1.1]]), np.array([[1.0, 0.5], [0.5, 2.0]])
        return _csc(np.block([[d * np.eye(2), C], [C.T, d * S]]))

    b = np.array([1.0, 2.0, 3.0, 4.0])
    A = arrow(1e-14)
    raw = BlockLDL(4)
    raw.analyse(A.indptr, A.indices)
    assert raw.factor(A.data)
    assert np.linalg.norm(A @ raw.solve(b) - b) > 1e-3 * np.linalg.norm(b)
    x = Factor().solve(A, b)
    assert np.linalg.norm(A @ x - b) <= 1e-8 * np.linalg.norm(b)
    with pytest.raises(RuntimeError):
        Factor().solve(arrow(1e-300), b)


def test_the_factor_reorders_when_the_fill_grows():
    """A pattern with no couplings, then a star (point 0 coupled to all): on the first
    pattern's ordering the star fills L completely if its centre comes first; the factor
    reorders (fill over REORDER × the ordered fill) and L keeps one block per leaf."""
    from granular_cli.sim.minimiser import Factor

    n_pts = 12
    diag = np.eye(2 * n_pts) * 4.0
    star = diag.copy()
    for p in range(1, n_pts):
        for k in range(2):
            star[k, 2 * p + k] = star[2 * p + k, k] = 1.0
    star[:2, :2] = np.eye(2) * 4.0 * n_pts
    b = np.arange(1.0, 2 * n_pts + 1)
    f = Factor()
    f.solve(_csc(diag), b)
    np.testing.assert_allclose(f.solve(_csc(star), b), np.linalg.solve(star, b), rtol=1e-12)
    assert f._ldl.fill == f._ldl.ordered_fill <= n_pts - 1


@given(st.integers(0, 10_000), st.integers(2, 30), st.floats(0.05, 0.3))
@settings(max_examples=40, deadline=None)
def test_block_ldlt_handles_partial_blocks_and_pinned_rows(seed, n_pts, density):
    """As System assembles them: some couplings only between one dof of each point (a wall's
    diagonal entry, a contact along one axis — zeros inside a block, not stored), and pinned
    dofs with a unit row and column.  Against numpy's dense solve, tolerance as above."""
    from granular_cli.sim.ldl import BlockLDL

    rng = np.random.default_rng(seed)
    M = _random_point_matrix(rng, n_pts, density, 1.1).toarray()
    drop = np.triu(rng.random(M.shape) < 0.3, 1)
    M[drop | drop.T] = 0.0                                  # partial blocks, still symmetric
    pinned = rng.choice(2 * n_pts, size=max(1, n_pts // 5), replace=False)
    M[pinned, :] = M[:, pinned] = 0.0
    M[pinned, pinned] = 1.0
    A = _csc(M)
    f = BlockLDL(2 * n_pts)
    f.analyse(A.indptr, A.indices)
    assert f.factor(A.data)
    b = rng.normal(size=2 * n_pts)
    x = f.solve(b)
    np.testing.assert_allclose(x, np.linalg.solve(M, b), rtol=1e-9, atol=1e-12 * np.abs(x).max())


def test_block_ldlt_refuses_an_odd_size_and_keeps_its_ordering_until_told():
    from granular_cli.sim.ldl import BlockLDL

    with pytest.raises(ValueError, match="two dofs per point"):
        BlockLDL(3)
    g = BlockLDL(2)
    g.analyse(np.array([0, 2, 4]), np.array([0, 1, 0, 1]))
    with pytest.raises(RuntimeError, match="no factor"):
        g.solve(np.ones(2))                                # analysed, not factored
    assert not g.factor(np.zeros(4))                       # a singular pivot block: reported
    with pytest.raises(RuntimeError, match="no factor"):
        g.solve(np.ones(2))
    rng = np.random.default_rng(1)
    f = BlockLDL(40)
    A = _random_point_matrix(rng, 20, 0.1, 1.1)
    f.analyse(A.indptr, A.indices)
    perm = f.perm.copy()
    B = _random_point_matrix(rng, 20, 0.1, 1.1)
    f.analyse(B.indptr, B.indices)
    np.testing.assert_array_equal(f.perm, perm)            # kept for a new pattern
    f.analyse(B.indptr, B.indices, reorder=True)
    assert sorted(f.perm) == list(range(20))               # a permutation of the points


@pytest.mark.parametrize("max_step", [0.25, 0.203, 0.3141592653589793])
def test_an_over_long_local_turn_is_cut_alone_and_the_rest_takes_its_newton_step(max_step):
    """minimiser.step with ``local``: a point whose energy has no curvature (a slipping
    disc's turn: E linear in it) wants an unbounded step; it is cut to max_step and the
    stiff point still takes its full Newton step — without ``local`` the whole step is
    damped until the turn fits, and the stiff point falls far short.  max_step values that
    are not powers of two: the cut length must not round above max_step."""
    from granular_cli.sim import minimiser

    k, c, target = 10.0, 0.5, 0.2

    def energy(x, order):
        E = 0.5 * k * ((x[0] - target) ** 2 + x[1] ** 2) + c * x[2]
        g = np.array([k * (x[0] - target), k * x[1], c, 0.0])
        # the whole diagonal stored (the turn's zero too), as System assembles it
        H = sp.csc_matrix((np.array([k, k, 0.0, 1.0]), np.arange(4), np.arange(5)), shape=(4, 4)) \
            if order == 2 else None
        return E, g, H

    free = np.array([True, True, True, False])          # a turn point's y is not a dof
    x0 = np.zeros(4)
    s = minimiser.step(minimiser.init(x0, energy, free, np.array([False, False, True, True])), energy, max_step)
    assert not s.failed
    # the stiff point: its whole Newton step, to the 1e-9 the minimum damping μ = 1e-10
    # leaves; the turn: exactly max_step downhill; μ not raised
    np.testing.assert_allclose(s.x[:2], [target, 0.0], atol=1e-9)
    assert s.x[2] == pytest.approx(-max_step, rel=1e-12)
    assert s.mu < 1e-8
    g = minimiser.step(minimiser.init(x0, energy, free), energy, max_step)
    assert not g.failed and abs(g.x[2]) <= max_step and g.x[0] < 0.1 * target


def test_a_local_turn_whose_cut_step_climbs_is_damped_alone():
    """The turn couples to a stiff point (ρ) so that the Newton step moves the stiff point
    uphill in its own gradient and the long turn pays for it: cut to max_step, the step
    climbs, so the turn alone is damped more (numeric refactors) — μ is not raised for
    all (it would be without the boost: μ ≥ 1e-4 during the step, ≥ 1e-5 after it)."""
    from granular_cli.sim import minimiser

    g0, g2, rho, h2, max_step = 2.0, 1.0, 0.009, 1e-4, 500.0   # H = [[1, ρ], [ρ, h2]] ≻ 0
    Hd = np.array([[1.0, 0.0, rho, 0.0], [0.0, 1.0, 0.0, 0.0], [rho, 0.0, h2, 0.0], [0.0, 0.0, 0.0, 1.0]])
    gl = np.array([g0, 0.0, g2, 0.0])

    def energy(x, order):
        H = sp.csc_matrix(Hd) if order == 2 else None
        if H is not None:
            H.sort_indices()
        return float(gl @ x + 0.5 * x @ Hd @ x), gl + Hd @ x, H

    newton = -np.linalg.solve(Hd[:3, :3], gl[:3])
    assert abs(newton[0]) < max_step < abs(newton[2])                     # only the turn is too long
    assert g0 * newton[0] + g2 * np.sign(newton[2]) * max_step > 0       # and the cut step climbs
    free = np.array([True, True, True, False])
    s = minimiser.step(minimiser.init(np.zeros(4), energy, free, np.array([False, False, True, True])),
                       energy, max_step)
    assert not s.failed and s.energy < 0.0
    assert abs(s.x[2]) <= max_step and abs(s.x[0]) <= max_step
    assert s.mu < 1e-8


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n_pts=st.integers(2, 30))
def test_hessian_assembly_on_the_increments_growing_pattern_is_the_triplet_sum(seed, n_pts):
    """System._assemble: fixed triplets (elements) and changing ones (contacts) summed onto
    one pattern per increment — equal to the dense sum of the triplets, pinned rows and
    columns unit, for a first set of contacts, a second with new ones (the pattern grows
    and keeps the first's entries as zeros), and again after ``anchor`` (a new increment:
    the pattern starts from the fixed one)."""
    from types import SimpleNamespace

    from granular_cli.sim.system import System

    rng = np.random.default_rng(seed)
    n = 2 * n_pts

    def triplets(k):
        return rng.integers(0, n, k), rng.integers(0, n, k), rng.standard_normal(k)

    fixed = triplets(5 * n)
    pinned = np.unique(rng.integers(0, n, rng.integers(0, 3)))
    system = System(SimpleNamespace(n_dof=n), None, [], pinned=pinned)

    def expected(*sets):
        A = np.zeros((n, n))
        for r, c, v in sets:
            np.add.at(A, (r, c), v)
        A[pinned, :] = 0.0
        A[:, pinned] = 0.0
        A[pinned, pinned] = 1.0
        return A

    first, second = triplets(n), triplets(n)
    H1 = system._assemble([(True, fixed), (False, first)])
    np.testing.assert_allclose(H1.toarray(), expected(fixed, first), rtol=1e-12, atol=1e-12)
    H2 = system._assemble([(True, fixed), (False, second)])
    np.testing.assert_allclose(H2.toarray(), expected(fixed, second), rtol=1e-12, atol=1e-12)
    for H in (H1, H2):
        assert all(np.all(np.diff(H.indices[H.indptr[j]:H.indptr[j + 1]]) > 0) for j in range(n))   # sorted rows
        assert np.all(H.diagonal()[pinned] == 1.0)
    held = {(int(i), j) for j in range(n) for i in H2.indices[H2.indptr[j]:H2.indptr[j + 1]]}    # H2's pattern
    assert {(int(r), int(c)) for r, c in zip(first[0], first[1])} <= held      # the first contacts' entries kept
    again = system._assemble([(True, fixed), (False, second)])
    assert np.array_equal(again.indices, H2.indices) and np.array_equal(again.indptr, H2.indptr)
    system.anchor(None, None)                                       # a new increment: from the fixed pattern
    H3 = system._assemble([(True, fixed), (False, second)])
    np.testing.assert_allclose(H3.toarray(), expected(fixed, second), rtol=1e-12, atol=1e-12)
    dense = np.zeros((n, n), dtype=bool)
    for r, c in zip(np.concatenate([fixed[0], second[0], np.arange(n)]), np.concatenate([fixed[1], second[1], np.arange(n)])):
        dense[r, c] = True
    assert H3.nnz == dense.sum()                                    # exactly the fixed, the second and the diagonal
    pinned = np.setdiff1d(np.arange(n), pinned)[:1]                  # other pinned dofs, same pattern
    system.pinned = pinned
    H4 = system._assemble([(True, fixed), (False, second)])
    np.testing.assert_allclose(H4.toarray(), expected(fixed, second), rtol=1e-12, atol=1e-12)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), noise=st.sampled_from([0.0, 0.01, 0.05]), order=st.sampled_from([1, 2]))
@example(seed=1, noise=0.05, order=2)                # three nodes nearest a vertex (measured): both branches
@example(seed=1, noise=0.05, order=1)
def test_compiled_soft_contact_loop_is_the_numpy_model(seed, noise, order):
    """NodeSegmentContact.evaluate (kernels.segment_contact_loop) against its numpy form
    (reference_evaluate) on crowded, jiggled states — nodes on segments and at vertices —
    energy, gradient, Hessian and virial to 1e-12 relative (the same arithmetic in another
    order; only rounding separates them); and contacts were there to compare."""
    system, x, F = _crowded_state()
    sc = next(p for p in system.pieces if type(p).__name__ == "NodeSegmentContact")
    x = x + noise * np.random.default_rng(seed).standard_normal(x.shape)
    a, b = sc.evaluate(x, F, order), sc.reference_evaluate(x, F, order)
    assert b.energy > 0.0
    assert a.energy == pytest.approx(b.energy, rel=1e-12)
    np.testing.assert_allclose(a.grad, b.grad, rtol=0.0, atol=1e-12 * np.abs(b.grad).max())
    np.testing.assert_allclose(a.dW_dF, b.dW_dF, rtol=0.0, atol=1e-12 * np.abs(b.dW_dF).max())
    assert (a.hess is None) == (b.hess is None) == (order == 1)
    if order == 2:
        n = x.size
        Ha = sp.csr_matrix((a.hess[2], (a.hess[0], a.hess[1])), shape=(n, n)).toarray()
        Hb = sp.csr_matrix((b.hess[2], (b.hess[0], b.hess[1])), shape=(n, n)).toarray()
        np.testing.assert_allclose(Ha, Hb, rtol=0.0, atol=1e-12 * np.abs(Hb).max())
        assert np.array_equal(a.hess[0], b.hess[0]) and np.array_equal(a.hess[1], b.hess[1])   # the same triplets


def test_a_newton_step_leaves_its_hessian_undamped_on_every_way_out():
    """``minimiser.step`` damps the point's Hessian in place (no copy): its diagonal is put back
    whether the step is accepted, fails (every damping refused: an energy that never descends)
    or raises out of the line search — the values are those the energy gave, bit for bit."""
    from dataclasses import replace

    from granular_cli.sim import minimiser

    A = sp.csc_matrix(np.array([[4.0, 1.0], [1.0, 3.0]]))
    b = np.array([1.0, 2.0])

    def quadratic(x, order):
        return 0.5 * x @ (A @ x) - b @ x, A @ x - b, (A.copy() if order == 2 else None)

    def never_lower(x, order):                           # the slope says down, the energy never falls
        E, g, H = quadratic(x, order)
        return (0.0 if not x.any() else 1.0 + float(x @ x)), g, H

    def raising(x, order):
        if x.any():
            raise ValueError("an energy that fails away from its start")
        return quadratic(x, order)

    free = np.ones(2, dtype=bool)
    for fn, outcome in ((quadratic, "accepted"), (never_lower, "failed"), (raising, "raised")):
        state = minimiser.init(np.zeros(2), fn, free)
        H = quadratic(np.zeros(2), 2)[2]
        before = H.data.copy()
        try:
            s = minimiser.step(replace(state, hess=H), fn, max_step=10.0)
            assert s.failed == (outcome == "failed")
        except ValueError:
            assert outcome == "raised"
        np.testing.assert_array_equal(H.data, before)
