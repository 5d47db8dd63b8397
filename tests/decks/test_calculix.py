"""Physics checks that run CalculiX (ccx).  Skipped only when ccx is not installed; CI installs it.

Budget: well under a minute in total (coarse mesh, modest strain).
"""

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

from granular_cli.decks import homogeneous_cell_deck, run_deck, run_unit_cell
from granular_cli.geometry.design import make_design
from granular_cli.materials import get_material

pytestmark = [pytest.mark.calculix,
              pytest.mark.skipif(shutil.which("ccx") is None, reason="ccx (calculix-ccx) is not installed")]


def test_homogeneous_mooney_rivlin_cell_matches_closed_form(tmp_path):
    # reference sheet: F̄ = diag(1, 0.9), plane stress DM60 -> P22 = −0.385650, P11 = −0.167097 MPa
    deck = homogeneous_cell_deck(get_material("DM60"), [[1.0, 0.0], [0.0, 0.9]])
    path = tmp_path / "block.inp"
    path.write_text(deck.text)
    res = run_deck(path, timeout_s=120)
    assert res.converged
    P = res.P[-1]
    assert P[1, 1] == pytest.approx(-0.385650, abs=2e-6)
    assert P[0, 0] == pytest.approx(-0.167097, abs=2e-6)
    assert abs(P[0, 1]) < 1e-9 and abs(P[1, 0]) < 1e-9


def test_homogeneous_shear_gives_symmetric_cauchy(tmp_path):
    # a simple shear through the same virtual nodes: P F^T (∝ Cauchy) must be symmetric
    F = np.array([[1.0, 0.1], [0.0, 1.0]])
    deck = homogeneous_cell_deck(get_material("DM60"), F)
    path = tmp_path / "shear.inp"
    path.write_text(deck.text)
    res = run_deck(path, timeout_s=120)
    sigma = res.P[-1] @ F.T
    assert res.converged and abs(sigma[0, 1]) > 1e-3
    assert sigma[0, 1] == pytest.approx(sigma[1, 0], rel=1e-4)


def check_cell_response(res, *, min_stress=0.01, min_pressure=0.05):
    """Compressive σ_eng growing with compression, and contact actually carrying load."""
    assert res.converged, res.message
    s = res.stress_MPa
    assert s[-1] < -min_stress, f"final stress {s[-1]:.3g} MPa is not compressive"
    assert np.all(np.diff(s) <= 2e-4), "stress does not grow with compression"
    assert res.contact_pressure_MPa.size and res.contact_pressure_MPa.max() > min_pressure, "no contact pressure"


@pytest.fixture(scope="module")
def design():
    return make_design()


def test_coarse_paper_cell_compresses_through_contact(design, tmp_path):
    res = run_unit_cell(design, workdir=tmp_path, mesh_mm=1.2, strain=-0.06, timeout_s=240)
    check_cell_response(res)
    # the soft–hard chains carry it: a stress of tens of kPa at ε = −0.06 (0.041 MPa at −0.05, 1.0 mm)
    assert -0.08 < res.at(-0.05) < -0.02
    # the loading frame is a rotation of P̄: invariants agree
    assert np.trace(res.P_star[-1]) == pytest.approx(np.trace(res.P[-1]), abs=1e-12)
    # centroids: the real particles, in the deformed cell
    assert res.centroids.shape[1:] == (3, 2) and res.kinds == ("L", "S", "S")


def test_cell_without_contact_fails_the_check(design, tmp_path):
    # a deck whose contact is silently dropped must not pass for a working model
    res = run_unit_cell(design, workdir=tmp_path, mesh_mm=1.2, strain=-0.03, contact=False, timeout_s=240)
    with pytest.raises(AssertionError):
        check_cell_response(res)


def test_verify_cli_json(design, tmp_path):
    dj = tmp_path / "design.json"
    dj.write_text(design.to_json())
    deck = tmp_path / "cell.inp"
    exe = [sys.executable, "-m", "granular_cli.cli.app"]
    made = subprocess.run(exe + ["deck", "abaqus", str(dj), "--dialect", "calculix", "--mesh", "1.2",
                                 "--strain", "-0.03", "-o", str(deck)], capture_output=True, text=True)
    assert made.returncode == 0, made.stderr
    run = subprocess.run(exe + ["verify", str(deck), "--json", "--timeout", "240"], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)
    assert out["converged"] is True
    assert len(out["strain"]) == len(out["stress_MPa"]) > 3
    assert out["strain"][-1] == pytest.approx(-0.03)
    assert out["stress_MPa"][-1] < 0


def test_a_terminated_verify_stops_calculix_with_it(design, tmp_path):
    """`kill` (SIGTERM) of a granular command running CalculiX: ccx runs in a session of its own,
    and was left running (with its folder) when the command vanished; now the command unwinds,
    kills it, and exits 143 (128 + SIGTERM)."""
    import signal
    import time
    import uuid

    dj = tmp_path / "design.json"
    dj.write_text(design.to_json())
    deck = tmp_path / f"term_{uuid.uuid4().hex[:8]}.inp"          # a job name no other run has
    exe = [sys.executable, "-m", "granular_cli.cli.app"]
    made = subprocess.run(exe + ["deck", "abaqus", str(dj), "--dialect", "calculix", "--mesh", "0.6",
                                 "--strain", "-0.2", "-o", str(deck)], capture_output=True, text=True)
    assert made.returncode == 0, made.stderr

    def ccx_running() -> bool:
        return subprocess.run(["pgrep", "-f", f"ccx -i {deck.stem}"], capture_output=True).returncode == 0

    proc = subprocess.Popen(exe + ["verify", str(deck), "--timeout", "600"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    t = time.monotonic()
    while not ccx_running() and time.monotonic() - t < 60 and proc.poll() is None:
        time.sleep(0.1)
    assert ccx_running(), "ccx did not start"
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=30) == 128 + signal.SIGTERM
    time.sleep(0.5)
    assert not ccx_running()
