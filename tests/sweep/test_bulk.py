"""Decks in bulk: one deck per case, manifest, Slurm array script."""

import json
import subprocess

import pytest

from granular_cli.sweep import make_cases
from granular_cli.sweep.bulk import deck_name, write_decks
from tests.conftest import run_cli


@pytest.mark.parametrize("dialect,runner", [("abaqus", "abaqus job="), ("calculix", "ccx -i")])
def test_decks_manifest_and_array_script(tmp_path, dialect, runner):
    cases = make_cases("P8'->P7'", [0.3, 0.4], strain=-0.2, engine="calculix", thetas=[25.0, 30.0])
    info = write_decks(cases, tmp_path / "b", dialect=dialect, mesh_mm=1.5)
    assert info["decks"] == 4
    man = json.loads((tmp_path / "b" / "manifest.json").read_text())
    jobs = (tmp_path / "b" / "cases.txt").read_text().split()
    assert [c["job"] for c in man["cases"]] == jobs and len(set(jobs)) == 4
    assert {c["engine"] for c in man["cases"]} == {dialect}        # the solver the decks are for
    for job in jobs:
        text = (tmp_path / "b" / "decks" / f"{job}.inp").read_text()
        assert "*STEP" in text.upper() and "*EQUATION" in text.upper()
    script = (tmp_path / "b" / "run_array.sbatch").read_text()
    assert "#SBATCH --array=1-4" in script and runner in script
    assert subprocess.run(["bash", "-n", str(tmp_path / "b" / "run_array.sbatch")]).returncode == 0
    assert (tmp_path / "b" / "logs").is_dir()


def test_names_are_distinct_and_safe():
    cases = make_cases("P3'->P7'", [0.2, 0.25], strain=-0.3, engine="calculix", thetas=[-10.0, 10.0])
    names = [deck_name(c) for c in cases]
    assert len(set(names)) == 4 and all(n.replace("_", "").isalnum() for n in names)


def test_cli_decks_only_refuses_non_empty_folder(tmp_path):
    out = tmp_path / "b"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    r = run_cli("sweep", "P8p-P7p", "--chi", "0.4", "--decks-only", "-o", out)
    assert r.returncode == 2 and "--force" in r.stderr
    assert (out / "keep.txt").read_text() == "mine" and not (out / "decks").exists()


def test_a_failed_write_leaves_no_partial_folder(tmp_path, monkeypatch):
    """All or nothing on writing too: the second deck's write fails (as a full disk would) and
    nothing this call created is left — not the first deck, nor the folders."""
    import granular_cli.files as files

    cases = make_cases("P8'->P7'", [0.3, 0.4], strain=-0.2, engine="calculix")
    real, calls = files.write_text, []

    def failing(path, text, **kw):
        calls.append(path)
        if len(calls) == 2:
            raise OSError(28, "No space left on device")
        return real(path, text, **kw)

    monkeypatch.setattr(files, "write_text", failing)
    with pytest.raises(OSError):
        write_decks(cases, tmp_path / "b", mesh_mm=1.5)
    assert len(calls) == 2 and not (tmp_path / "b").exists()


def test_theta_out_of_range_is_refused_before_any_deck(tmp_path):
    out = tmp_path / "b"
    r = run_cli("sweep", "P8p-P7p", "--chi", "0.3", "--theta", "0,1e300", "--decks-only", "-o", out)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--theta" in r.stderr and "-180" in r.stderr
    assert not out.exists()
