"""``granular scene`` and ``granular simulate`` end to end."""

import json


def test_scene_then_simulate_json(cli, tmp_path):
    d, s = tmp_path / "design.json", tmp_path / "scene.json"
    assert cli("design", "-o", d).returncode == 0
    r = cli("scene", d, "--strain", "-0.2", "--d-strain", "0.02", "-o", s)
    assert r.returncode == 0, r.stderr
    r = cli("simulate", s, "--json", "--frames", tmp_path / "frames")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    for key in ("effects", "strain", "stress_MPa", "transformed", "order_parameter"):
        assert key in out
    assert out["effects"][:2] == ["contact", "soft-hyperelastic"]
    assert out["transformed"] is True and out["stress_MPa"][-1] < 0
    assert (tmp_path / "frames" / "frame_000.png").read_bytes()[:4] == b"\x89PNG"
    r = cli("simulate", s, "--frames", tmp_path / "svg", "--frame-format", "svg", "--json")
    assert r.returncode == 0, r.stderr
    svg = sorted((tmp_path / "svg").glob("frame_*.svg"))
    assert len(svg) == len(json.loads(r.stdout)["frames"]) > 1 and b"<svg" in svg[-1].read_bytes()[:2000]
    r = cli("simulate", s, "--frames", tmp_path / "bad", "--frame-format", "jpg")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "jpg" in r.stderr and not (tmp_path / "bad").exists()


def test_bad_input_exits_2_with_one_line(cli, tmp_path):
    d = tmp_path / "design.json"
    cli("design", "-o", d)
    r = cli("scene", d, "--cells", "0x2", "-o", tmp_path / "s.json")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--cells" in r.stderr
    r = cli("scene", d, "--mu", "-0.1", "-o", tmp_path / "mu.json")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "-0.1" in r.stderr
    assert not (tmp_path / "mu.json").exists()
    r = cli("simulate", d)
    assert r.returncode == 2 and "scene" in r.stderr
    # a scene file with an unphysical contact smoothing: one line naming the field, nothing run
    good = tmp_path / "good.json"
    assert cli("scene", d, "--strain", "-0.02", "-o", good).returncode == 0
    doc = json.loads(good.read_text())
    doc["resolution"]["smoothing"] = -1.0
    bad = tmp_path / "bad-smoothing.json"
    bad.write_text(json.dumps(doc))
    r = cli("simulate", bad, "--json")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "smoothing" in r.stderr and r.stdout == ""
    # negative seeds in a scene file (the jitter's, an imperfection's): one line naming the field
    for field, edit in (("seed", lambda d: d.update(seed=-1)),
                        ("imperfections.0.seed", lambda d: d.update(imperfections=[
                            {"kind": "radius", "scatter": 0.01, "seed": -2}]))):
        doc = json.loads(good.read_text())
        edit(doc)
        neg = tmp_path / "neg-seed.json"
        neg.write_text(json.dumps(doc))
        r = cli("simulate", neg, "--json")
        assert r.returncode == 2 and r.stderr.count("\n") == 1 and field in r.stderr and r.stdout == ""
    # friction passes edited by hand: without friction (the simulator refuses the effect), or too many
    for passes, shown in ((1, "friction_passes"), (9, "friction_passes")):
        doc = json.loads(good.read_text())
        doc["resolution"]["friction_passes"] = passes
        edited = tmp_path / "passes.json"
        edited.write_text(json.dumps(doc))
        r = cli("simulate", edited, "--json")
        assert r.returncode == 2 and r.stderr.count("\n") == 1 and shown in r.stderr and r.stdout == "", r.stderr
    # contact samples edited by hand: too many, negative, or with meshed hard discs (nothing to sample against)
    for edit, shown in (({"contact_samples": 9}, "contact_samples"), ({"contact_samples": -1}, "contact_samples")):
        doc = json.loads(good.read_text())
        doc["resolution"].update(edit)
        edited = tmp_path / "samples.json"
        edited.write_text(json.dumps(doc))
        r = cli("simulate", edited, "--json")
        assert r.returncode == 2 and r.stderr.count("\n") == 1 and shown in r.stderr and r.stdout == "", r.stderr
    doc = json.loads(good.read_text())
    doc["resolution"]["contact_samples"] = 2
    doc["hard_particles"] = "deformable"
    edited.write_text(json.dumps(doc))
    r = cli("simulate", edited, "--json")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "contact_samples = 2" in r.stderr and r.stdout == ""
    # strain paths edited by hand: a waypoint that does not move (a zero-strain increment, once
    # NaN positions), NaN, or beyond −0.6 (inverted elements): one line naming the path
    for path, shown in (([0.0, -0.02], "0.0"), ([-0.02, -0.02, 0.0], "-0.02"), ([float("nan")], "nan"),
                        ([-5.0], "-5.0"), ([0.01], "0.01")):
        doc = json.loads(good.read_text())
        doc["loading"]["path"] = path
        edited = tmp_path / "path.json"
        edited.write_text(json.dumps(doc))
        r = cli("simulate", edited, "--json")
        assert r.returncode == 2 and r.stderr.count("\n") == 1, (path, r.stderr)
        assert "loading.path" in r.stderr and shown in r.stderr and r.stdout == ""


