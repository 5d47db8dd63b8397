"""Fixture scenes: the paper's specimen in its walls, the walls piece, trimmed-piece meshes.

Science checks: a block between the walls follows the material's uniaxial plane-stress
curve; a disc between two plates follows the closed-form line-contact compliance within a
stated tolerance; the walls' derivatives and plate stress are the derivatives of the energy;
the finite fingerprint of the undeformed specimen is the lattice's.
"""

import math

import numpy as np
import pytest

from granular_cli.documents import (DiscDoc, Scene, SceneImperfection, SceneLoading, ScenePart, SceneResolution,
                                   load_document)
from granular_cli.fabrication import make_specimen
from granular_cli.geometry.design import make_design
from granular_cli.geometry.loading import applied_gradient
from granular_cli.materials import shipped_material, uniaxial_plane_stress
from granular_cli.sim import (build_system, derive_effects, scene_from_specimen,
                              scene_material, simulate)
from granular_cli.sim.accuracy import line_contact_force
from granular_cli.sim.effects import small_strain_modulus
from granular_cli.sim.fixture_space import FixtureSpace
from granular_cli.sim.piece_mesh import outline_edges, piece_mesh
from granular_cli.sim.walls import Walls

SOFT, HARD = shipped_material("DM60"), shipped_material("VeroWhite")


@pytest.fixture(scope="module")
def specimen():
    return make_specimen(make_design(), (5, 3))


def _signed_areas(nodes, tri):
    p = nodes[tri]
    return 0.5 * ((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1]))


@pytest.mark.parametrize("rings", [3, 6, 8])
def test_trimmed_piece_meshes_conform_and_follow_the_exact_outline(specimen, rings):
    for p in specimen.parts:
        if p.shape == "full":
            continue
        m = piece_mesh(p.outline, p.centre, p.radius, rings)
        a = _signed_areas(m.nodes, m.triangles)
        b = m.nodes[m.boundary]
        poly = 0.5 * np.sum(b[:, 0] * np.roll(b[:, 1], -1) - np.roll(b[:, 0], -1) * b[:, 1])
        assert a.min() > 0                                       # CCW, nothing inverted
        assert a.sum() == pytest.approx(poly, rel=1e-10)        # conforming: no overlap, no hole
        # boundary nodes lie on the exact outline: on the circle or on a straight cut
        on_circle = np.abs(np.linalg.norm(b - np.array(p.centre), axis=1) - p.radius) < 1e-9
        on_cut = np.zeros(len(b), dtype=bool)
        for kind, data, _ in outline_edges(p.outline, p.centre, p.radius):
            if kind == "line":
                A, B = data
                t = B - A
                on_cut |= np.abs((b[:, 0] - A[0]) * t[1] - (b[:, 1] - A[1]) * t[0]) / np.linalg.norm(t) < 1e-9
        assert np.all(on_circle | on_cut)
        corners = np.array([v[:2] for v in p.outline])
        assert np.all(np.min(np.linalg.norm(b[:, None] - corners[None], axis=2), axis=0) < 1e-9)
        # chordal area loss of the arcs, ≈ R²Δ³/(12 n²) for n chords: 1.4 % for a half at 3 rings
        assert a.sum() < p.area_mm2
        assert a.sum() == pytest.approx(p.area_mm2, rel=0.15 / rings**2)


def test_fixture_scene_of_the_paper_specimen_has_every_part(specimen, tmp_path):
    sc = scene_from_specimen(specimen, SOFT, HARD, strain=-0.1)
    assert sc.geometry == "fixture" and sc.loading.theta_deg == 90.0 and sc.mu_wall == 0.0
    kinds = [d.kind for d in sc.discs]
    assert kinds.count("S") == 66 and kinds.count("L") == 27
    assert sorted(p.shape for p in sc.parts) == ["half"] * 12 + ["segment"] * 6
    assert len(sc.discs) + len(sc.parts) == len(specimen.parts) == 111
    path = tmp_path / "fixture.json"
    path.write_text(sc.to_json())
    assert load_document(path, expect=("scene",)) == sc                     # round trip
    assert derive_effects(sc) == ("contact", "soft-hyperelastic", "walls", "rigid-hard", "hold")   # the decks' hold
    system, x = build_system(sc)
    L = system.layout
    assert L.n_soft == 45 and L.n_hard == 66
    X = L.reference_points()
    assert X[:, 0].min() > -1e-9 and X[:, 0].max() < specimen.width_mm + 1e-9
    assert X[:, 1].min() > -1e-9 and X[:, 1].max() < specimen.height_mm + 1e-9
    # soft area of the meshes = the specimen's soft parts less the chords' loss: at most that of the
    # n-gon in a circle, n = 6·rings boundary nodes (1.1 % at the default 4 rings; the pieces' straight
    # cuts are exact, so a little less), and never more than the exact area
    soft_area = sum(p.area_mm2 for p in specimen.parts if p.kind == "soft")
    n = 6 * sc.resolution.rings
    chord_loss = 1.0 - n * np.sin(2 * np.pi / n) / (2 * np.pi)
    assert -chord_loss <= system.pieces[0].area.sum() / soft_area - 1.0 < 0.0


def test_wall_friction_and_imperfections_are_effects(specimen):
    assert "friction" in derive_effects(scene_from_specimen(specimen, SOFT, HARD, mu_wall=0.1))
    assert "friction" not in derive_effects(scene_from_specimen(specimen, SOFT, HARD))
    assert scene_from_specimen(specimen, SOFT, HARD, mu=0.1).mu_wall == 0.1           # the walls' μ follows μ
    assert scene_from_specimen(specimen, SOFT, HARD, mu=0.1, mu_wall=0.0).mu_wall == 0.0
    imp = (SceneImperfection(kind="radius", scatter=0.01),)
    assert "imperfections" in derive_effects(scene_from_specimen(specimen, SOFT, HARD, imperfections=imp))
    assert "imperfections" not in derive_effects(scene_from_specimen(specimen, SOFT, HARD))
    with pytest.raises(Exception, match="strain"):
        scene_from_specimen(specimen, SOFT, HARD, strain=0.1)


