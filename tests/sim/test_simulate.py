"""The paper's design P8'->P7', χ = 0.4, θ = 30° in the periodic primitive cell.

Measured (docs/sim.md): first hard–hard touch at ε = −0.16 (fast-models.md: "near
−0.16"); dimers at ε = −0.3; stress compressive and stiffening after the touch.
"""

import numpy as np
import pytest

from granular_cli.documents import SceneImperfection
from granular_cli.geometry.design import make_design
from granular_cli.materials import shipped_material
from granular_cli.sim import UnsupportedEffectError, derive_effects, scene_from_design, simulate

SOFT, HARD = shipped_material("DM60"), shipped_material("VeroWhite")


def paper_scene(**kw):
    return scene_from_design(make_design(), SOFT, HARD, **kw)


@pytest.fixture(scope="module")
def paper_run():
    return simulate(paper_scene(strain=-0.3))


def test_no_nan_and_every_increment_converged(paper_run):
    r = paper_run
    assert np.all(np.isfinite(r.stress_MPa)) and np.all(np.isfinite(r.P_bar))
    assert all(np.all(np.isfinite(f[1])) for f in r.frames)
    assert r.converged.all(), r.strain[~r.converged]
    assert r.strain[-1] == pytest.approx(-0.3) and len(r.strain) == 30


def test_energy_never_increases_within_an_increment(paper_run):
    for hist in paper_run.energy_histories:
        for h in hist:
            assert np.all(np.diff(h) <= 1e-12 * max(1.0, abs(h[0])))


def test_hard_particles_pair_into_dimers(paper_run):
    r = paper_run
    assert r.order_parameter[0] == 0.0                     # P8': no hard partners
    at = lambda e: int(np.argmin(np.abs(r.strain - e)))
    assert r.order_parameter[at(-0.2)] == 1.0 and r.order_parameter[-1] == 1.0
    assert r.transformed
    touch = r.first_touch_strain()
    assert touch is not None and -0.2 <= touch <= -0.12     # reference: near −0.16


def test_stress_compressive_and_stiffening(paper_run):
    r = paper_run
    assert np.all(r.stress_MPa < 0)
    e, s = np.concatenate([[0.0], r.strain]), np.concatenate([[0.0], r.stress_MPa])
    tangent = np.diff(s) / np.diff(e)
    early = tangent[(e[1:] >= -0.1)].mean()
    late = tangent[(e[1:] <= -0.2)].mean()
    assert late > 5 * early > 0                           # stiffens once the dimers carry load
    assert np.all(np.diff(s[e <= -0.17]) < 0)             # monotonic after the touch


def test_virial_stress_is_the_work_conjugate_of_the_strain():
    # σ_eng = nᵀP̄n = (1/A0) dW/dε: compare with the energy of the converged states
    from granular_cli.sim import build_system

    sc = paper_scene(strain=-0.04, d_strain=0.005).model_copy(update={"snapshot_every": 1})
    r = simulate(sc)
    system, _ = build_system(sc)
    W = []
    for eps, x, F in r.frames[1:]:
        system.F_bar = F
        system.refresh(x)
        W.append(system.energy(x.ravel(), 1)[0] / system.space.area)
    dW = np.diff(W) / np.diff(r.strain)
    mid = 0.5 * (r.stress_MPa[1:] + r.stress_MPa[:-1])
    assert np.allclose(dW, mid, rtol=0.02)


def test_effects_are_derived_from_the_scene():
    assert derive_effects(paper_scene()) == ("contact", "soft-hyperelastic", "periodic-cell", "rigid-hard")
    assert "unloading" in derive_effects(paper_scene(unload=True))
    imp = (SceneImperfection(kind="radius", scatter=0.01, seed=2),)
    assert "imperfections" in derive_effects(paper_scene(imperfections=imp))


def test_unsupported_effects_are_errors_not_dropped():
    assert derive_effects(paper_scene(mu=0.1))[-1] == "friction"     # supported now (test_friction.py)
    soft_hard = shipped_material("DM60")                  # a hard disc as soft as the soft one: meshed (eighth session)
    assert "deformable-hard" in derive_effects(scene_from_design(make_design(), SOFT, soft_hard))
    incompressible = scene_from_design(make_design(), SOFT, soft_hard)
    incompressible = incompressible.model_copy(update={"hard_material": incompressible.hard_material.model_copy(
        update={"D1_per_MPa": None})})
    with pytest.raises(UnsupportedEffectError, match="hard material 'DM60': D1 = None"):
        derive_effects(incompressible)                     # meshed, it would need a compressible model
    with pytest.raises(UnsupportedEffectError, match="soft material 'VeroWhite' is linear-elastic"):
        derive_effects(scene_from_design(make_design(), shipped_material("VeroWhite"), soft_hard))
    # walls are a piece now (tests/sim/test_fixture.py); a periodic cell relabelled as a
    # fixture is no cavity and is refused when it is built, naming a1/a2
    fixture = paper_scene().model_copy(update={"geometry": "fixture"})
    assert derive_effects(fixture)[2] == "walls"
    from granular_cli.errors import InputError
    from granular_cli.sim import build_system

    with pytest.raises(InputError, match="a1"):
        build_system(fixture)


