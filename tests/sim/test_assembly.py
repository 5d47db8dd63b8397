"""The Hessian's assembly: the elements add their blocks straight into the CSC values
(``System._sink``, ``SoftElasticity.accumulates``) — the same matrix, to the last bit, as a
scatter of their blocks, before and after a contact grows the pattern, with one fixed piece
(rigid hard discs) or two (meshed hard discs)."""

from __future__ import annotations

import numpy as np
import pytest

from granular_cli.documents import SceneResolution
from granular_cli.fabrication import make_specimen
from granular_cli.geometry.design import make_design
from granular_cli.materials import shipped_material
from granular_cli.sim import scene_from_design, scene_from_specimen
from granular_cli.sim.simulate import build_system

DM60, VERO = shipped_material("DM60"), shipped_material("VeroWhite")


def _scenes():
    spec = make_specimen(make_design(), (2, 2))
    return {
        "fixture, rigid hard discs": scene_from_specimen(spec, DM60, VERO, strain=-0.1, mu=0.1, mu_wall=0.1,
                                                         resolution=SceneResolution(rings=3)),
        "unit cell, meshed hard discs": scene_from_design(make_design(), DM60, VERO, strain=-0.1, mu=0.1,
                                                          resolution=SceneResolution(rings=4),
                                                          hard_particles="deformable"),
    }


def _hessians(scene, fused: bool):
    """The Hessians of three states — the start, then squeezed so that contacts outside the
    first pattern press (the pattern grows), then squeezed more — with the elements' blocks
    added in place (fused) or scattered from their triplets."""
    system, x = build_system(scene)
    if not fused:
        system._sink = lambda: (None, None, None)
    n = system.layout.n_geometric
    out = []
    for eps in (0.0, -0.06, -0.15):
        F = np.array([[1.0, 0.0], [0.0, 1.0 + eps]])
        system.F_bar = F
        xs = x.copy()
        xs[:n] = x[:n] @ F.T
        system.refresh(xs)
        for _ in range(2):                  # the second evaluation of a state meets the grown pattern
            E, g, H = system.energy(xs.ravel(), 2)
            out.append((E, g, H))
    return out, system


@pytest.mark.parametrize("name", list(_scenes()))
def test_fused_assembly_is_the_scattered_one_to_the_last_bit(name):
    scene = _scenes()[name]
    fused, system = _hessians(scene, fused=True)
    scattered, _ = _hessians(scene, fused=False)
    assert system._base is not None and len(system._base.key) == (2 if "meshed" in name else 1)
    fixed = [i for i, p in enumerate(system.pieces) if getattr(p, "fixed_pattern", False)]
    assert sorted(system._sink()[0]) == fixed           # the fused run did add every fixed piece in place
    grew = False
    for (E1, g1, H1), (E2, g2, H2) in zip(fused, scattered):
        assert E1 == E2 and np.array_equal(g1, g2)
        assert np.array_equal(H1.indptr, H2.indptr) and np.array_equal(H1.indices, H2.indices)
        assert np.array_equal(H1.data, H2.data)           # bit for bit: the same sums in the same order
        grew |= H1.nnz > fused[0][2].nnz
    assert grew, "no contact outside the first pattern: the growth path was not exercised"


def test_the_fused_path_is_taken_once_the_pattern_exists():
    system, x = build_system(_scenes()["fixture, rigid hard discs"])
    assert system._sink() == (None, None, None)          # no fixed pattern yet: the blocks are scattered
    system.energy(x.ravel(), 2)
    sink, pat, data = system._sink()
    assert list(sink) == [0] and pat is system._base and data.shape == pat.indices.shape
    assert sink[0][1].shape == (system.pieces[0].tri.shape[0] * 36,)


def _entries(rows, cols, n: int) -> set:
    return set((np.asarray(rows, dtype=np.int64) * n + np.asarray(cols, dtype=np.int64)).tolist())


@pytest.mark.parametrize("samples", [0, 2])
def test_the_pieces_hints_hold_every_entry_they_give_until_the_next_refresh(samples):
    """``hessian_hint`` (friction, soft–hard and hard–hard contact): every Hessian entry the
    piece gives at states within the candidate lists' Verlet bound of the refresh — contacts
    pressing and opening, sticking and slipping, discs turning — is in its hint; and the System
    puts the hints in the pattern (``System._current``) before the first Hessian after a refresh,
    so those entries never grow it.  Two hard discs are set touching (the affine start has no
    hard–hard candidate), and the checks count what they compared, so they can fail."""
    spec = make_specimen(make_design(), (2, 2))
    scene = scene_from_specimen(spec, DM60, VERO, strain=-0.1, mu=0.1, mu_wall=0.1,
                                resolution=SceneResolution(rings=3, contact_samples=samples))
    system, x = build_system(scene)
    L = system.layout
    N, n = L.n_dof, L.n_geometric
    F = np.array([[1.0, 0.0], [0.0, 0.95]])
    system.F_bar = F
    xs = x.copy()
    xs[:n] = x[:n] @ F.T
    h0, h1 = L.hard_points()[:2]
    xs[h1] = xs[h0] + [L.hard_radii[0] + L.hard_radii[1] - 0.004, 0.0]     # pressed 4 µm together
    system.refresh(xs)
    system.anchor(xs, F)                            # friction lags the contacts pressing at xs
    hinted = [p for p in system.pieces if hasattr(p, "hessian_hint")]
    assert {type(p).__name__ for p in hinted} == {"Friction", "NodeCircleContact", "HardHardContact"}
    hints = [_entries(*p.hessian_hint(), N) for p in hinted]
    system.refresh(xs)                              # (the hard discs' lists after anchor, as simulate does)
    system.energy(xs.ravel(), 2)                    # the first Hessian: the hints join the pattern
    pat = system._pattern
    cols = np.repeat(np.arange(N), np.diff(pat.indptr))
    in_pattern = _entries(pat.indices, cols, N)
    at_start = set()
    for p in hinted:
        h = p.evaluate(xs, F, 2).hess
        if h is not None:
            at_start |= _entries(h[0], h[1], N)
    bound = 0.5 * min(p.margin for p in system.pieces if hasattr(p, "margin")) / np.sqrt(2.0)
    rng = np.random.default_rng(1)
    given = {type(p).__name__: 0 for p in hinted}
    new_since_start = 0
    for scale in (0.0, 0.3, 0.9):
        y = xs.copy()
        y[:n] += scale * bound * rng.uniform(-1.0, 1.0, size=(n, 2))      # within the Verlet bound
        y[L.rotation_points(), 0] += scale * 0.05 * rng.standard_normal(L.n_hard)   # turns move no contact
        for p, hint in zip(hinted, hints):
            h = p.evaluate(y, F, 2).hess
            if h is None:
                continue
            got = _entries(h[0], h[1], N)
            assert got <= hint, f"{type(p).__name__}: {len(got - hint)} entries outside its hint"
            assert got <= in_pattern, f"{type(p).__name__}: {len(got - in_pattern)} entries outside the pattern"
            given[type(p).__name__] += len(got)
            new_since_start += len(got - at_start)
    assert all(v > 0 for v in given.values()) and given["Friction"] > 100, given
    assert new_since_start > 0          # entries the start did not have: the hint, not the start, held them