def _piece_areas(system):
    el = system.pieces[0]
    per_body = len(el.tri) // system.layout.n_soft
    return el.area.reshape(system.layout.n_soft, per_body).sum(axis=1)


def test_fixture_imperfections_scatter_every_disc_and_retrim_the_pieces(specimen):
    """Radius scatter: every soft body's mesh area follows its scattered radius (a full disc
    as r², a trimmed piece as the exact area of its scattered disc inside the cavity), the
    cut pieces stay inside the cavity with their straight edges on the walls, and the hard
    discs' radii scatter with the stated std; zero scatter is the unscattered specimen."""
    from granular_cli.fabrication.trimming import disc_box_area
    from granular_cli.sim.fixture import scattered_bodies
    from granular_cli.sim.imperfections import apply_imperfections

    res = SceneResolution(rings=6)
    plain = scene_from_specimen(specimen, SOFT, HARD, resolution=res).model_copy(update={"perturbation_mm": 0.0})
    s0, x0 = build_system(plain)
    zero = plain.model_copy(update={"imperfections": (SceneImperfection(kind="radius", scatter=0.0),
                                                      SceneImperfection(kind="position", scatter=0.0))})
    np.testing.assert_array_equal(build_system(zero)[1], x0)

    imp = (SceneImperfection(kind="radius", scatter=0.03, seed=4),)
    sc = plain.model_copy(update={"imperfections": imp})
    s1, x1 = build_system(sc)
    W, H = specimen.width_mm, specimen.height_mm
    # the scattered radii, drawn as the simulator draws them (one draw over full, hard, pieces)
    full = [d for d in sc.discs if d.kind == "L"]
    hard = [d for d in sc.discs if d.kind == "S"]
    c = np.array([(d.x, d.y) for d in full + hard] + [p.centre for p in sc.parts])
    r0 = np.array([d.radius for d in full + hard] + [p.radius for p in sc.parts])
    c1, r1 = apply_imperfections(c, r0, imp)
    nf, nh = len(full), len(hard)
    pieces = x1[nf * s1.layout.n_mesh: s1.layout.n_soft_nodes]         # trimmed again: inside the walls
    assert pieces[:, 0].min() > -1e-9 and pieces[:, 0].max() < W + 1e-9
    assert pieces[:, 1].min() > -1e-9 and pieces[:, 1].max() < H + 1e-9
    to_wall = np.minimum.reduce([pieces[:, 0], W - pieces[:, 0], pieces[:, 1], H - pieces[:, 1]])
    on_wall = (to_wall < 1e-9).reshape(len(sc.parts), s1.layout.n_mesh).sum(axis=1)
    assert on_wall.min() >= 2                                           # every cut still a straight edge on a wall
    np.testing.assert_allclose(s1.layout.hard_radii, r1[nf:nf + nh], rtol=1e-15)
    assert 0.015 < np.std(r1 / r0 - 1.0) < 0.045                      # 111 draws of std 0.03: ±50 % is > 4σ
    ratio = _piece_areas(s1) / _piece_areas(s0)
    whole = np.array([outline is None for _, _, outline in scattered_bodies(sc, 6)[0]])
    # full discs kept whole: area ∝ r² exactly (the same mesh scaled)
    np.testing.assert_allclose(ratio[:nf][whole[:nf]], (r1[:nf] / r0[:nf])[whole[:nf]] ** 2, rtol=1e-9)
    # every trimmed body (the pieces, and full discs the radius scatter pushed into a wall):
    # the exact area of its scattered disc in the cavity, within the 36-gon's chordal error
    # (≤ 0.6 %, as for the unscattered pieces above)
    box = (0.0, 0.0, W, H)
    soft = np.r_[0:nf, nf + nh:len(r0)]
    exact = disc_box_area(c1[soft], r1[soft], box) / disc_box_area(c[soft], r0[soft], box)
    np.testing.assert_allclose(ratio[~whole], exact[~whole], rtol=0.006)
    assert (~whole[:nf]).any() and whole[:nf].sum() > nf // 2          # some full discs were pushed into a wall
    assert np.abs(ratio[nf:] - 1.0).max() > 0.02                       # the pieces did change