def test_unloading_and_imperfections_run_clean():
    imp = (SceneImperfection(kind="position", scatter=0.02, seed=5),)
    r = simulate(paper_scene(strain=-0.1, unload=True, d_strain=0.02, imperfections=imp))
    assert np.all(np.isfinite(r.stress_MPa)) and r.converged.all()
    assert r.strain[-1] == pytest.approx(0.0) and abs(r.stress_MPa[-1]) < 0.01 * abs(r.stress_MPa.min())


def test_progress_is_reported_after_every_increment():
    seen = []
    r = simulate(paper_scene(strain=-0.04, d_strain=0.01), progress=lambda f, text: seen.append((f, text)))
    assert [f for f, _ in seen] == pytest.approx([0.25, 0.5, 0.75, 1.0])
    assert [t.split(",")[0] for _, t in seen] == [f"ε = {e:.3f}" for e in r.strain]
    assert all(f"{int(n)} iterations" in t for (_, t), n in zip(seen, r.iterations))


def test_unperturbed_supercell_follows_the_primitive_cell():
    """A 2×2 supercell of a periodic solution is the same solution: without the seeded jitter the
    2×2 cell's σ_eng(ε) equals the 1×1 cell's (to the Newton tolerance; 1e-3 relative leaves room
    for the different contact lists).  With the jitter and Δε = 0.01 it leaves this path; at the
    default increment (0.005 for more than one cell) it keeps it (the test below)."""
    def run(cells):
        sc = scene_from_design(make_design(), SOFT, HARD, cells=cells, strain=-0.06, mu=0.1)
        return simulate(sc.model_copy(update={"perturbation_mm": 0.0}))

    one, four = run((1, 1)), run((2, 2))
    assert one.converged.all() and four.converged.all()
    np.testing.assert_allclose(four.stress_MPa, one.stress_MPa, rtol=1e-3)
    np.testing.assert_allclose(four.min_hard_gap_mm, one.min_hard_gap_mm, rtol=1e-3)


