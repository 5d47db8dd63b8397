"""Effect ``hold``: the FE decks' holding step in a scene (``SceneLoading.hold_strain``).

In the first leg's increments up to −hold_strain every body's centre is prescribed at its
affine position F̄ X, then released (also on a path that comes back); the schedule ends an increment on −hold_strain; the fixture default is the
full-specimen deck's hold, so a scene and its deck load alike.
"""

import math

import numpy as np
import pytest
from pydantic import ValidationError

from granular_cli.decks.full_specimen import FULL_HOLD_STRAIN
from granular_cli.documents import SceneLoading, SceneResolution
from granular_cli.errors import InputError
from granular_cli.fabrication import make_specimen
from granular_cli.geometry.design import make_design
from granular_cli.materials import shipped_material
from granular_cli.sim import FIXTURE_HOLD_STRAIN, derive_effects, scene_from_design, scene_from_specimen, simulate
from granular_cli.sim.path import strain_schedule

SOFT, HARD = shipped_material("DM60"), shipped_material("VeroWhite")


def test_the_fixture_default_is_the_decks_hold():
    assert FIXTURE_HOLD_STRAIN == FULL_HOLD_STRAIN


def test_the_schedule_ends_an_increment_on_the_hold():
    """−hold is a waypoint: the first increment ends on it, the rest of the first leg is split
    evenly in steps ≤ Δε (at the fixture's 0.02: −0.01, −0.029, −0.048, …; docs/sim.md says why
    not −0.01, −0.02, −0.04, …)."""
    s = strain_schedule((-0.2,), 0.02, hold_strain=0.01)
    assert s[0] == pytest.approx(-0.01, abs=1e-15) and s[-1] == -0.2 and len(s) == 11
    assert np.all(np.diff(s) < 0) and np.allclose(np.diff(s[1:]), -0.019)
    fine = strain_schedule((-0.2,), 0.005, hold_strain=0.01)      # on the grid already: the same schedule
    assert np.allclose(fine, strain_schedule((-0.2,), 0.005))
    # no hold: the schedule of before
    assert np.array_equal(strain_schedule((-0.1,), 0.02, 0.0), strain_schedule((-0.1,), 0.02))
    assert strain_schedule((-0.1,), 0.02)[0] == pytest.approx(-0.02)


@pytest.mark.parametrize("hold", [-0.01, 0.2, 0.1, math.nan, math.inf])
def test_a_document_refuses_a_hold_it_cannot_have(hold):
    with pytest.raises(ValidationError):
        SceneLoading(theta_deg=30.0, path=(-0.2,), hold_strain=hold)


def test_a_hold_must_end_before_the_first_waypoint():
    with pytest.raises(ValidationError, match="first waypoint"):
        SceneLoading(theta_deg=30.0, path=(-0.01, 0.0), hold_strain=0.01)
    assert SceneLoading(theta_deg=30.0, path=(-0.02, 0.0), hold_strain=0.01).hold_strain == 0.01


@pytest.mark.parametrize("hold", [-0.001, 0.05, math.nan])
def test_the_scene_builders_refuse_a_bad_hold_naming_it(hold):
    with pytest.raises(InputError, match="hold_strain"):
        scene_from_design(make_design(), SOFT, HARD, strain=-0.05, hold_strain=hold)


def test_a_fixture_loaded_no_further_than_the_hold_has_none_by_default():
    """The deck clips its hold to the target; the scene's default leaves nothing to release out."""
    spec = make_specimen(make_design(), (2, 1))
    for strain in (-0.005, -0.01):
        assert scene_from_specimen(spec, SOFT, HARD, strain=strain).loading.hold_strain == 0.0
    assert scene_from_specimen(spec, SOFT, HARD, strain=-0.011).loading.hold_strain == FIXTURE_HOLD_STRAIN
    with pytest.raises(InputError, match="hold_strain"):         # asked for, it must fit
        scene_from_specimen(spec, SOFT, HARD, strain=-0.01, hold_strain=0.01)


def test_hold_is_an_effect_only_when_asked():
    spec = make_specimen(make_design(), (2, 1))
    assert "hold" in derive_effects(scene_from_specimen(spec, SOFT, HARD, strain=-0.05))
    assert "hold" not in derive_effects(scene_from_specimen(spec, SOFT, HARD, strain=-0.05, hold_strain=0.0))
    assert "hold" not in derive_effects(scene_from_design(make_design(), SOFT, HARD, strain=-0.05))
    assert "hold" in derive_effects(scene_from_design(make_design(), SOFT, HARD, strain=-0.05, hold_strain=0.003))


@pytest.fixture(scope="module")
def held_run():
    """A 2×1 specimen with friction, held to −0.01 in two increments, then released to −0.03."""
    spec = make_specimen(make_design(), (2, 1))
    scene = scene_from_specimen(spec, SOFT, HARD, strain=-0.03, d_strain=0.005, mu=0.1, hold_strain=0.01,
                                resolution=SceneResolution(rings=3, max_iterations=200))
    scene = scene.model_copy(update={"snapshot_every": 1})     # a frame of every increment
    return scene, simulate(scene)


def test_the_centres_sit_at_their_affine_positions_during_the_hold_only(held_run):
    scene, r = held_run
    L = r.layout
    centres = np.concatenate([L.centre_nodes(), L.hard_points()])
    x0 = r.frames[0][1][centres]                        # the jittered start
    assert np.all(r.converged) and r.strain[1] == pytest.approx(-0.01, abs=1e-12)   # Δε 0.005: two held increments
    frames = {round(e, 6): (x, F) for e, x, F in r.frames}
    assert set(np.round(r.strain, 6)) <= set(frames)
    for eps in r.strain:
        x, F = frames[round(eps, 6)]
        off = np.abs(x[centres] - x0 @ F.T).max()
        if abs(eps) <= 0.01 + 1e-12:
            assert off < 1e-12                          # prescribed: exact to rounding
        else:
            assert off > 1e-4                           # released: the parts move off the affine map


