"""Transformation pairs and their density-feasible windows (paper §4.1)."""

import json

import numpy as np
import pytest

from granular_cli.errors import PatternError
from granular_cli.geometry import FAMILIES, compact_chi
from granular_cli.geometry.pairs import get_pair, pairs_in_group


def test_group_1_2_gives_exactly_the_papers_four_pairs():
    names = {p.name for p in pairs_in_group("1:2")}
    assert names == {"P8'->P7'", "P8'->P3'", "P7'->P3'", "P3'->P7'"}


@pytest.mark.parametrize("pair", ["P8'->P7'", "P8'->P3'", "P7'->P3'", "P3'->P7'"])
def test_window_agrees_with_a_dense_scan(pair):
    """Root finding must not miss a sign change a fine grid sees (the piecewise-one-root assumption)."""
    p = get_pair(pair)
    chis = np.linspace(compact_chi("P8") + 1e-6, 1 - 1e-6, 4001)
    gain = np.array([p.final.density(c) - p.initial.density(c) for c in chis])
    inside = np.array([p.feasible(c) for c in chis])
    # away from the roots themselves (grid spacing ~2e-4) feasibility equals gain > 0
    near_root = np.zeros_like(inside)
    for lo, hi in p.density_window:
        near_root |= (np.abs(chis - lo) < 1e-3) | (np.abs(chis - hi) < 1e-3)
    assert np.array_equal(inside[~near_root], (gain > 0)[~near_root])


def test_crossing_of_p7_and_p3_is_a_root():
    p = get_pair("P7'->P3'")
    (lo, hi), = p.density_window
    assert FAMILIES["P3'"].density(lo) == pytest.approx(FAMILIES["P7'"].density(lo), abs=1e-14)
    assert get_pair("P3'->P7'").density_window[0][1] == pytest.approx(lo, abs=1e-15)


def test_p8_never_final():
    for p in pairs_in_group("1:2"):
        assert p.final.name != "P8'"


@pytest.mark.parametrize("text", ["P8'->P4'", "P4'->P8'"])
def test_cross_group_pair_lists_valid_pairs(text):
    with pytest.raises(PatternError, match="crosses groups.*valid pairs: P8'->P7'"):
        get_pair(text)


def test_infeasible_pair():
    with pytest.raises(PatternError, match="never raises"):
        get_pair("P7'->P8'")


def test_goncu_square_to_p1_is_a_pair_of_group_1_1():
    """Beyond the paper: Goncu's square crystal P4' -> P1' (1:1); the final cell holds two initial cells."""
    from granular_cli.geometry.design import theta_of

    names = {p.name for p in pairs_in_group("1:1")}
    assert names == {"P4'->P1'", "P1'->P4'"}
    (lo, hi), = get_pair("P4'->P1'").density_window
    assert FAMILIES["P1'"].density(lo) == pytest.approx(FAMILIES["P4'"].density(lo), abs=1e-14)
    assert hi == 1.0 and lo < compact_chi("P1") < hi
    r = theta_of("P4'->P1'", 0.6)[3]
    assert abs(np.linalg.det(r.supercell)) == pytest.approx(2.0) and r.theta_deg is not None
    # det F̄ is the area ratio of the final cell to the two-cell initial supercell
    assert r.det_F == pytest.approx(FAMILIES["P1'"].cell(0.6).area / (2 * FAMILIES["P4'"].cell(0.6).area), rel=1e-12)


@pytest.mark.parametrize("pair", ["P8'->P7'", "P8'->P3'", "P7'->P3'", "P3'->P7'"])
def test_no_pair_is_feasible_where_its_families_meet(pair):
    """At a window's end the two densities are equal (a root, or χ = 1 where every family is the
    hexagonal packing of equal discs): compaction gains nothing there and Ū is the identity."""
    p = get_pair(pair)
    for lo, hi in p.density_window:
        for end in (lo, hi):
            assert not p.feasible(end)
            assert p.feasible(end + 1e-3 * (hi - lo)) or end == hi       # just inside, it is
            assert p.feasible(end - 1e-3 * (hi - lo)) or end == lo
    assert not p.feasible(1.0)


def test_pairs_command_at_the_ends_of_chi():
    from tests.conftest import run_cli

    r = run_cli("pairs", "--chi", "1.0", "--json")
    assert r.returncode == 0 and json.loads(r.stdout) == []
    r = run_cli("pairs", "--chi", "5")
    assert r.returncode == 2 and r.stderr.strip().splitlines() == ["error: χ = 5 is outside (0, 1]: χ = r/R with r < R"]
