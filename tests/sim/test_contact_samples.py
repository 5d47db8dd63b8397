"""Arc samples of the soft boundary against rigid hard discs (SceneResolution.contact_samples)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from granular_cli.fabrication.trimming import piece_outline
from granular_cli.sim.fixture_space import FixtureSpace
from granular_cli.sim.hard_contact import NodeCircleContact, arc_samples
from granular_cli.sim.layout import Layout
from granular_cli.sim.mesh import disc_mesh
from granular_cli.sim.piece_mesh import piece_mesh


def _rigid(theta, t):
    c, s = np.cos(theta), np.sin(theta)
    return lambda p: p @ np.array([[c, -s], [s, c]]).T + t


def _apply(a, b, Ma, Mb, ring):
    return np.einsum("kij,kj->ki", Ma, ring[a]) + np.einsum("kij,kj->ki", Mb, ring[b])


@settings(max_examples=40, deadline=None)
@given(rings=st.integers(2, 8), samples=st.integers(1, 4), R=st.floats(0.5, 20.0),
       th0=st.floats(-3.2, 3.2), th1=st.floats(-3.2, 3.2), tx=st.floats(-50, 50), ty=st.floats(-50, 50))
def test_samples_lie_on_the_disc_and_follow_it_rigidly(rings, samples, R, th0, th1, tx, ty):
    """Built on one placement of a disc's ring, the samples are on its circle (to rounding:
    1e-11 of R, trigonometry on coordinates up to 50 mm) at even angles between the nodes, and
    stay on it for any other rigid placement."""
    m = disc_mesh(1.0, rings)
    place0 = _rigid(th0, np.array([tx, ty]))
    ring0 = place0(R * m.nodes[m.boundary])
    a, b, Ma, Mb, alpha = arc_samples(ring0, samples)
    nb = len(m.boundary)
    assert len(a) == nb * samples and np.all(b == (a + 1) % nb)
    S0 = _apply(a, b, Ma, Mb, ring0)
    centre0 = place0(np.zeros((1, 2)))[0]
    assert np.abs(np.linalg.norm(S0 - centre0, axis=1) - R).max() < 1e-12 * R * 10
    step = 2 * np.pi / nb
    ang = np.arctan2(*(S0 - centre0).T[::-1]) - np.arctan2(*(ring0[a] - centre0).T[::-1])
    ang = (ang + np.pi) % (2 * np.pi) - np.pi
    assert np.allclose(ang, np.tile(np.arange(1, samples + 1) / (samples + 1), nb) * step, atol=1e-9)
    place1 = _rigid(th1, np.array([ty, tx]))
    S1 = _apply(a, b, Ma, Mb, place1(ring0))
    assert np.abs(S1 - place1(S0)).max() < 1e-9 * max(R, 50.0)
    assert np.all((alpha > 0) & (alpha < 1))


def test_samples_on_a_trimmed_piece_keep_its_cut_straight():
    """A half disc on the bottom wall: samples on its arc lie on the circle, those on its cut
    on the wall (y = 0), the segments at each corner on their chords — none below the cut."""
    c, R = (10.0, 0.0), 6.0
    mesh = piece_mesh(piece_outline(c, R, (0.0, 0.0, 40.0, 40.0)), c, R, 4)
    ring = mesh.nodes[mesh.boundary]
    a, b, Ma, Mb, alpha = arc_samples(ring, 2)
    S = _apply(a, b, Ma, Mb, ring)
    on_circle = np.abs(np.linalg.norm(S - c, axis=1) - R) < 1e-9
    on_cut = np.abs(S[:, 1]) < 1e-9
    chord = (1 - alpha)[:, None] * ring[a] + alpha[:, None] * ring[b]
    on_chord = np.linalg.norm(S - chord, axis=1) < 1e-9
    assert np.all(S[:, 1] > -1e-12)
    assert np.all(on_circle | on_chord) and on_cut.sum() >= 2 and on_circle.sum() > 0.5 * len(S)
    assert np.all(on_chord[on_cut])


@pytest.mark.parametrize("rings", [2, 4])
def test_a_cut_spanned_by_one_segment_is_not_taken_for_rim(rings):
    """A sliver cut (0.1 mm deep) meshed coarsely has only its two corners on the wall, and its
    four nodes around it all lie on the disc's circle: only the cavity tells that the arc through
    them lies beyond the wall — with ``box`` those samples stay on the cut."""
    c, R, box = (5.9, 20.0), 6.0, (0.0, 0.0, 40.0, 40.0)
    ring = piece_mesh(piece_outline(c, R, box), c, R, rings).nodes
    ring = ring[piece_mesh(piece_outline(c, R, box), c, R, rings).boundary]
    bare = _apply(*arc_samples(ring, 2)[:4], ring)
    assert bare[:, 0].min() < -0.05                                  # without the box: beyond the wall
    fenced = _apply(*arc_samples(ring, 2, box=box)[:4], ring)
    assert fenced[:, 0].min() > -1e-12


def _one_pair(samples, depth):
    """A soft disc (R = 6, 4 rings) and a hard disc (r = 2.4) on the ray through the middle of a
    boundary segment, overlapping the true circles by ``depth``: (contact piece, positions)."""
    m = disc_mesh(1.0, 4)
    R, r = 6.0, 2.4
    nb = len(m.boundary)
    mid = (np.angle(complex(*m.nodes[m.boundary[0]])) + np.pi / nb)
    D = R + r - depth
    hard = np.array([[20.0 + D * np.cos(mid), 20.0 + D * np.sin(mid)]])
    layout = Layout(m, np.array([[20.0, 20.0]]), np.array([R]), hard, np.array([r]))
    piece = NodeCircleContact(layout, FixtureSpace(60.0, 60.0), np.full(nb, 100.0), margin=1.5, width=0.01,
                              samples=samples)
    x = layout.reference_points()
    piece.refresh(x, np.eye(2))
    return piece, x, np.array([np.cos(mid), np.sin(mid)])


@pytest.mark.parametrize("depth", [0.05, 0.15])
def test_a_hard_disc_between_two_nodes_sinks_without_samples_and_is_pushed_out_with_them(depth):
    """Between two of the 24 nodes a hard disc overlaps the true circle by up to
    r − √(r² − h²/4) + R(1 − cos(π/24)) = 0.18 mm before a node touches it; the samples
    (72 points on the circle, 0.02 mm) push it out at once."""
    bare, x, out = _one_pair(0, depth)
    assert bare.evaluate(x, np.eye(2), 2).energy == 0.0
    sampled, x, out = _one_pair(2, depth)
    ev = sampled.evaluate(x, np.eye(2), 2)
    assert ev.energy > 0.0
    force_on_hard = -ev.grad.reshape(-1, 2)[-1]
    assert force_on_hard @ out > 0.99 * np.linalg.norm(force_on_hard)     # along the ray, outwards


@pytest.mark.parametrize("bad", ["missing", "corrupt", "rings", "samples"])
def test_the_samples_benchmark_refuses_bad_input_before_running(tmp_path, bad):
    """benchmarks/bench_samples.py: a missing or corrupt CalculiX result, or rings / samples out of
    range: argparse's exit 2 naming it, no traceback, nothing on stdout."""
    import subprocess
    import sys
    from pathlib import Path

    good = tmp_path / "good.json"
    good.write_text('{"strain": [-0.1, -0.2], "stress_MPa": [-0.1, -0.2]}')
    corrupt = tmp_path / "corrupt.json"
    corrupt.write_text("{not json")
    args = {"missing": ["--ccx-mu0", str(tmp_path / "none.json"), "--ccx-mu01", str(good)],
            "corrupt": ["--ccx-mu0", str(good), "--ccx-mu01", str(corrupt)],
            "rings": ["--ccx-mu0", str(good), "--ccx-mu01", str(good), "--rings", "4,x"],
            "samples": ["--ccx-mu0", str(good), "--ccx-mu01", str(good), "--samples", "9"]}[bad]
    word = {"missing": "none.json", "corrupt": "corrupt.json", "rings": "--rings", "samples": "--samples"}[bad]
    script = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_samples.py"
    p = subprocess.run([sys.executable, str(script), *args], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and word in p.stderr and "Traceback" not in p.stderr and p.stdout == ""
