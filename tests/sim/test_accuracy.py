"""Accuracy-vs-time study: the error measure and the command."""

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from granular_cli.sim.accuracy import difference_shares, relative_rms
from tests.conftest import run_cli

EPS = -np.linspace(0.01, 0.2, 20)
REF = -(np.abs(EPS) + 3 * EPS**2)


def test_error_measure_limits():
    assert relative_rms(EPS, REF, EPS, REF) == pytest.approx(0.0, abs=1e-15)
    assert relative_rms(EPS, 2 * REF, EPS, REF) == pytest.approx(1.0, rel=1e-12)
    # interpolation on a coarser curve of a straight line is exact
    lin = -np.abs(EPS)
    assert relative_rms(EPS[1::2], lin[1::2], EPS[1:], lin[1:]) == pytest.approx(0.0, abs=1e-12)


def test_bench_accuracy_json(tmp_path):
    r = run_cli("bench", "accuracy", "--ccx-mesh", "", "--strain", "-0.04", "--json",
                env={"GRANULAR_DB": str(tmp_path / "db.sqlite")})
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    errs = [lv["error"] for lv in out["levels"]]
    assert out["levels"][-1]["reference"] and errs[-1] == 0.0 and all(e >= 0 for e in errs)
    assert all(lv["wall_s"] > 0 for lv in out["levels"])


def test_bench_bad_mesh_list():
    r = run_cli("bench", "accuracy", "--ccx-mesh", "fine")
    assert r.returncode == 2 and "--ccx-mesh" in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_bench_accuracy_specimen_levels(tmp_path):
    """--specimen: the built-in levels run on the 111-part specimen in its fixture (μ = 0.1 by
    default, the paper's), finest level the reference when CalculiX is left out; finer levels
    have more dof."""
    r = run_cli("bench", "accuracy", "--specimen", "--ccx-mesh", "", "--rings", "2,2@0.01,3:1", "--strain", "-0.03",
                "--json", env={"GRANULAR_DB": str(tmp_path / "db.sqlite")})
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["model"] == "specimen" and out["mu"] == 0.1 and out["reference"] == "built-in 3 rings, 1 friction pass"
    lv = out["levels"]
    assert [x["name"] for x in lv] == ["built-in 2 rings", "built-in 2 rings, Δε 0.01", "built-in 3 rings, 1 friction pass"]
    assert lv[0]["dof"] < lv[2]["dof"] and lv[2]["error"] == 0.0 and np.isfinite(lv[0]["error"])
    # the hold ends on −0.01, so the 0.01 level reaches −0.02 and −0.03; the default (0.02) does not stop at −0.02
    assert len(lv[1]["strain"]) == 3 and len(lv[0]["strain"]) == 2
    assert all(min(x["strain"]) == pytest.approx(-0.03) for x in lv)
    assert all(x["compared_over"] == [pytest.approx(-0.03), 0.0] and x["converged"] for x in lv)


@pytest.mark.parametrize("args, name", [(("--specimen", "--rings", "4,x"), "--rings"),
                                        (("--specimen", "--rings", "1"), "--rings"),
                                        (("--specimen", "--rings", "4:9"), "--rings"),
                                        (("--specimen", "--mu", "0", "--rings", "4:1"), "--rings"),
                                        (("--mu", "-0.1"), "--mu"), (("--mu", "nan"), "--mu"),
                                        (("--ccx-mesh", "1.2,-0.6"), "--ccx-mesh"),
                                        (("--ccx-mesh", "1e-9"), "--ccx-mesh"),      # was refused after a run began
                                        (("--ccx-mesh", "1,,2"), "--ccx-mesh"),      # an empty size was dropped
                                        (("--specimen", "--rings", "3,,4"), "--rings"),
                                        (("--specimen", "--ccx-jitter", "-1e-3"), "jitter"),
                                        (("--specimen", "--ccx-jitter", "nan"), "jitter"),
                                        (("--specimen", "--ccx-jitter", "0.5"), "jitter"),
                                        (("--ccx-jitter", "1e-3"), "--ccx-jitter"),
                                        (("--strain", "0.1"), "--strain")])
def test_bench_accuracy_bad_options(args, name):
    r = run_cli("bench", "accuracy", "--ccx-mesh", "", *args) if "--ccx-mesh" not in args else \
        run_cli("bench", "accuracy", *args)
    assert r.returncode == 2 and name in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "Traceback" not in r.stderr


def test_bench_accuracy_rings_is_for_the_specimen():
    r = run_cli("bench", "accuracy", "--ccx-mesh", "", "--rings", "4")
    assert r.returncode == 2 and "--rings" in r.stderr and "--specimen" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_bench_accuracy_draws_the_frontier_and_keeps_an_existing_plot(tmp_path):
    """--plot writes a readable PNG (read back by matplotlib); a second run without --force
    refuses to overwrite it in one line, before running anything, and leaves it as it was."""
    import matplotlib.image as mpimg

    plot = tmp_path / "frontier.png"
    args = ("bench", "accuracy", "--specimen", "--ccx-mesh", "", "--rings", "2,3", "--strain", "-0.02",
            "--plot", str(plot))
    r = run_cli(*args, env={"GRANULAR_DB": str(tmp_path / "db.sqlite")})
    assert r.returncode == 0, r.stderr
    img = mpimg.imread(plot)
    assert img.ndim == 3 and img.shape[0] > 100 and img.shape[1] > 100
    before = plot.read_bytes()
    again = run_cli(*args, env={"GRANULAR_DB": str(tmp_path / "db.sqlite")})
    assert again.returncode == 2 and str(plot) in again.stderr and len(again.stderr.strip().splitlines()) == 1
    assert plot.read_bytes() == before


