"""gmsh meshes: all quads, counter-clockwise, exact periodic copies, contact arcs."""

import math

import numpy as np
import pytest

from granular_cli.decks import mesh_disc, mesh_particles, unit_cell_deck, unit_cell_layout
from granular_cli.decks.periodic_bc import ghost_ties
from granular_cli.decks.results import read_inp_mesh
from granular_cli.errors import InputError
from granular_cli.geometry.design import make_design


@pytest.mark.parametrize("radius,size", [(6.0, 1.0), (6.0, 0.6), (2.4, 0.5), (2.4, 1.2)])
def test_disc_mesh_is_quads_ccw_and_fills_the_disc(radius, size):
    d = mesh_disc(radius, size)
    x, y = d.nodes[d.quads, 0], d.nodes[d.quads, 1]
    area = 0.5 * (x * np.roll(y, -1, 1) - np.roll(x, -1, 1) * y).sum(1)
    assert d.quads.shape[1] == 4 and (area > 0).all()
    # polygonal area of the inscribed boundary: within the chord error of π r²
    n_edges = len(d.boundary)
    inscribed = 0.5 * n_edges * radius**2 * math.sin(2 * math.pi / n_edges)
    assert area.sum() == pytest.approx(inscribed, rel=1e-9)
    # the boundary is resolved at about the requested size
    assert 0.7 < 2 * math.pi * radius / n_edges / size < 1.3


def test_mesh_size_is_checked():
    with pytest.raises(InputError, match="mesh size"):
        mesh_disc(2.4, 3.0)
    with pytest.raises(InputError, match="mesh size"):
        mesh_disc(2.4, float("nan"))


def test_periodic_node_pairs_match_in_the_written_deck(tmp_path):
    design = make_design()
    deck = unit_cell_deck(design, cells=(2, 1), mesh_mm=1.2)
    path = tmp_path / "cell.inp"
    path.write_text(deck.text)
    nodes, _ = read_inp_mesh(path)  # coordinates as ccx will read them
    layout = unit_cell_layout(design, (2, 1))
    mesh = mesh_particles(layout.particles, 1.2)
    A = np.array([layout.A1, layout.A2]).T
    ties = ghost_ties(layout, mesh)
    assert len(ties) == sum(len(mesh.particle_nodes(g.index)) for g in layout.ghosts)
    worst = max(np.abs(nodes[t.beta + 1] - nodes[t.alpha + 1] - A @ np.array(t.shift)).max() for t in ties)
    assert worst < 1e-9


def test_contact_arcs_face_the_neighbour():
    design = make_design()
    layout = unit_cell_layout(design)
    mesh = mesh_particles(layout.particles, 1.0)
    for c in layout.contacts:
        faces = mesh.arc_faces(c.slave, c.slave_dir, 60.0)
        assert faces
        centre = np.array(layout.particles[c.slave].centre)
        for e, f in faces:
            q = mesh.quads[e]
            mid = 0.5 * (mesh.nodes[q[f - 1]] + mesh.nodes[q[f % 4]]) - centre
            cosang = mid @ np.array(c.slave_dir) / np.linalg.norm(mid)
            assert cosang >= math.cos(math.radians(60.0)) - 1e-12


def test_the_process_signal_handlers_survive_gmsh():
    """gmsh.initialize installs its own SIGTERM handler at the C level: a `kill` of a command that
    had meshed ended it at once (verify refine left ccx running). ``gmsh_initialize`` puts the
    process's handlers back, so the Python one still runs."""
    import subprocess
    import sys

    code = ("import os, signal, sys, time\n"
            "signal.signal(signal.SIGTERM, lambda s, f: sys.exit(143))\n"
            "from granular_cli.decks.mesh import gmsh_initialize\n"
            "import gmsh\n"
            "gmsh_initialize(); gmsh.finalize()\n"
            "os.kill(os.getpid(), signal.SIGTERM)\n"
            "time.sleep(5)\n")
    assert subprocess.run([sys.executable, "-c", code], timeout=60).returncode == 143