def test_specimen_scene_is_a_fixture_and_simulates(cli, tmp_path):
    d, sp, s = tmp_path / "design.json", tmp_path / "specimen.json", tmp_path / "fixture.json"
    assert cli("design", "-o", d).returncode == 0
    assert cli("specimen", d, "--cells", "2x1", "-o", sp).returncode == 0
    r = cli("scene", sp, "--strain", "-0.02", "--rings", "3", "-o", s)
    assert r.returncode == 0, r.stderr
    assert json.loads(s.read_text())["geometry"] == "fixture"
    r = cli("simulate", s, "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["effects"] == ["contact", "soft-hyperelastic", "walls", "rigid-hard", "hold"]   # the decks' hold
    assert all(v == v for v in out["stress_MPa"]) and out["stress_MPa"][-1] <= 0
    r = cli("scene", sp, "--cells", "2x2", "-o", tmp_path / "bad.json")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--cells" in r.stderr
    r = cli("scene", sp, "--mu-wall", "-0.2", "-o", tmp_path / "bad-wall.json")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--mu-wall" in r.stderr and "-0.2" in r.stderr
    assert not (tmp_path / "bad-wall.json").exists()
    m = tmp_path / "mu.json"
    assert cli("scene", sp, "--mu", "0.1", "--mu-wall", "0.2", "-o", m).returncode == 0
    doc = json.loads(m.read_text())
    assert (doc["mu_particle"], doc["mu_wall"]) == (0.1, 0.2)


def test_scatter_options_write_imperfections_and_refuse_bad_values(cli, tmp_path):
    d, sp = tmp_path / "design.json", tmp_path / "specimen.json"
    assert cli("design", "-o", d).returncode == 0
    assert cli("specimen", d, "--cells", "2x1", "-o", sp).returncode == 0
    for source in (d, sp):                                   # a unit cell and a fixture
        out = tmp_path / f"scatter-{source.stem}.json"
        r = cli("scene", source, "--radius-scatter", "0.02", "--position-scatter", "0.05", "--seed", "7", "-o", out)
        assert r.returncode == 0, r.stderr
        imps = json.loads(out.read_text())["imperfections"]
        assert [(i["kind"], i["scatter"]) for i in imps] == [("radius", 0.02), ("position", 0.05)]
        assert {i["seed"] for i in imps} == {7}
    for flag, value in (("--radius-scatter", "0.5"), ("--radius-scatter", "-0.01"), ("--radius-scatter", "nan"),
                        ("--position-scatter", "3"), ("--position-scatter", "-1"), ("--seed", "-1")):
        bad = tmp_path / "bad.json"
        r = cli("scene", sp, flag, value, "-o", bad)
        assert r.returncode == 2 and r.stderr.count("\n") == 1 and flag in r.stderr and value in r.stderr
        assert "valid" in r.stderr and not bad.exists()


def test_friction_scene_simulates_with_the_friction_effect(cli, tmp_path):
    d, s = tmp_path / "design.json", tmp_path / "mu.json"
    assert cli("design", "-o", d).returncode == 0
    assert cli("scene", d, "--mu", "0.1", "--strain", "-0.05", "-o", s).returncode == 0
    r = cli("simulate", s, "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert "friction" in out["effects"] and "friction" in out["time_shares"]
    assert all(out["converged"]) and out["stress_MPa"][-1] < 0


def test_animate_writes_a_gif(tmp_path):
    from PIL import Image

    from tests.conftest import run_cli

    d, s, gif = tmp_path / "d.json", tmp_path / "s.json", tmp_path / "run.gif"
    assert run_cli("design", "-o", d).returncode == 0
    assert run_cli("scene", d, "--strain", "-0.05", "-o", s).returncode == 0
    r = run_cli("simulate", s, "--animate", gif)
    assert r.returncode == 0, r.stderr
    assert Image.open(gif).n_frames >= 2
    again = run_cli("simulate", s, "--animate", gif)
    assert again.returncode == 2 and "--force" in again.stderr
    bad = run_cli("simulate", s, "--animate", tmp_path / "run.mp4")
    assert bad.returncode == 2 and ".gif" in bad.stderr


def test_d_strain_defaults_by_scene_kind_and_refuses_bad_values(cli, tmp_path):
    """--d-strain left out: 0.01 for a unit cell, FIXTURE_D_STRAIN (0.02) for a fixture; a bad
    value (zero, NaN, above 0.1) is one line naming it, exit 2, and no scene written."""
    from granular_cli.sim import FIXTURE_D_STRAIN

    d, sp = tmp_path / "design.json", tmp_path / "specimen.json"
    cli("design", "-o", d)
    assert cli("specimen", d, "--cells", "2x1", "-o", sp).returncode == 0
    for src, expected in ((d, 0.01), (sp, FIXTURE_D_STRAIN)):
        out = tmp_path / f"{src.stem}-scene.json"
        assert cli("scene", src, "--strain", "-0.02", "-o", out).returncode == 0
        assert json.loads(out.read_text())["loading"]["d_strain"] == expected
        for bad in ("0", "nan", "0.2"):
            target = tmp_path / f"{src.stem}-bad.json"
            r = cli("scene", src, "--strain", "-0.02", "--d-strain", bad, "-o", target)
            assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--d-strain" in r.stderr, r.stderr
            assert "Traceback" not in r.stderr and not target.exists()


def test_hard_particles_deformable_meshes_the_hard_discs_and_a_bad_value_is_refused(cli, tmp_path):
    d, s = tmp_path / "design.json", tmp_path / "scene.json"
    assert cli("design", "-o", d).returncode == 0
    r = cli("scene", d, "--strain", "-0.04", "--d-strain", "0.02", "--hard-particles", "deformable", "-o", s)
    assert r.returncode == 0, r.stderr
    assert json.loads(s.read_text())["hard_particles"] == "deformable"
    r = cli("simulate", s, "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert "deformable-hard" in out["effects"] and "rigid-hard" not in out["effects"]
    r = cli("simulate", s)
    assert r.returncode == 0 and "deformable-hard" in r.stdout and "meshed hard discs" in r.stdout
    doc = json.loads(s.read_text())                     # meshed, an incompressible hard disc has no kernel
    doc["hard_material"]["nu"] = 0.5
    (tmp_path / "incompressible.json").write_text(json.dumps(doc))
    r = cli("simulate", tmp_path / "incompressible.json", "--frames", tmp_path / "none")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "nu = 0.5 is outside (-1, 0.5)" in r.stderr
    assert not (tmp_path / "none").exists()
    r = cli("scene", d, "--hard-particles", "elastic", "-o", tmp_path / "bad.json")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "elastic" in r.stderr and "auto, deformable" in r.stderr
    assert not (tmp_path / "bad.json").exists()


def test_friction_passes_option_needs_friction_and_a_small_count(cli, tmp_path):
    d = tmp_path / "design.json"
    assert cli("design", "-o", d).returncode == 0
    for args, word in ((("--friction-passes", "1"), "friction"), (("--mu", "0.1", "--friction-passes", "9"), "0–5")):
        out = tmp_path / "refused.json"
        r = cli("scene", d, "--strain", "-0.02", *args, "-o", out)
        assert r.returncode == 2 and r.stderr.count("\n") == 1 and word in r.stderr and not out.exists(), r.stderr
    s = tmp_path / "passes.json"
    assert cli("scene", d, "--strain", "-0.02", "--mu", "0.1", "--friction-passes", "1", "-o", s).returncode == 0
    assert json.loads(s.read_text())["resolution"]["friction_passes"] == 1
    r = cli("simulate", s)
    assert r.returncode == 0 and "1 pass" in r.stdout, r.stderr


def test_contact_samples_option_is_bounded_and_reaches_the_simulator(cli, tmp_path):
    d = tmp_path / "design.json"
    assert cli("design", "-o", d).returncode == 0
    out = tmp_path / "refused.json"
    r = cli("scene", d, "--strain", "-0.02", "--contact-samples", "9", "-o", out)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--contact-samples" in r.stderr and "0–4" in r.stderr
    assert not out.exists()
    r = cli("scene", d, "--strain", "-0.02", "--contact-samples", "2", "--hard-particles", "deformable", "-o", out)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "contact_samples = 2" in r.stderr and "rigid" in r.stderr
    assert not out.exists()
    s = tmp_path / "samples.json"
    assert cli("scene", d, "--strain", "-0.02", "--contact-samples", "2", "-o", s).returncode == 0
    assert json.loads(s.read_text())["resolution"]["contact_samples"] == 2
    r = cli("simulate", s)
    assert r.returncode == 0 and "2 arc samples per soft boundary segment" in " ".join(r.stdout.split()), r.stderr