def test_a_held_run_carries_the_plate_load_and_stays_finite(held_run):
    scene, r = held_run
    assert "hold" in r.effects and "hold" in r.timings
    assert np.all(np.isfinite(r.stress_MPa)) and np.all(r.stress_MPa <= 1e-9)
    assert r.stress_MPa[1] < -1e-3 * SOFT.G0_MPa        # held, the specimen presses on the plate (free: ≈ 1e-7 MPa)
    for hist in r.energy_histories:                     # Newton lowers the energy within every solve
        for h in hist:
            assert np.all(np.diff(h) <= 1e-9 * max(1.0, abs(h[0])))


def test_scene_cli_hold_and_fine(tmp_path):
    """``granular scene``: a fixture scene is held to the deck's −0.01 unless ``--hold 0``; ``--fine``
    is 5 rings at Δε 0.01 with one friction pass where there is friction, none without
    (``--rings``, ``--d-strain`` and ``--friction-passes`` still override); bad values exit 2 with
    one line naming ``--hold`` and write nothing."""
    import json

    from tests.conftest import run_cli

    d, sp = tmp_path / "design.json", tmp_path / "specimen.json"
    assert run_cli("design", "-o", d).returncode == 0
    assert run_cli("specimen", d, "--cells", "2x1", "-o", sp).returncode == 0

    def scene(*args):
        out = tmp_path / f"s{len(list(tmp_path.iterdir()))}.json"
        r = run_cli("scene", *args, "-o", out)
        return r, (json.loads(out.read_text()) if r.returncode == 0 else None), out

    r, doc, _ = scene(sp)
    assert r.returncode == 0 and doc["loading"]["hold_strain"] == FIXTURE_HOLD_STRAIN
    assert "held to ε = -0.01" in r.stdout
    r, doc, _ = scene(sp, "--hold", "0")
    assert doc["loading"]["hold_strain"] == 0.0
    def level(doc):
        return doc["resolution"]["rings"], doc["loading"]["d_strain"], doc["resolution"]["friction_passes"]

    r, doc, _ = scene(sp, "--fine", "--mu", "0.1")
    assert level(doc) == (5, 0.01, 1)
    r, doc, _ = scene(sp, "--fine")                        # frictionless: nothing for a pass to re-solve
    assert r.returncode == 0 and level(doc) == (5, 0.01, 0)
    r, doc, _ = scene(sp, "--fine", "--mu", "0.1", "--rings", "6", "--d-strain", "0.005", "--friction-passes", "0")
    assert level(doc) == (6, 0.005, 0)
    r, doc, _ = scene(sp, "--mu", "0.1")                   # no pass unless asked
    assert level(doc)[2] == 0
    r, doc, _ = scene(d)                                   # a unit cell: no hold unless asked
    assert doc["loading"]["hold_strain"] == 0.0
    r, doc, _ = scene(d, "--hold", "0.003")
    assert doc["loading"]["hold_strain"] == 0.003
    for args, shown in (((sp, "--hold", "0.5"), "0.5"), ((sp, "--hold", "nan"), "nan"), ((sp, "--hold", "-0.01"), "-0.01"),
                        ((sp, "--strain", "-0.01", "--hold", "0.01"), "0.01")):
        r, _, out = scene(*args)
        assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--hold" in r.stderr and shown in r.stderr, r.stderr
        assert not out.exists()
    r, _, out = scene(d, "--fine")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--fine" in r.stderr and not out.exists()


def test_a_path_back_through_the_hold_is_not_held_again():
    """Unloading (−0.03 → 0) passes |ε| ≤ hold again: those increments are free (only the first
    leg's, up to −hold, are the holding step), so the parts are off the affine map there."""
    spec = make_specimen(make_design(), (2, 1))
    scene = scene_from_specimen(spec, SOFT, HARD, strain=-0.03, unload=True, d_strain=0.01, hold_strain=0.01,
                                resolution=SceneResolution(rings=3, max_iterations=200))
    r = simulate(scene.model_copy(update={"snapshot_every": 1}))
    assert "unloading" in r.effects and "hold" in r.effects
    from granular_cli.sim.hold import Hold

    s = strain_schedule((-0.03, 0.0), 0.01, 0.01)
    assert [Hold(r.layout, 0.01, s).holds(k) for k in range(len(s))] == [True] + [False] * 5
    assert np.allclose(r.strain, [-0.01, -0.02, -0.03, -0.02, -0.01, 0.0])
    L = r.layout
    centres = np.concatenate([L.centre_nodes(), L.hard_points()])
    x0 = r.frames[0][1][centres]
    off = [np.abs(x[centres] - x0 @ F.T).max() for _, x, F in r.frames[1:]]
    assert off[0] < 1e-12                                   # loading to −0.01: held
    assert min(off[1:]) > 1e-4                              # after it, also back at −0.01 and 0: free


@pytest.mark.parametrize("args, shown", [(("--hold", "0.5"), "hold_strain = 0.5"), (("--hold", "-0.01"), "hold_strain = -0.01"),
                                         (("--rings", "100"), "rings = 100")])
def test_bench_fixture_refuses_a_bad_option_in_one_line(tmp_path, args, shown):
    """benchmarks/bench_fixture.py: an option the scene refuses is one line on stderr, exit 2, before any run."""
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_fixture.py"
    r = subprocess.run([sys.executable, str(script), *args], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and shown in r.stderr and r.stdout == "", r.stderr
