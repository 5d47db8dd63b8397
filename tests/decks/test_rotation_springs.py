"""The unit-cell deck's rotation springs: without friction a hard disc's rotation is a
zero-energy mode, in which CalculiX's meshed discs drifted (±55° with a 100 MPa disc) until
their limited contact arcs turned out of the contacts and the run stalled at ε ≈ −0.08."""

import re
import shutil

import numpy as np
import pytest

from granular_cli.decks import run_unit_cell, unit_cell_deck
from granular_cli.decks.results import read_frd_field, read_inp_mesh
from granular_cli.decks.unit_cell import ROTATION_SPRING
from granular_cli.geometry.design import make_design
from granular_cli.materials import shipped_material


@pytest.fixture(scope="module")
def design():
    return make_design()


def _hard(E: float):
    return shipped_material("VeroWhite").model_copy(update={"name": f"VeroWhite-E{E:g}", "E_MPa": E})


def _turn_springs(text: str):
    """(rows [(eid, n1, n2)], dof line, stiffness) of the E_TURN block, or None."""
    m = re.search(r"\*ELEMENT, TYPE=SPRING2, ELSET=E_TURN\n(.*?)\*SPRING, ELSET=E_TURN\n([^\n]*)\n([^\n]*)\n",
                  text, re.S)
    if m is None:
        return None
    rows = [tuple(int(v) for v in line.split(",")) for line in m.group(1).strip().splitlines()]
    return rows, m.group(2).replace(" ", ""), float(m.group(3))


@pytest.mark.parametrize("dialect", ["calculix", "abaqus"])
def test_a_frictionless_cell_ties_each_real_hard_disc_across_its_width(design, dialect, tmp_path):
    deck = unit_cell_deck(design, mesh_mm=1.2, strain=-0.1, mu=0.0, hard=_hard(100.0), dialect=dialect)
    rows, dof, k = _turn_springs(deck.text)
    real_hard = [p for p in deck.meta["particles"] if p[0] == "S" and p[5] == 0 and p[6] == 0]
    assert len(rows) == len(real_hard) == 2 and dof == "2,2"
    # k = ROTATION_SPRING E_hard T (N/mm); ±1e-9 relative: the deck writes it to 10 digits
    assert k == pytest.approx(ROTATION_SPRING * 100.0 * design.thickness_mm, rel=1e-9)
    path = tmp_path / "cell.inp"
    path.write_text(deck.text)
    nodes, _ = read_inp_mesh(path)
    for (_, a, b), p in zip(rows, real_hard):
        first, last = p[7], p[8]
        assert first <= a <= last and first <= b <= last          # both nodes on that disc
        xs = np.array([nodes[n][0] for n in range(first, last + 1)])
        # its x-extreme nodes: on the rim at ±r from the centre (1e-6 mm: gmsh puts them on the circle)
        assert nodes[a][0] == pytest.approx(xs.max(), abs=1e-12) and nodes[b][0] == pytest.approx(xs.min(), abs=1e-12)
        assert nodes[a][0] - nodes[b][0] == pytest.approx(2 * p[3], abs=1e-6)
        assert nodes[a][1] == pytest.approx(nodes[b][1], abs=1e-6)


def test_friction_or_a_request_decides_the_springs(design):
    assert _turn_springs(unit_cell_deck(design, mesh_mm=1.2, strain=-0.1, mu=0.1).text) is None
    # μ left to the contact table (0.1): friction, so no springs
    assert _turn_springs(unit_cell_deck(design, mesh_mm=1.2, strain=-0.1).text) is None
    assert _turn_springs(unit_cell_deck(design, mesh_mm=1.2, strain=-0.1, mu=0.0, restrain_rotation=False).text) is None
    forced = _turn_springs(unit_cell_deck(design, mesh_mm=1.2, strain=-0.1, mu=0.1, restrain_rotation=True).text)
    assert forced is not None and len(forced[0]) == 2


def _rotations_deg(deck_path):
    """(increments, real hard discs) best-fit rigid rotation of each real hard disc, degrees."""
    from granular_cli.decks.deck import read_meta

    meta = read_meta(deck_path)
    nodes, _ = read_inp_mesh(deck_path)
    _, disp = read_frd_field(deck_path.with_suffix(".frd"))
    out = []
    for p in meta["particles"]:
        if p[0] != "S" or p[5] or p[6]:
            continue
        ids = range(p[7], p[8] + 1)
        X = np.array([nodes[n] for n in ids])
        U = np.array([disp[n][:, :2] for n in ids])                # (m, k, 2)
        A = X - X.mean(0)
        rot = []
        for i in range(U.shape[1]):
            B = X + U[:, i] - (X + U[:, i]).mean(0)
            M = A.T @ B
            rot.append(np.degrees(np.arctan2(M[0, 1] - M[1, 0], M[0, 0] + M[1, 1])))
        out.append(rot)
    return np.array(out).T


@pytest.mark.calculix
@pytest.mark.skipif(shutil.which("ccx") is None, reason="ccx (calculix-ccx) is not installed")
def test_a_frictionless_cell_with_a_compliant_hard_disc_runs_past_the_old_stall(design, tmp_path):
    # 100 MPa (40:1 to DM60): without the springs this 1.2 mm cell stopped at ε ≈ −0.064 … −0.07
    # (its discs turned by up to 58°); with them it runs on, the discs barely turn, and the
    # stress keeps growing
    res = run_unit_cell(design, workdir=tmp_path, mesh_mm=1.2, strain=-0.1, mu=0.0, hard=_hard(100.0),
                        timeout_s=240)
    assert res.converged, res.message
    assert res.strain[-1] == pytest.approx(-0.1, abs=1e-6)
    assert np.all(np.diff(res.stress_MPa) <= 2e-4) and -0.12 < res.at(-0.1) < -0.05
    # rotation held: under a degree (the spring allows k⁻¹·(moment) — the contact tractions' moment
    # about the centre, nearly zero without friction)
    assert np.abs(_rotations_deg(tmp_path / "unit_cell.inp")).max() < 1.0