def test_scattered_bodies_follow_the_trimming_rules():
    """The rules of ``fixture.scattered_bodies``, on a cavity 40 × 30 mm with zero-scatter
    imperfections (so the rules act on the scene's own geometry): a soft disc across a wall
    by more than TRIM_FRACTION·h is trimmed there (two walls: a corner piece with two straight
    edges), one across by less is kept whole and moved in to touch it, a trimmed part whose
    disc no longer crosses a wall becomes whole, a hard disc across a wall is moved in, and a
    part with under 5 % of its disc in the cavity is refused — at scene creation already."""
    from granular_cli.errors import InputError
    from granular_cli.fabrication.trimming import piece_outline
    from granular_cli.sim.fixture import TRIM_FRACTION, scattered_bodies

    W, H, R, r = 40.0, 30.0, 6.0, 2.4
    rings = 6
    h = 2 * math.pi * R / (6 * rings)
    small = 0.5 * TRIM_FRACTION * h
    discs = (DiscDoc(kind="L", x=20.0, y=H - R + 1.0, radius=R),          # 1 mm into the top wall: trimmed
             DiscDoc(kind="L", x=R - small, y=12.0, radius=R),            # a hair into the left wall: moved in
             DiscDoc(kind="L", x=W - R + 1.0, y=R - 1.0, radius=R),       # into the right and bottom walls: corner
             DiscDoc(kind="S", x=W - r + 0.2, y=20.0, radius=r),          # hard, 0.2 mm into the right wall
             DiscDoc(kind="L", x=R - small, y=H - R + 1.0, radius=R))     # deep into the top, a hair into the left
    clear = ScenePart(part=7, shape="segment", centre=(20.0, 12.0), radius=R,     # its disc is inside now
                      outline=tuple(piece_outline((20.0, 12.0), R, (0.0, 0.0, W, H))))
    zero = (SceneImperfection(kind="radius", scatter=0.0),)
    sc = Scene(geometry="fixture", a1=(W, 0.0), a2=(0.0, H), discs=discs, parts=(clear,), thickness_mm=1.0,
               soft_material=scene_material(SOFT), hard_material=scene_material(HARD),
               loading=SceneLoading(theta_deg=90.0, path=(-0.02,), d_strain=0.01),
               resolution=SceneResolution(rings=rings), imperfections=zero)
    soft, hard_c, hard_r = scattered_bodies(sc, rings)
    (c0, _, o0), (c1, _, o1), (c2, _, o2), (c4, _, o4), (c3, _, o3) = soft
    assert o0 is not None and sum(1 for v in o0 if v[2] == 0.0) == 1 and max(v[1] for v in o0) == pytest.approx(H)
    assert o1 is None and c1[0] == pytest.approx(R)                       # touches the left wall
    assert o2 is not None and sum(1 for v in o2 if v[2] == 0.0) == 2       # two straight edges: a corner
    assert o3 is None and np.allclose(c3, (20.0, 12.0))                    # whole again, unmoved
    assert hard_c[0, 0] == pytest.approx(W - r) and hard_r[0] == r
    # cut by the top only, after it was moved off the left wall it barely crossed: no sliver edge
    assert o4 is not None and sum(1 for v in o4 if v[2] == 0.0) == 1 and c4[0] == pytest.approx(R)
    # and meshed: every node of a trimmed piece inside the cavity
    system, x = build_system(sc)
    L = system.layout
    for b in (0, 2):
        nodes = x[L.body_nodes(b)]
        assert nodes[:, 0].min() > -1e-9 and nodes[:, 0].max() < W + 1e-9 and nodes[:, 1].max() < H + 1e-9
    far = Scene(**{**sc.model_dump(), "discs": (DiscDoc(kind="L", x=20.0, y=H + R - 0.3, radius=R),)})
    with pytest.raises(InputError, match="under 5 %"):
        scattered_bodies(far, rings)
    # a scatter that would carry parts out is refused by the scene document itself (a quarter of the
    # smallest radius), before scene_from_specimen applies it
    with pytest.raises(ValueError, match="position scatter = 50; valid: 0 … 0.6 mm"):
        scene_from_specimen(make_specimen(make_design(), (2, 1)), SOFT, HARD,
                            imperfections=(SceneImperfection(kind="position", scatter=50.0),))


def test_imperfection_streams_are_independent():
    """Radius and position scatter with the same seed draw different normals, and neither is
    the scene's jitter stream (default_rng(seed))."""
    from granular_cli.sim.imperfections import apply_imperfections

    c, r = np.zeros((50, 2)), np.ones(50)
    _, r1 = apply_imperfections(c, r, (SceneImperfection(kind="radius", scatter=1.0, seed=3),))
    c1, _ = apply_imperfections(c, r, (SceneImperfection(kind="position", scatter=1.0, seed=3),))
    jitter = np.random.default_rng(3).standard_normal((50, 2))             # the scene's stream for seed 3
    assert not np.allclose(r1 - 1.0, jitter[:, 0]) and not np.allclose(r1 - 1.0, jitter.ravel()[:50])
    assert not np.allclose(c1, jitter)
    assert not np.allclose(r1 - 1.0, c1.ravel()[:50]) and not np.allclose(r1 - 1.0, c1[:, 0])


def test_fixture_with_imperfections_runs_clean(specimen):
    """Radius and position scatter in the fixture: no NaN, energy non-increasing within every
    increment, every increment converged."""
    imp = (SceneImperfection(kind="radius", scatter=0.01, seed=1),
           SceneImperfection(kind="position", scatter=0.05, seed=2))
    sc = scene_from_specimen(make_specimen(make_design(), (2, 1)), SOFT, HARD, strain=-0.03, d_strain=0.01,
                             resolution=SceneResolution(rings=3, max_iterations=200), imperfections=imp)
    r = simulate(sc)
    assert "imperfections" in r.effects
    assert r.converged.all() and np.all(np.isfinite(r.stress_MPa))
    for hist in r.energy_histories:
        for h in hist:
            assert np.all(np.diff(h) <= 1e-12 * max(1.0, abs(h[0])))


