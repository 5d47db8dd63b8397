"""First-order rigidity of a specimen's rigid, frictionless parts (fabrication.jamming)."""

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from granular_cli.fabrication import make_specimen
from granular_cli.fabrication.jamming import admits_motion, fragility, jamming_of, rigid_jamming
from granular_cli.geometry.design import make_design


@pytest.fixture(scope="module")
def paper():
    return rigid_jamming(make_specimen(make_design(), (5, 3)))


def test_the_paper_specimen_is_jammed_but_needs_its_half_pieces_on_the_plate_and_bottom(paper):
    # 66 hard discs each on three soft parts; the halves, segments and wall-side discs on the walls
    assert (paper.n_parts, paper.n_dof, paper.n_part_contacts, paper.n_wall_contacts) == (111, 240, 198, 44)
    assert paper.jammed
    crit = paper.critical()
    # each of the 12 halves has two corners on its wall; losing any one lets the plate descend
    assert sorted(paper.kinds[k] for k in crit) == ["bottom"] * 12 + ["plate"] * 12
    # and no part–part contact is critical on its own, though a few together are
    assert fragility(paper, 1, draws=20) == 0.0
    assert 0.0 < fragility(paper, 3, draws=20) < 1.0
    assert fragility(paper, 20, draws=10) == 1.0


def test_without_the_plate_contacts_the_plate_descends_freely(paper):
    keep = [k for k, kind in enumerate(paper.kinds) if kind != "plate"]
    assert admits_motion(paper.rows[keep])


def test_a_column_between_bottom_and_plate_is_jammed_and_a_leaning_pair_is_not():
    R = 1.0
    column = jamming_of([(5.0, 1.0), (5.0, 3.0)], [R, R], [None, None], 10.0, 4.0)
    assert column.jammed and column.n_part_contacts == 1 and column.kinds.count("plate") == 1
    # the lower disc in the bottom-left corner, the upper one resting on it at 60° under the
    # plate: with no right wall it rolls off to the right and lets the plate down
    low = (R, R)
    up = (R + 2 * R * np.cos(np.pi / 3), R + 2 * R * np.sin(np.pi / 3))
    leaning = jamming_of([low, up], [R, R], [None, None], 10.0, up[1] + R)
    assert leaning.kinds.count("left") == 1 and not leaning.jammed
    # a right wall against the upper disc stops it: jammed
    wedged = jamming_of([low, up], [R, R], [None, None], up[0] + R, up[1] + R)
    assert wedged.kinds.count("right") == 1 and wedged.jammed


def test_a_half_disc_on_the_bottom_under_a_disc_is_jammed_only_with_both_corners():
    R = 1.0
    half = [(4.0, 0.0, 0.0), (6.0, 0.0, 1.0)]          # the half above the bottom, corners (4, 0) and (6, 0)
    j = jamming_of([(5.0, 0.0), (5.0, 2.0)], [R, R], [half, None], 10.0, 3.0)
    assert j.jammed and j.kinds.count("bottom") == 2 and j.n_dof == 5
    # every contact carries the column: one corner gone, the half tips about the other and the disc sinks
    assert [j.kinds[k] for k in j.critical()] == ["part", "bottom", "bottom", "plate"]


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**16), extra=st.integers(1, 20))
@example(seed=660, extra=16)           # HiGHS' simplex ended "unknown" here; admits_motion falls back to its IPM
def test_more_contacts_never_unjam(paper, seed, extra):
    """Constraints only shrink the set of admissible motions: rows added to a jammed set keep it jammed."""
    rng = np.random.default_rng(seed)
    rows = rng.standard_normal((extra, paper.rows.shape[1]))
    assert not admits_motion(np.vstack([paper.rows, rows]))


def test_a_mechanism_with_fast_parts_is_still_a_mechanism():
    """A large disc (R = 1500) on two small touching ones (r = 1) on the bottom: as the small
    ones roll apart the large one descends — its plate at unit speed needs them ≈ 1500× faster."""
    r, R, W = 1.0, 1500.0, 3002.0
    y = r + np.sqrt((R + r) ** 2 - r * r)
    j = jamming_of([(W / 2 - r, r), (W / 2 + r, r), (W / 2, y)], [r, r, R], [None] * 3, W, y + R)
    assert j.n_part_contacts == 3 and not j.jammed


def test_pieces_touch_with_their_arcs_only():
    """Two segments on the left wall whose uncut discs would touch beyond the wall do not touch;
    moved in until their arcs meet inside the cavity, they do."""
    R = 6.0

    def segment(cx, cy):
        k = np.sqrt(R * R - cx * cx)
        return [(0.0, cy + k, 0.0), (0.0, cy - k, np.tan(np.arccos(-cx / R) / 2))]   # cut, then arc

    outside = jamming_of([(-2.0, 10.0), (-2.0, 22.0)], [R, R], [segment(-2.0, 10.0), segment(-2.0, 22.0)], 40.0, 40.0)
    assert outside.n_part_contacts == 0 and outside.kinds.count("left") == 4
    inside = jamming_of([(2.0, 10.0), (2.0, 22.0)], [R, R], [segment(2.0, 10.0), segment(2.0, 22.0)], 40.0, 40.0)
    assert inside.n_part_contacts == 1


@pytest.mark.parametrize("args, word", [(("--cells", "abc"), "--cells"), (("--cells", "0x3"), "--cells"),
                                        (("--draws", "0"), "--draws")])
def test_the_jamming_script_refuses_bad_options(args, word):
    """benchmarks/jamming.py: a malformed or empty --cells, or no draws: argparse's exit 2 naming
    the option, no traceback, nothing on stdout."""
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parents[2] / "benchmarks" / "jamming.py"
    p = subprocess.run([sys.executable, str(script), *args], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and word in p.stderr and "Traceback" not in p.stderr and p.stdout == ""
