"""The contact candidates of large scenes come from a k-d tree (``geometry.neighbours.close_pairs``): the same
pairs, in the same order, as the dense search the paper's scenes keep — so a large scene's path is
the one the dense search would give.  And a scene too large for the simulator is refused before
anything is built."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from granular_cli.geometry import neighbours as nb
from granular_cli.sim import space as sp
from tests.conftest import one_line_error


def _both(monkeypatch, *args):
    dense = nb.close_pairs(*args)
    monkeypatch.setattr(nb, "DENSE_PAIRS", -1)                 # every search by the tree
    tree = nb.close_pairs(*args)
    monkeypatch.setattr(nb, "DENSE_PAIRS", 400_000)
    return dense, tree


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 60), m=st.integers(1, 60), seed=st.integers(0, 10_000), images=st.booleans())
def test_the_tree_finds_the_dense_search_pairs_in_its_order(n, m, seed, images):
    rng = np.random.default_rng(seed)
    ci, cj = rng.uniform(0, 30, (n, 2)), rng.uniform(0, 30, (m, 2))
    ri, rj = rng.uniform(0.5, 3, n), rng.uniform(0.5, 3, m)
    shifts = np.array([[a * 30.0 + 3 * b, b * 25.0] for a in (-1, 0, 1) for b in (-1, 0, 1)]) if images else None
    with pytest.MonkeyPatch.context() as mp:
        dense, tree = _both(mp, ci, ri, cj, rj, 0.7, shifts)
    assert len(dense) == len(tree) == 3
    for a, b in zip(dense, tree):
        assert np.array_equal(a, b)


def test_the_periodic_cell_and_fixture_searches_agree_either_way(monkeypatch):
    from granular_cli.sim.fixture_space import FixtureSpace

    rng = np.random.default_rng(7)
    c, r = rng.uniform(0, 40, (80, 2)), rng.uniform(1, 3, 80)
    cell = sp.PeriodicCell(np.array([[40.0, 5.0], [0.0, 40.0]]))
    for space in (cell, FixtureSpace(40.0, 40.0)):
        for same, ordered in ((False, False), (True, False), (True, True)):
            monkeypatch.setattr(nb, "DENSE_PAIRS", 400_000)
            dense = space.candidates(np.eye(2), c, r, c, r, 0.5, same=same, ordered=ordered)
            monkeypatch.setattr(nb, "DENSE_PAIRS", -1)
            tree = space.candidates(np.eye(2), c, r, c, r, 0.5, same=same, ordered=ordered)
            assert all(np.array_equal(a, b) for a, b in zip(dense, tree))
            assert len(dense[0]) > 0


def test_a_scene_too_large_for_the_simulator_is_refused_in_one_line(cli, tmp_path):
    """A 1 × 3000 cell (9000 discs, 1.3 million unknowns at 8 rings) ran the machine's 24 GB out."""
    d, s = tmp_path / "design.json", tmp_path / "big.json"
    assert cli("design", "-o", d).returncode == 0
    assert cli("scene", d, "--cells", "1x3000", "--strain", "-0.01", "-o", s).returncode == 0
    one_line_error(cli("simulate", s), "1,320,000 unknowns", "limit of 400,000", "valid: fewer cells")