def test_walls_derivatives_and_plate_stress_match_finite_differences():
    sc = _block_scene(w=8.0, h=10.0, W0=20.0, strain=-0.05)
    system, x = build_system(sc)
    walls = next(p for p in system.pieces if isinstance(p, Walls))
    rng = np.random.default_rng(3)
    x = x @ np.diag([1.0, 0.97]).T + 0.01 * rng.standard_normal(x.shape)   # pressed on the plate and the floor
    x[:, 0] += 6.05                                                         # and into the right wall
    F = applied_gradient(90.0, -0.05)
    ev = walls.evaluate(x, F, 2)
    assert ev.energy > 0 and walls.plate_force(x, F) > 0
    v = rng.standard_normal(x.size)
    h = 1e-6
    Ep = walls.evaluate((x.ravel() + h * v).reshape(-1, 2), F, 1)
    Em = walls.evaluate((x.ravel() - h * v).reshape(-1, 2), F, 1)
    assert (Ep.energy - Em.energy) / (2 * h) == pytest.approx(ev.grad @ v, rel=1e-6)
    import scipy.sparse as sp

    H = sp.csr_matrix((ev.hess[2], (ev.hess[0], ev.hess[1])), shape=(x.size, x.size))
    assert np.allclose((Ep.grad - Em.grad) / (2 * h), H @ v, rtol=1e-5, atol=1e-8)
    # ∂E/∂F̄₂₂ = H0 ∂E/∂y_plate = −H0 f_plate
    dF = np.zeros((2, 2))
    dF[1, 1] = 1e-7
    dE = (walls.evaluate(x, F + dF, 1).energy - walls.evaluate(x, F - dF, 1).energy) / 2e-7
    assert ev.dW_dF[1, 1] == pytest.approx(dE, rel=1e-6)
    assert ev.dW_dF[1, 1] == pytest.approx(-sc.a2[1] * walls.plate_force(x, F), rel=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_compiled_walls_are_the_numpy_form(seed):
    """kernels.wall_loop against Walls.reference_evaluate on pressed random states: the same
    sums in another order, so equal to rounding (1e-12 relative)."""
    sc = _block_scene(w=8.0, h=10.0, W0=20.0, strain=-0.05)
    system, x = build_system(sc)
    walls = next(p for p in system.pieces if isinstance(p, Walls))
    rng = np.random.default_rng(seed)
    x = x @ np.diag([1.0, 0.97]).T + 0.02 * rng.standard_normal(x.shape)
    x[:, 0] += rng.uniform(-6.1, 6.1)                                       # into one side wall or the other
    F = applied_gradient(90.0, -0.05)
    for order in (1, 2):
        a, b = walls.evaluate(x, F, order), walls.reference_evaluate(x, F, order)
        assert a.energy > 0 and a.energy == pytest.approx(b.energy, rel=1e-12)
        np.testing.assert_allclose(a.grad, b.grad, rtol=0, atol=1e-12 * np.abs(b.grad).max())
        np.testing.assert_allclose(a.dW_dF, b.dW_dF, rtol=1e-12, atol=0)
        if order == 2:
            kb = {}
            for r, v in zip(b.hess[0].tolist(), b.hess[2].tolist()):
                kb[r] = kb.get(r, 0.0) + v
            ka2 = {}
            for r, v in zip(a.hess[0].tolist(), a.hess[2].tolist()):
                ka2[r] = ka2.get(r, 0.0) + v
            assert ka2.keys() == kb.keys() and all(ka2[r] == pytest.approx(kb[r], rel=1e-12) for r in kb)


def _block_scene(w, h, W0, strain, d_strain=0.01, rings=6):
    """A w × h block of DM60 on the floor of a W0 × h cavity (not touching the side walls)."""
    x0 = 0.5 * (W0 - w)
    square = ((x0, 0.0, 0.0), (x0 + w, 0.0, 0.0), (x0 + w, h, 0.0), (x0, h, 0.0))
    part = ScenePart(part=1, shape="polygon", centre=(x0 + 0.5 * w, 0.5 * h), radius=math.hypot(w, h), outline=square)
    return Scene(geometry="fixture", a1=(W0, 0.0), a2=(0.0, h), discs=(), parts=(part,), thickness_mm=1.0,
                 soft_material=scene_material(SOFT), hard_material=scene_material(HARD),
                 loading=SceneLoading(theta_deg=90.0, path=(strain,), d_strain=d_strain),
                 resolution=SceneResolution(rings=rings, max_iterations=200), snapshot_every=1)


def test_block_between_the_walls_follows_the_uniaxial_plane_stress_curve():
    # frictionless floor and plate, free sides: homogeneous uniaxial stress, which CST elements
    # represent exactly — σ_eng = plate force / W0 must be P11 of the material's curve
    # (times w/W0, the block's share of the cavity width) at the block's own strain.  The
    # block's strain lags the plate's by the penalty penetration at the two walls (about the
    # smoothing width w_s = h/penalty each, here ≈ 0.006–0.008 mm, i.e. 1.7e-3 of strain on a
    # 10 mm block): it is checked separately, then the stress is compared at the block's
    # mean element strain within 1 % (the corner nodes leave ~0.2 % non-uniformity).
    w, h, W0 = 8.0, 10.0, 20.0
    sc = _block_scene(w=w, h=h, W0=W0, strain=-0.05)
    r = simulate(sc)
    assert r.converged.all() and np.all(np.isfinite(r.stress_MPa))
    system, _ = build_system(sc)
    el = system.pieces[0]
    block = []
    for eps, x, _ in r.frames[1:]:
        assert -x[:, 1].min() < 0.02 and x[:, 1].max() - (1 + eps) * h < 0.02      # penetration < 0.02 mm
        block.append(float(el.area @ el.deformation(x)[:, 1, 1] / el.area.sum()) - 1.0)
    block = np.array(block)
    assert np.all(np.abs(block - r.strain) < 0.003)
    expected = uniaxial_plane_stress(SOFT, block) * w / W0
    assert np.allclose(r.stress_MPa, expected, rtol=0.01)
    for hist in r.energy_histories:
        for e in hist:
            assert np.all(np.diff(e) <= 1e-12 * max(1.0, abs(e[0])))


def test_disc_between_two_walls_follows_the_line_contact_compliance():
    # A disc (radius R) pressed between rigid frictionless plates, plane stress: Johnson,
    # Contact Mechanics (1985) §5.6 gives the approach of the plates for a force f per unit
    # thickness as δ = (2f/πE)(2 ln(4R/a) − 1), a = √(4fR/πE) the contact half-width (linear,
    # small strain; E* = E in plane stress on a rigid plate).  Our mesh puts only a few
    # boundary nodes inside 2a and DM60 is non-linear, so the tolerance is 15 % on f at a
    # given δ (measured: −7 % at δ/2R = 1 %, +2 % at 4 %) — order and trend, not the contact detail.
    R = 6.0
    sc = Scene(geometry="fixture", a1=(4 * R, 0.0), a2=(0.0, 2 * R), discs=(DiscDoc(kind="L", x=2 * R, y=R, radius=R),),
               thickness_mm=1.0, soft_material=scene_material(SOFT), hard_material=scene_material(HARD),
               loading=SceneLoading(theta_deg=90.0, path=(-0.04,), d_strain=0.01),
               resolution=SceneResolution(rings=8, max_iterations=200), snapshot_every=1)
    r = simulate(sc)
    assert r.converged.all() and np.all(np.isfinite(r.stress_MPa))
    force = -r.stress_MPa * 4 * R                       # plate force per unit thickness, N/mm
    assert np.all(force > 0) and np.all(np.diff(force) > 0)          # compressive, stiffening with δ
    E = small_strain_modulus(sc.soft_material)
    for eps, f in zip(r.strain, force):
        johnson = line_contact_force(-eps * 2 * R, R, E)
        assert f == pytest.approx(johnson, rel=0.15), (eps, f, johnson)
    for hist in r.energy_histories:
        for e in hist:
            assert np.all(np.diff(e) <= 1e-12 * max(1.0, abs(e[0])))


def test_finite_fingerprint_of_the_undeformed_specimen_is_the_lattice_one(specimen):
    from granular_cli.sim.fixture import fixture_pattern_matcher

    sc = scene_from_specimen(specimen, SOFT, HARD)
    system, _ = build_system(sc)
    x = system.layout.reference_points()
    match = fixture_pattern_matcher(sc, system.layout, system.space, "P8'", "P7'", 0.4)
    assert match(x, np.eye(2)) == pytest.approx(0.0, abs=1e-6)       # the squeezed start at ε = 0


def test_fixture_space_candidates_equal_brute_force():
    rng = np.random.default_rng(0)
    c = rng.uniform(0, 50, (40, 2))
    r = rng.uniform(1, 4, 40)
    sp = FixtureSpace(50.0, 50.0)
    i, j, n = sp.candidates(np.eye(2), c, r, c, r, 0.5, same=True)
    brute = {(a, b) for a in range(40) for b in range(a + 1, 40) if np.linalg.norm(c[a] - c[b]) < r[a] + r[b] + 0.5}
    assert set(zip(i.tolist(), j.tolist())) == brute and not n.any()
    i, j, _ = sp.candidates(np.eye(2), c, r, c, r, 0.5, same=True, ordered=True)
    assert len(i) == 2 * len(brute)


@pytest.mark.parametrize("mu", [0.0, 0.1])
def test_paper_specimen_to_modest_strain_converges(specimen, mu):
    # ε = −0.03 at 4 rings (5622 dof, + 66 rotations with friction): a few seconds; the specimen
    # is floppy there (σ_eng ≈ 0, docs/sim.md), 25–120 Newton iterations per increment
    res = SceneResolution(rings=4, max_iterations=200)
    r = simulate(scene_from_specimen(specimen, SOFT, HARD, strain=-0.03, mu=mu, mu_wall=mu, resolution=res))
    assert r.converged.all(), r.strain[~r.converged]
    assert np.all(np.isfinite(r.stress_MPa)) and all(np.all(np.isfinite(f[1])) for f in r.frames)
    assert np.all(r.stress_MPa <= 1e-9)                                 # never tensile
    assert np.all(r.min_hard_gap_mm > -0.01 * 4.8)                      # no hard disc passes through another
    for hist in r.energy_histories:
        for e in hist:
            assert np.all(np.diff(e) <= 1e-12 * max(1.0, abs(e[0])))
    assert r.order_parameter[0] == 0.0                                  # P8': no hard partners at the start
    # σ_eng ≈ 0 at the increment after the hold (the floppy start; with friction the held packing
    # keeps some load, docs/sim-history.md "Fourteenth session"): the run says so, naming the strains
    idle = np.abs(r.stress_MPa) < 1e-3 * SOFT.G0_MPa
    notes = [w for w in r.warnings if "carried no load" in w]
    assert r.stress_MPa[0] < -1e-3 * SOFT.G0_MPa                       # held to −0.01: the plate is loaded
    assert idle.any() or mu > 0
    assert len(notes) == int(idle.any())
    if idle.any():
        assert f"at {int(idle.sum())} of {len(r.strain)} increments" in notes[0]


@pytest.mark.slow
def test_paper_specimen_to_minus_0_3_is_stable_and_stiffens(specimen):
    """Issue 7's stability list on the 111-part specimen (4 rings, the paper's μ = 0.1, Δε = 0.02,
    ≈ 12 s a seed), on three seeds of the jitter: to ε = −0.3, every increment converged, no NaN,
    never tensile, no hard disc through another (the penalty's penetration grows with the load:
    ≈ 0.01 mm at −0.3, 0.2 % of 2r), the energy non-increasing within every increment; and the
    paper's σ–ε shape at the coarse points — monotonic and stiffening: the tangent over the last
    0.05 of strain (after the hard discs pair up) over that over −0.05…−0.10 at least 1.5× on
    every seed and 3× on the median of the three.  Measured, seeds 0–7 (eighteenth session):
    1.9, 7.0, 5.6, 4.4, 8.2, 5.9, 5.5, 5.3 — seed 0 takes a softer branch at large strain
    (σ_eng(−0.3) −0.72 against −0.83 … −1.03 MPa).  Which seed takes which branch moves with
    the arithmetic's rounding (the seventeenth session's runs put seed 0 at ≈ 6×, a change of
    rounding at 2.7×), so one seed alone tests the branch, not the model."""
    res = SceneResolution(rings=4, max_iterations=200)
    ratios = []
    for seed in (0, 1, 2):
        r = simulate(scene_from_specimen(specimen, SOFT, HARD, strain=-0.3, mu=0.1, mu_wall=0.1, resolution=res,
                                         seed=seed))
        assert r.converged.all(), (seed, r.strain[~r.converged])
        assert np.all(np.isfinite(r.stress_MPa)) and np.all(r.stress_MPa <= 1e-9)
        assert np.all(r.min_hard_gap_mm > -0.01 * 4.8)
        for hist in r.energy_histories:
            for e in hist:
                assert np.all(np.diff(e) <= 1e-12 * max(1.0, abs(e[0])))

        def s(eps):                     # σ_eng at eps, linear between the increments (Δε = 0.02)
            return float(np.interp(-eps, -np.concatenate([[0.0], r.strain]), np.concatenate([[0.0], r.stress_MPa])))

        assert s(-0.3) < s(-0.2) < s(-0.1) < s(-0.05) <= 0.0, seed
        ratios.append((s(-0.25) - s(-0.3)) / (s(-0.05) - s(-0.1)))
        assert ratios[-1] >= 1.5, (seed, ratios)
        assert r.order_parameter[-1] > 0.5, seed                          # the hard discs have paired up
    assert np.median(ratios) >= 3.0, ratios


@pytest.mark.parametrize("content", [None, "{not json", '{"model": "cell", "strain": [-0.1], "stress_MPa": [-0.1], '
                                     '"wall_s": 1}', '{"model": "full", "strain": [-0.01], "stress_MPa": [-0.01], '
                                     '"wall_s": 1, "hold_strain": -0.01}',
                                     '{"model": "full", "strain": [-0.02], "stress_MPa": [-0.01], "wall_s": 1, '
                                     '"hold_strain": -0.01, "cavity_mm": [10, 10], "hard_radius_mm": 1, '
                                     '"centroids": {"strain": [-0.02], "kinds": ["S", "S"], "xy_mm": [[[1, 1]]]}}',
                                     '{"model": "full", "strain": [-0.02], "stress_MPa": [-0.01], "wall_s": 1, '
                                     '"hold_strain": -0.01, "cavity_mm": [10, 10], "hard_radius_mm": 1, '
                                     '"centroids": {"strain": [-0.02], "kinds": ["S"], "xy_mm": [[[1, 1, 1]]]}}'])
def test_bench_fixture_refuses_a_bad_calculix_reference_before_running(tmp_path, content):
    """benchmarks/bench_fixture.py --ccx: a missing, corrupt, unit-cell or hold-only reference is
    refused in one line with exit code 2 before the run, and no --json is written."""
    import subprocess
    import sys
    from pathlib import Path

    ref = tmp_path / "ref.json"
    if content is not None:
        ref.write_text(content)
    out = tmp_path / "out.json"
    script = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_fixture.py"
    p = subprocess.run([sys.executable, str(script), "--strain", "-0.01", "--rings", "3", "--ccx", str(ref),
                        "--json", str(out)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2, p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and str(ref) in p.stderr and "Traceback" not in p.stderr
    assert p.stdout == "" and not out.exists()


def test_bench_fixture_refuses_a_bad_second_reference_before_running(tmp_path):
    """--ccx repeated (CalculiX's mesh levels): every reference is checked before the run — a
    good first and a corrupt second still give one line naming the bad file, exit 2, no output."""
    import subprocess
    import sys
    from pathlib import Path

    good, bad = tmp_path / "good.json", tmp_path / "bad.json"
    good.write_text('{"model": "full", "strain": [-0.01, -0.02], "stress_MPa": [-0.01, -0.02], "wall_s": 1, '
                    '"hold_strain": -0.01}')
    bad.write_text("{not json")
    out = tmp_path / "out.json"
    script = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_fixture.py"
    p = subprocess.run([sys.executable, str(script), "--strain", "-0.01", "--rings", "3", "--ccx", str(good),
                        "--ccx", str(bad), "--json", str(out)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2, p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and str(bad) in p.stderr and str(good) not in p.stderr
    assert p.stdout == "" and not out.exists()


def test_bench_fixture_scores_calculix_pairing_as_the_simulator_does():
    """bench_fixture.py --ccx scores CalculiX's outcome with the simulator's observable: of
    three hard discs (r = 1 mm) two touching within 2 % and one apart, the dimer fraction is
    2/3; pressed into a triangle, each with two partners, it is 0."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_fixture.py"
    spec = importlib.util.spec_from_file_location("bench_fixture", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    pair = [[2.0, 5.0], [4.01, 5.0], [8.0, 5.0], [5.0, 9.0]]
    chain = [[2.0, 5.0], [4.01, 5.0], [3.005, 5.0 + 2.01 * np.sqrt(3.0) / 2], [5.0, 9.0]]
    ref = {"cavity_mm": [10.0, 10.0], "hard_radius_mm": 1.0,
           "centroids": {"strain": [-0.01, -0.02], "kinds": ["S", "S", "S", "L"], "xy_mm": [pair, chain]}}
    strains, dimers = bench._ccx_pairing(ref)
    np.testing.assert_allclose(strains, [-0.01, -0.02])
    np.testing.assert_allclose(dimers, [2 / 3, 0.0])
    assert bench._ccx_pairing({"strain": [-0.1]}) is None                  # an older reference: no centroids
    assert bench._ccx_pairing({**ref, "centroids": {"strain": [], "kinds": [], "xy_mm": []}}) is None  # no frd data


def test_no_friction_is_lagged_from_the_stress_free_start(monkeypatch):
    """The start's contacts are tangent: its seeded jitter presses some pieces into the walls
    (whose gaps are read directly, not through candidate lists), and lagging those jitter-level
    normal forces as friction held the first increment for 87–174 Newton iterations against
    40–46 (docs/sim-history.md, "Seventh session").  The first increment lags nothing — also when it is
    cut back and restarted from the start — and every later one lags the contacts it starts
    from."""
    from granular_cli.sim.friction import Friction

    sc = scene_from_specimen(make_specimen(make_design(), (2, 1)), SOFT, HARD, strain=-0.02, d_strain=0.01,
                             mu=0.1, mu_wall=0.1)
    system, x = build_system(sc)
    friction = next(p for p in system.pieces if isinstance(p, Friction))
    system.anchor(x, np.eye(2))
    assert len(friction.c.lam) > 0                     # the jitter does press pieces into the walls
    system.anchor(x, np.eye(2), at_rest=True)
    assert len(friction.c.lam) == 0

    seen = []
    anchor = Friction.anchor

    def recording(self, x0, F0, at_rest=False):
        anchor(self, x0, F0, at_rest)
        seen.append((bool(at_rest), len(self.c.lam)))

    monkeypatch.setattr(Friction, "anchor", recording)
    r = simulate(sc)
    assert r.converged.all()
    lead = next(k for k, (rest, _) in enumerate(seen) if not rest)    # the anchors at the start (cut-backs)
    assert lead >= 1 and all(n == 0 for _, n in seen[:lead])
    assert not any(rest for rest, _ in seen[lead:]) and seen[-1][1] > 0


@pytest.mark.parametrize("args, word", [(("--hard-modulus", "nan"), "--hard-modulus"),
                                        (("--hard-modulus", "-5"), "--hard-modulus"),
                                        (("--hard-modulus", "inf"), "--hard-modulus"),
                                        (("--specimen", "--hard-modulus", "100"), "are for the unit cell"),
                                        (("--specimen", "--restrain-rotation"), "are for the unit cell"),
                                        (("--restrain-rotation", "--free-rotation"), "not allowed with")])
def test_ccx_reference_refuses_a_bad_hard_modulus_before_running(tmp_path, args, word):
    """benchmarks/ccx_reference.py: a NaN, infinite or negative --hard-modulus, the unit-cell
    options with --specimen, or both rotation options are refused by argparse (exit 2, the
    option named) before CalculiX runs; no result is written."""
    import subprocess
    import sys
    from pathlib import Path

    out = tmp_path / "ref.json"
    script = Path(__file__).resolve().parents[2] / "benchmarks" / "ccx_reference.py"
    p = subprocess.run([sys.executable, str(script), *args, "-o", str(out)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2, p.stderr
    assert word in p.stderr and "Traceback" not in p.stderr and not out.exists()


@pytest.mark.parametrize("bad", ["missing", "corrupt", "no-modulus", "other-mu", "bad-mu", "infinite-modulus",
                                 "text-strain", "unequal", "out-of-range", "a-list"])
def test_the_deformable_hard_benchmark_refuses_a_bad_reference_before_running(tmp_path, bad):
    """benchmarks/bench_deformable_hard.py --ccx-hard: a missing or corrupt file, one without
    hard_E_MPa or with an infinite one, of another or a malformed μ, with non-numeric, unequal
    or out-of-range strains, or a list: argparse's exit 2 naming the file, nothing on stdout."""
    import json
    import subprocess
    import sys
    from pathlib import Path

    path = tmp_path / f"{bad}.json"
    doc = {"hard_E_MPa": 100.0, "mu": 0.0, "strain": [-0.1, -0.2], "stress_MPa": [-0.1, -0.2]}
    if bad == "corrupt":
        path.write_text("{not json")
    elif bad == "no-modulus":
        path.write_text(json.dumps({k: v for k, v in doc.items() if k != "hard_E_MPa"}))
    elif bad == "other-mu":
        path.write_text(json.dumps({**doc, "mu": 0.1}))
    elif bad == "bad-mu":
        path.write_text(json.dumps({**doc, "mu": "abc"}))
    elif bad == "infinite-modulus":
        path.write_text(json.dumps({**doc, "hard_E_MPa": "inf"}))
    elif bad == "text-strain":
        path.write_text(json.dumps({**doc, "strain": ["a", "b"]}))
    elif bad == "unequal":
        path.write_text(json.dumps({**doc, "strain": [-0.1, -0.2, -0.3]}))
    elif bad == "out-of-range":
        path.write_text(json.dumps({**doc, "strain": [-0.3, -0.4]}))
    elif bad == "a-list":
        path.write_text(json.dumps([doc]))
    script = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_deformable_hard.py"
    p = subprocess.run([sys.executable, str(script), "--ccx-hard", str(path)], capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 2 and path.name in p.stderr and "Traceback" not in p.stderr and p.stdout == ""


@pytest.mark.parametrize("args, word", [(["--ccx", "CORRUPT"], "--ccx"), (["--ccx", "OTHER_MU"], "--ccx"),
                                        (["--moduli", "100,x"], "--moduli"), (["--moduli", "-5"], "--moduli")])
def test_the_deformable_hard_benchmark_refuses_a_bad_vero_reference_or_moduli(tmp_path, args, word):
    """benchmarks/bench_deformable_hard.py: --ccx (VeroWhite's CalculiX result) is checked as
    --ccx-hard is, and --moduli must be moduli > 0: argparse's exit 2 naming the option."""
    import json
    import subprocess
    import sys
    from pathlib import Path

    (tmp_path / "corrupt.json").write_text("{not json")
    (tmp_path / "other.json").write_text(json.dumps({"mu": 0.1, "strain": [-0.1, -0.2], "stress_MPa": [-0.1, -0.2]}))
    args = [{"CORRUPT": str(tmp_path / "corrupt.json"), "OTHER_MU": str(tmp_path / "other.json")}.get(v, v)
            for v in args]
    script = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_deformable_hard.py"
    p = subprocess.run([sys.executable, str(script), *args], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and word in p.stderr and "Traceback" not in p.stderr and p.stdout == ""


@pytest.mark.parametrize("bad", ["suffix", "no-reference", "folder"])
def test_the_deformable_hard_benchmark_refuses_a_bad_plot_before_running(tmp_path, bad):
    """benchmarks/bench_deformable_hard.py --plot: an unknown suffix, no --ccx-hard to plot, or an
    unwritable place: argparse's exit 2 naming --plot, nothing on stdout, no file."""
    import json
    import subprocess
    import sys
    from pathlib import Path

    ref = tmp_path / "e100.json"
    ref.write_text(json.dumps({"hard_E_MPa": 100.0, "mu": 0.0, "strain": [-0.1, -0.2], "stress_MPa": [-0.1, -0.2]}))
    (tmp_path / "file").write_text("")
    plot = {"suffix": tmp_path / "curves.jpg", "no-reference": tmp_path / "curves.png",
            "folder": tmp_path / "file" / "curves.png"}[bad]
    args = ["--plot", str(plot)] + ([] if bad == "no-reference" else ["--ccx-hard", str(ref)])
    script = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_deformable_hard.py"
    p = subprocess.run([sys.executable, str(script), *args], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "--plot" in p.stderr and "Traceback" not in p.stderr and p.stdout == ""
    assert not plot.exists()


@pytest.mark.parametrize("args, word", [(("--specimen", "--jitter", "0.1"), "--jitter"),
                                        (("--specimen", "--jitter", "nan"), "--jitter"),
                                        (("--specimen", "--jitter", "0.001", "--seed", "-1"), "--seed"),
                                        (("--jitter", "-0.001"), "--jitter"),
                                        (("--jitter", "0.001", "--seed", "-2"), "--seed")])
def test_ccx_reference_refuses_a_bad_jitter_before_running(tmp_path, args, word):
    """benchmarks/ccx_reference.py: a jitter beyond the bound, NaN or negative, or a negative
    seed — for the specimen and (since the thirteenth session) the unit cell — is refused by
    argparse (exit 2, the option named) before CalculiX runs, and no result is written."""
    import subprocess
    import sys
    from pathlib import Path

    out = tmp_path / "ref.json"
    script = Path(__file__).resolve().parents[2] / "benchmarks" / "ccx_reference.py"
    p = subprocess.run([sys.executable, str(script), *args, "-o", str(out)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2, p.stderr
    assert word in p.stderr and "Traceback" not in p.stderr and not out.exists()


@pytest.mark.parametrize("args, word", [(("--mu", "nan"), "--mu nan"), (("--strain", "0.1"), "--strain 0.1"),
                                        (("--rings", "1"), "--rings 1"), (("--d-strain", "0"), "--d-strain 0.0"),
                                        (("--plot", "x.pdf"), "--plot x.pdf"),
                                        (("--plot", "/nonexist/x.png"), "--plot /nonexist/x.png"),
                                        (("--plot", "/proc/x.png"), "--plot /proc/x.png")])
def test_the_iterations_diagnostic_refuses_bad_input(args, word):
    """benchmarks/iterations.py: a NaN μ, a tensile strain, one ring, a zero increment, or a plot
    of another format or in a folder that is missing or takes no files: one line on stderr
    naming the value, exit 2, before any run."""
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parents[2] / "benchmarks" / "iterations.py"
    p = subprocess.run([sys.executable, str(script), *args], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and p.stdout == ""
    assert word in p.stderr and "Traceback" not in p.stderr and len(p.stderr.strip().splitlines()) == 1


def test_the_iterations_diagnostic_accounts_for_every_iteration():
    """benchmarks/iterations.py on a short specimen run (3 rings to −0.02, one increment): the
    iterations its per-solve table sums to are the run's own, and every step is accounted for."""
    import re
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parents[2] / "benchmarks" / "iterations.py"
    p = subprocess.run([sys.executable, str(script), "--strain", "-0.02", "--rings", "3"], capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    run = int(re.search(r"-0\.02: (\d+) iterations", p.stdout).group(1))
    rows = [line.split() for line in p.stdout.splitlines() if re.match(r"\s+\d+\s+-\d\.\d+\s", line)]
    total = int(re.search(r"all: (\d+) iterations", p.stdout).group(1))
    assert run > 0 and sum(int(r[2]) for r in rows) == total == run
    assert all(0.0 <= float(r[3]) <= 1.0 and float(r[4]) >= 1.0 for r in rows)


def test_the_iterations_diagnostic_refuses_a_reference_without_centroids(tmp_path):
    """benchmarks/iterations.py --ccx: a CalculiX result without its parts' centroids (an older
    file) cannot be compared for flow: refused in one line, exit 2, before the run."""
    import json
    import subprocess
    import sys
    from pathlib import Path

    ref = tmp_path / "old.json"
    ref.write_text(json.dumps({"model": "full", "strain": [-0.011, -0.02], "stress_MPa": [-0.001, -0.002],
                               "wall_s": 1.0, "hold_strain": -0.01}))
    script = Path(__file__).resolve().parents[2] / "benchmarks" / "iterations.py"
    p = subprocess.run([sys.executable, str(script), "--ccx", str(ref)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and p.stdout == ""
    assert "no parts' centroids" in p.stderr and "Traceback" not in p.stderr


@pytest.mark.parametrize("args, word", [(["--runs", "0"], "--runs"), (["--seeds", "x"], "--seeds"),
                                        (["--seeds", "3-1"], "--seeds"), (["--level", "huge"], "--level")])
def test_the_specimen_cli_benchmark_refuses_bad_input(args, word):
    """benchmarks/bench_specimen_cli.py: no runs, seeds that are not a range or list (or an empty
    range), or an unknown level: one line on stderr naming the value, exit 2, before any scene."""
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_specimen_cli.py"
    p = subprocess.run([sys.executable, str(script), *args], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and p.stdout == ""
    assert word in p.stderr and "Traceback" not in p.stderr and len(p.stderr.strip().splitlines()) == 1