def test_fixture_levels_parse_rings_and_friction_passes():
    from granular_cli.cli.bench import parse_fixture_levels
    from granular_cli.errors import InputError

    assert parse_fixture_levels("3,4,4:1,6", 0.1) == [3, 4, (4, 1), 6]
    assert parse_fixture_levels("16,2:0", 0.0) == [16, 2]
    assert parse_fixture_levels("4,6@0.005,4:1@0.01", 0.1) == [4, (6, 0, 0.005), (4, 1, 0.01)]
    from granular_cli.sim.accuracy import FIXTURE_LEVELS, fixture_level, fixture_level_text

    # the default levels written out and read back are themselves (the CLI's default text)
    text = ",".join(fixture_level_text(lv) for lv in FIXTURE_LEVELS)
    assert [fixture_level(lv) for lv in parse_fixture_levels(text, 0.1)] == [fixture_level(lv) for lv in FIXTURE_LEVELS]
    # the defaults without --rings: with friction the fine level's pass, frictionless none (and no error)
    from granular_cli.cli.bench import default_fixture_levels

    assert default_fixture_levels(0.1) == text
    plain = default_fixture_levels(0.0)
    assert ":" not in plain and all(p == 0 for _, p, _ in map(fixture_level, parse_fixture_levels(plain, 0.0)))
    assert len(parse_fixture_levels(plain, 0.0)) == len({fixture_level(lv)[::2] for lv in FIXTURE_LEVELS})
    for bad, mu in (("4:1", 0.0), ("4:6", 0.1), ("17", 0.1), ("4:1:2", 0.1), ("", 0.1), ("a", 0.1),
                    ("4@0", 0.1), ("4@0.2", 0.1), ("4@nan", 0.1), ("4@x", 0.1), ("4@", 0.1), ("4:0@", 0.1),
                    ("4@1e-9", 0.1)):
        with pytest.raises(InputError, match="--rings"):
            parse_fixture_levels(bad, mu)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10_000), split=st.floats(-0.18, -0.02))
def test_difference_shares_sum_to_one_and_find_where_the_curves_differ(seed, split):
    """``difference_shares``: windows covering [lo, 0) take shares summing to 1 (to rounding,
    1e-12); a curve that differs from the reference only at strains beyond ``split`` puts none
    of its difference in the window before it; identical curves share nothing (exactly: the
    curves are sampled at the reference's own strains, so the interpolation adds no error)."""
    rng = np.random.default_rng(seed)
    ref_e = -np.sort(rng.uniform(0.001, 0.2, 40))[::-1]
    ref_s = 2.0 * ref_e + 5.0 * ref_e ** 3
    ours_e, ours_s = ref_e.copy(), ref_s.copy()       # at the reference's strains: interpolation is exact
    edges = (0.0, split, -0.2)
    assert np.all(difference_shares(ours_e, ours_s, ref_e, ref_s, edges) < 1e-20)
    bumped = ours_s - np.where(ours_e < split, rng.uniform(0.01, 0.1), 0.0)
    shares = difference_shares(ours_e, bumped, ref_e, ref_s, edges)
    if np.any(ref_e < split):
        assert abs(shares.sum() - 1.0) < 1e-12
        assert shares[0] == 0.0 and shares[1] > 0.99


def test_the_measured_fixture_levels_are_the_docs_table():
    """``simulate`` tells a fixture scene's user how far its level was from CalculiX: each figure is
    the one docs/sim.md's "Which level to pick" table reports for that level (no second copy to drift)."""
    from pathlib import Path

    from granular_cli.sim.accuracy import MEASURED_FIXTURE_LEVELS, fixture_level_trust, level_label

    text = (Path(__file__).resolve().parents[2] / "docs" / "sim.md").read_text()
    table = text[text.index("### Which level to pick"):text.index("### What each session changed")]
    rows = {line.split("|")[1].strip(): line.split("|")[2].strip() for line in table.splitlines()
            if line.startswith("| ") and "rings, Δε" in line}
    labels = {k.split(" (")[0]: v for k, v in rows.items()}
    for key, figure in MEASURED_FIXTURE_LEVELS.items():
        assert labels[level_label(*key)] == figure, (key, labels.get(level_label(*key)), figure)
    assert len(rows) == len(MEASURED_FIXTURE_LEVELS)
    assert "was median 8.3 %" in fixture_level_trust(6, 0.005)
    fine = fixture_level_trust(5, 0.01, 1)
    assert "(5 rings, Δε 0.01, 1 friction pass) was median 8.3 %" in fine
    assert fine != fixture_level_trust(5, 0.01)                  # the pass is part of the level
    # a measured level with something the measurements lacked (arc samples, meshed hard discs): no figure of its own
    other = fixture_level_trust(5, 0.01, 1, other="arc contact samples")
    assert "(5 rings, Δε 0.01, 1 friction pass, with arc contact samples) was not measured" in other
    lost = fixture_level_trust(7, 0.005)
    assert "was not measured" in lost and "5 rings, Δε 0.01, 1 friction pass (--fine) median 8.3 %" in lost
