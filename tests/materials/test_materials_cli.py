"""``granular materials ...`` through the real console entry point (subprocess).

Uses the ``cli`` fixture of tests/conftest.py: a private ``GRANULAR_DB`` per test.
Bad input must give exit code 2 and exactly one line on stderr.
"""

import json

import numpy as np
import pytest

from granular_cli.materials import shipped_material, uniaxial_plane_stress

RUBBER = 'name = "Rubber X"\nmodel = "mooney-rivlin"\nC10_MPa = 0.3\nC01_MPa = 0.05\nD1_per_MPa = 0.02\nsource = "test data"\n'


def one_line_error(result, *fragments):
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    for f in fragments:
        assert f in lines[0]
    assert result.stdout == ""


def test_list_json(cli):
    r = cli("materials", "list", "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    rows = {m["name"]: m for m in doc["materials"]}
    assert set(rows) == {"DM60", "VeroWhite"}
    assert rows["DM60"]["G0_MPa"] == pytest.approx(0.834) and rows["DM60"]["shipped"] is True


def test_show_json_and_curve(cli):
    r = cli("materials", "show", "dm60", "--json", "--curve")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["name"] == "DM60" and doc["model"] == "mooney-rivlin"
    assert doc["parameters"] == {"C10_MPa": 0.174, "C01_MPa": 0.243, "D1_per_MPa": 0.0482}
    assert doc["G0_MPa"] == pytest.approx(0.834) and doc["K0_MPa"] == pytest.approx(41.4938, abs=1e-4)
    assert "section 3" in doc["source"]
    strain, stress = doc["curve"]["strain"], doc["curve"]["nominal_stress_MPa"]
    assert len(strain) == 31 and strain[0] == 0 and strain[-1] == pytest.approx(-0.30)
    assert np.allclose(stress, uniaxial_plane_stress(shipped_material("DM60"), strain), rtol=1e-12)


def test_show_table_and_plot(cli, tmp_path):
    out = tmp_path / "dm60.png"
    r = cli("materials", "show", "VeroWhite", "--curve", "--plot", out)
    assert r.returncode == 0, r.stderr
    assert "E_MPa" in r.stdout and "nominal stress" in r.stdout
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    again = cli("materials", "show", "VeroWhite", "--plot", out)  # exists, no --force
    one_line_error(again, "exists", "--force")


def test_unknown_material(cli):
    one_line_error(cli("materials", "show", "DM6"), "unknown material 'DM6'", "valid: DM60, VeroWhite")


def test_add_bad_entry_names_field(cli, tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text('name = "Bad"\nmodel = "linear-elastic"\nE_MPa = 10.0\nnu = 0.6\n')
    one_line_error(cli("materials", "add", f), "bad.toml", "nu = 0.6 is outside (-1, 0.5)")
    g = tmp_path / "broken.toml"
    g.write_text("name = \n")
    one_line_error(cli("materials", "add", g), "not valid TOML")


def test_add_show_remove_and_shipped_refused(cli, tmp_path):
    f = tmp_path / "rubber.toml"
    f.write_text(RUBBER)
    r = cli("materials", "add", f, "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout) == {"added": ["Rubber X"], "skipped": [], "unsourced": []}
    shown = json.loads(cli("materials", "show", "rubber x", "--json").stdout)
    assert shown["G0_MPa"] == pytest.approx(0.7) and shown["shipped"] is False
    one_line_error(cli("materials", "remove", "DM60"), "'DM60' is a shipped material", "cannot be removed")
    assert cli("materials", "remove", "Rubber X").returncode == 0
    names = [m["name"] for m in json.loads(cli("materials", "list", "--json").stdout)["materials"]]
    assert names == ["DM60", "VeroWhite"]


def test_export_round_trip_into_another_db(cli, tmp_path):
    f = tmp_path / "rubber.toml"
    f.write_text(RUBBER)
    assert cli("materials", "add", f).returncode == 0
    out = tmp_path / "export.toml"
    assert cli("materials", "export", "-o", out).returncode == 0
    one_line_error(cli("materials", "export", "-o", out), "exists")
    other = tmp_path / "other.sqlite"
    r = cli("materials", "add", out, "--db", other, "--json")  # shipped entries are identical: skipped
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["added"] == ["Rubber X"]
    stdout = cli("materials", "export", "--user-only").stdout
    assert stdout.count("[[material]]") == 1 and 'name = "Rubber X"' in stdout


def test_corrupt_db_option_one_line_untouched(cli, tmp_path):
    bad = tmp_path / "bad.sqlite"
    bad.write_bytes(b"not a database" * 50)
    before = bad.read_bytes()
    one_line_error(cli("materials", "list", "--db", bad), "not a materials database", "left untouched")
    assert bad.read_bytes() == before


@pytest.mark.parametrize("contact, fragment", [('a = "particle"\nb = "zed"\nmu = 0.7\n', "no such pair"),
                                               ('a = "particle"\nb = "particle"\nmu = 0.3\n', "μ = 0.1"),
                                               ('a = "particle"\nb = "fixture"\nmu = nan\n', "mu = nan")])
def test_add_refuses_contact_pairs_it_would_drop(cli, tmp_path, contact, fragment):
    """``materials add`` adds materials only: a ``[[contact]]`` table it does not already hold with
    the same μ (or a bad one) is refused in one line and nothing is added — it was dropped silently."""
    f = tmp_path / "with-contact.toml"
    f.write_text("[[material]]\n" + RUBBER + "\n[[contact]]\n" + contact)
    one_line_error(cli("materials", "add", f), "contact 1", fragment)
    assert "Rubber X" not in cli("materials", "list").stdout


def test_an_export_with_its_contact_table_adds_back(cli, tmp_path):
    """The export's own ``[[contact]]`` tables (the shipped μ, either kind order) do not stop ``add``."""
    f = tmp_path / "rubber.toml"
    f.write_text("[[material]]\n" + RUBBER + '\n[[contact]]\na = "fixture"\nb = "particle"\nmu = 0.1\n')
    r = cli("materials", "add", f, "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["added"] == ["Rubber X"]


def test_export_refuses_a_file_type_that_is_not_its_format(cli, tmp_path):
    """-o x.json wrote TOML, --json -o x.toml wrote JSON: the name now has to say the format."""
    one_line_error(cli("materials", "export", "-o", tmp_path / "x.json"), ".toml")
    one_line_error(cli("materials", "export", "--json", "-o", tmp_path / "x.toml"), ".json")
    assert list(tmp_path.glob("x.*")) == []
    assert cli("materials", "export", "--json", "-o", tmp_path / "x.json").returncode == 0