def test_a_solve_past_its_iteration_limit_goes_on_only_while_its_energy_falls():
    from granular_cli.sim.simulate import _EXTEND, _still_falling

    max_it = 40
    steady = list(np.linspace(10.0, 1.0, max_it + 1))           # a snap: falling all the way
    assert _still_falling(steady, max_it)
    flat = steady + [1.0] * (max_it // 4)                       # no progress over the last window
    assert not _still_falling(flat, max_it)
    assert _still_falling(list(np.linspace(10.0, 1.0, _EXTEND * max_it)), max_it)          # one short of it
    assert not _still_falling(list(np.linspace(10.0, 1.0, _EXTEND * max_it + 1)), max_it)   # the cap
    assert not _still_falling([1.0] * (max_it + 1), max_it)    # nothing gained at all
    almost = steady + [1.0] * (max_it // 4 - 1)                 # one falling step left in the window
    assert _still_falling(almost, max_it)


def test_a_long_steady_descent_converges_past_max_iterations():
    """_solve_increment on a toy energy, E = √(1 + (x − L)²) + y²/2, whose Newton steps
    max_step caps at 1 mm: about L iterations, all of them lowering E — with max_it = 20 it
    converges (L = 40) instead of stopping at 20, and stops at the 4× cap when L is too far."""
    from collections import defaultdict
    from types import SimpleNamespace

    import scipy.sparse as sp

    from granular_cli.sim.simulate import _EXTEND, _solve_increment

    def toy(L):
        def energy(x, order):
            r = x[0] - L
            s = np.sqrt(1.0 + r * r)
            H = sp.csc_matrix(np.diag([1.0 / s**3, 1.0])) if order == 2 else None
            return s + 0.5 * x[1] ** 2, np.array([r / s, x[1]]), H
        return SimpleNamespace(energy=energy, layout=SimpleNamespace(n_points=1, n_geometric=1, rotations=False),
                               timings=defaultdict(float), max_step=1.0)

    free = np.ones(2, dtype=bool)
    x, ok, its, hist = _solve_increment(toy(40.0), np.zeros((1, 2)), 1e-8, 20, free)
    assert ok and 20 < its < _EXTEND * 20 and x[0, 0] == pytest.approx(40.0, abs=1e-6)
    assert np.all(np.diff(hist) <= 0.0)
    _, ok, its, _ = _solve_increment(toy(400.0), np.zeros((1, 2)), 1e-8, 20, free)
    assert not ok and its == _EXTEND * 20


def _lowest_curvature(rings: int, strain: float) -> float:
    """λ1 of the free Hessian (frictionless unit cell, converged at ``strain``), as
    benchmarks/stability.py computes it."""
    from granular_cli.documents import SceneResolution
    from granular_cli.sim import build_system

    sc = scene_from_design(make_design(), SOFT, HARD, strain=strain, resolution=SceneResolution(rings=rings))
    r = simulate(sc)
    eps, x, F = r.frames[-1]
    system, _ = build_system(sc)
    free = system.space.free_dofs(system.layout.n_dof)
    system.pinned = np.flatnonzero(~free)
    system.F_bar = F
    system.refresh(x)
    H = system.energy(x.ravel(), 2)[2].toarray()[np.ix_(free, free)]
    return float(np.linalg.eigvalsh(H)[0])


def test_small_strain_saddle_is_the_polygons_and_vanishes_with_the_mesh():
    """The frictionless 1×1 path is a saddle at ε = −0.02 in coarse meshes — negative curvature
    along the soft disc's rigid rotation, a facet effect (docs/sim.md) — falling as h²: λ1 is
    −0.0132 at 4 rings, −0.0032 at 8 (a quarter, to within 30 %), and ≥ 0 at 16 rings (+0.0003
    measured), where the aligned path the solver follows is a minimum."""
    l4, l8, l16 = (_lowest_curvature(n, -0.02) for n in (4, 8, 16))
    assert l4 < 0 and l8 < 0
    assert l8 / l4 == pytest.approx(0.25, rel=0.3)
    assert l16 > -1e-4


def test_the_default_increment_is_fine_where_the_increment_decides():
    """``default_d_strain``: 0.01 for a frictionless primitive cell, 0.005 with friction or more
    than one primitive cell; an explicit Δε is kept."""
    from granular_cli.sim.scene import FINE_D_STRAIN, UNIT_CELL_D_STRAIN, default_d_strain

    assert default_d_strain((1, 1), 0.0) == UNIT_CELL_D_STRAIN == 0.01
    assert default_d_strain((1, 1), 0.1) == default_d_strain((2, 2), 0.0) == default_d_strain((3, 1), 0.1) \
        == FINE_D_STRAIN == 0.005
    design = make_design()
    assert scene_from_design(design, SOFT, HARD, mu=0.1).loading.d_strain == 0.005
    assert scene_from_design(design, SOFT, HARD, cells=(2, 2)).loading.d_strain == 0.005
    assert scene_from_design(design, SOFT, HARD).loading.d_strain == 0.01
    assert scene_from_design(design, SOFT, HARD, cells=(2, 2), d_strain=0.02).loading.d_strain == 0.02


def test_a_perturbed_supercell_follows_the_primitive_cell_at_the_default_increment():
    """Thirteenth session (docs/sim.md): a 2×2 cell with the seeded 1e-3 mm jitter and μ = 0.1, at
    its default Δε = 0.005, carries the primitive cell's σ_eng to ε = −0.1 (within 1 %: the jitter
    and the contact lists; measured 0.0 % at −0.1, −0.1079 MPa both), where at Δε = 0.01 it drops
    into a mechanism (σ_eng(−0.1) −0.061 MPa, hard discs paired early: measured) — the check that
    this test can fail."""
    design = make_design()

    def run(cells, **kw):
        return simulate(scene_from_design(design, SOFT, HARD, cells=cells, strain=-0.1, mu=0.1, **kw))

    one, four, coarse = run((1, 1)), run((2, 2)), run((2, 2), d_strain=0.01)
    assert one.converged.all() and four.converged.all()
    np.testing.assert_allclose(four.stress_MPa, one.stress_MPa, rtol=1e-2, atol=1e-4)
    assert four.order_parameter.max() == 0.0                         # no dimer before the touch at −0.17
    assert coarse.stress_MPa[-1] > 0.8 * one.stress_MPa[-1]          # (compression negative) the mechanism


def test_a_run_says_whether_it_compiled_the_kernels():
    """``Result.compiled`` (``compiled_kernels`` in --json): True exactly when the run compiled
    some of the simulator's numba kernels instead of loading them from the cache (its wall time
    then holds that one-time cost; ``granular simulate`` and ``make``'s report say so) — so a second
    run of the same scene in the same process never has."""
    from granular_cli.sim.kernels import compilations

    sc = scene_from_design(make_design(), shipped_material("DM60"), shipped_material("VeroWhite"), strain=-0.02)
    before = compilations()
    first = simulate(sc)
    mid = compilations()
    second = simulate(sc)
    assert first.compiled == (mid > before)
    assert second.compiled is False and compilations() == mid
    assert first.to_dict()["compiled_kernels"] is first.compiled and second.to_dict()["compiled_kernels"] is False
