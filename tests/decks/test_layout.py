"""The unit-cell model's particles and contact pairs (paper §3, CalculiX reference sheet)."""

from collections import Counter

import numpy as np
import pytest

from granular_cli.decks import unit_cell_layout
from granular_cli.errors import InputError
from granular_cli.geometry.design import make_design


@pytest.fixture(scope="module")
def design():
    return make_design()


def _kinds(layout):
    return Counter("".join(sorted(layout.particles[c.slave].kind + layout.particles[c.master].kind))
                   for c in layout.contacts)


def test_paper_cell_contact_pairs_per_primitive_cell(design):
    # 6 soft–hard (all initially touching), 2 soft–soft closing under compression along θ,
    # and the hard–hard pair along θ that coalesces (P8' -> P7')
    layout = unit_cell_layout(design, (1, 1))
    assert _kinds(layout) == {"LS": 6, "LL": 2, "SS": 1}
    touching = [c for c in layout.contacts if abs(c.initial_gap) < 1e-9]
    assert len(touching) == 6


@pytest.mark.parametrize("cells", [(1, 1), (2, 2), (2, 1), (5, 5)])
def test_contacts_scale_with_cells_and_appear_once(design, cells):
    layout = unit_cell_layout(design, cells)
    m = cells[0] * cells[1]
    assert _kinds(layout) == {"LS": 6 * m, "LL": 2 * m, "SS": m}
    assert len(layout.real) == 3 * m
    # every contact of the infinite crystal once: no two pairs join the same two
    # particles of the crystal modulo a supercell translation
    A = np.array([layout.A1, layout.A2]).T
    keys = set()
    for c in layout.contacts:
        ends = []
        for p in (layout.particles[c.slave], layout.particles[c.master]):
            ends.append((p.original, p.shift))
        (o1, s1), (o2, s2) = sorted(ends)
        rel = (s2[0] - s1[0], s2[1] - s1[1])
        assert (o1, o2, rel) not in keys
        keys.add((o1, o2, rel))
        keys.add((o2, o1, (-rel[0], -rel[1])))
    # ghosts are exact translates of their originals
    for g in layout.ghosts:
        o = layout.particles[g.original]
        assert np.allclose(np.subtract(g.centre, o.centre), A @ np.array(g.shift), atol=1e-12)


def test_slave_is_the_soft_surface(design):
    layout = unit_cell_layout(design)
    for c in layout.contacts:
        kinds = (layout.particles[c.slave].kind, layout.particles[c.master].kind)
        assert kinds != ("S", "L")


def test_small_strain_drops_the_hard_pair(design):
    # at ε = −0.05 the hard particles stay far apart (affine gap 2.9 mm > 0.35 R)
    assert _kinds(unit_cell_layout(design, strain=-0.05)).get("SS", 0) == 0


@pytest.mark.parametrize("cells", [(0, 1), (1, -2)])
def test_bad_cells_rejected(design, cells):
    with pytest.raises(InputError, match="cells"):
        unit_cell_layout(design, cells)


@pytest.mark.parametrize("cells, seed", [((1, 1), 0), ((2, 2), 3), ((2, 1), 7)])
def test_a_perturbed_cell_moves_each_ghost_with_its_original(design, cells, seed):
    """``perturbed_cell_layout``: every real particle moves by its own draw of the seeded normal
    jitter (std 1e-3 mm, drawn in the real particles' order), each ghost by its original's (so the
    periodic ties stay consistent; to 1e-12 mm, the rounding of coordinates of tens of mm), radii,
    kinds and contact pairs are unchanged; the same seed gives the same layout, and 0 the exact one."""
    from granular_cli.decks.layout import perturbed_cell_layout

    exact = unit_cell_layout(design, cells)
    moved = perturbed_cell_layout(exact, 1e-3, seed)
    d = {p.index: np.subtract(q.centre, p.centre) for p, q in zip(exact.particles, moved.particles)}
    real = [p for p in exact.particles if not p.ghost]
    rng = np.random.default_rng(seed)
    for p in real:
        assert np.allclose(d[p.index], rng.standard_normal(2) * 1e-3, rtol=0, atol=1e-12)
    assert len(real) < len(exact.particles)                       # there are ghosts to check
    for p in exact.particles:
        assert np.allclose(d[p.index], d[p.original], rtol=0, atol=1e-12)
    assert [(p.kind, p.radius, p.original, p.shift) for p in moved.particles] == \
        [(p.kind, p.radius, p.original, p.shift) for p in exact.particles]
    assert moved.contacts == exact.contacts
    assert perturbed_cell_layout(exact, 1e-3, seed) == moved
    assert perturbed_cell_layout(exact, 0.0, seed) is exact


def test_the_unit_cell_deck_records_its_jitter_and_refuses_a_bad_one(design):
    """``unit_cell_deck(jitter_mm=)``: the deck says it is perturbed and its node coordinates move;
    a NaN, negative or too large jitter is an InputError naming it."""
    from granular_cli.decks import unit_cell_deck

    exact = unit_cell_deck(design, mesh_mm=1.5)
    moved = unit_cell_deck(design, mesh_mm=1.5, jitter_mm=1e-3, seed=1)
    assert "perturbed" in moved.text and "perturbed" not in exact.text
    assert moved.text != exact.text and moved.stats == exact.stats
    for bad in (float("nan"), -1e-3, 1.0):
        with pytest.raises(InputError, match="jitter_mm"):
            unit_cell_deck(design, mesh_mm=1.5, jitter_mm=bad)
