"""The full-size specimen model (``--model full``): meshes, walls, neighbour contact, the deck,
the .geo script, the reader, and — with ccx — the paper's specimen compressed by the top plate.

The ccx test runs the paper's 111-part specimen (P8'→P7', χ = 0.4, 5×3 periods) at a 2.5 mm
mesh to ε_eng = −0.03: measured 75–115 s on 2 threads (docs/decks.md).
"""

import importlib
import json
import math
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

from granular_cli.decks import full_specimen_deck, read_meta, read_specimen_result, specimen_layout
from granular_cli.decks.geo import specimen_geo
from granular_cli.decks.part_mesh import part_mesh
from granular_cli.decks.results import read_inp_mesh
from granular_cli.errors import InputError
from granular_cli.fabrication import make_specimen
from granular_cli.geometry.design import make_design

EXE = [sys.executable, "-m", "granular_cli.cli.app"]
MESH = 2.5
STRAIN = -0.03


@pytest.fixture(scope="module")
def specimen():
    return make_specimen(make_design(), (5, 3))  # the paper's 111-part specimen


@pytest.fixture(scope="module")
def deck(specimen):
    return full_specimen_deck(specimen, mesh_mm=MESH, strain=STRAIN, dialect="calculix")


def keywords(text):
    return [ln.split(",")[0].strip() for ln in text.splitlines() if ln.startswith("*") and not ln.startswith("**")]


def blocks(text, keyword):
    """Data lines under each occurrence of ``keyword`` (a keyword line prefix)."""
    out, cur = [], None
    for ln in text.splitlines():
        if ln.startswith("**"):
            continue
        if ln.startswith("*"):
            cur = [] if ln.upper().startswith(keyword) else None
            if cur is not None:
                out.append((ln, cur))
        elif cur is not None:
            cur.append(ln)
    return out


def test_paper_specimen_has_111_parts(specimen):
    assert len(specimen.parts) == 111


def test_deck_keyword_structure_and_header(deck, specimen):
    text = deck.text
    kw = keywords(text)
    # flat deck in the order mesh, materials, contact, springs, steps; nothing ccx ignores or rejects
    order = ["*HEADING", "*NODE", "*ELEMENT", "*NSET", "*SURFACE", "*MATERIAL", "*SOLID SECTION",
             "*SURFACE INTERACTION", "*CONTACT PAIR", "*SPRING", "*STEP", "*STATIC", "*BOUNDARY", "*NODE PRINT",
             "*END STEP"]
    firsts = [kw.index(k) for k in order]
    assert firsts == sorted(firsts)
    for bad in ("*PART", "*INSTANCE", "*ASSEMBLY", "*CONTACT", "*CONTACT INCLUSIONS", "*RIGID BODY"):
        assert bad not in kw
    assert "TYPE=SEGMENTS" not in text and "PENALTY" not in text
    assert re.search(r"^\*ELEMENT, TYPE=CPS4R, ELSET=E_SOFT$", text, re.M)
    assert re.search(r"^\*ELEMENT, TYPE=CPS4R, ELSET=E_HARD$", text, re.M)
    assert re.search(r"^\*ELEMENT, TYPE=CPS4R, ELSET=E_WALL$", text, re.M)
    # plane stress with the specimen's thickness line under every section
    sections = blocks(text, "*SOLID SECTION")
    assert len(sections) == 3 and all(lines == ["6.5"] for _, lines in sections)
    assert "*HYPERELASTIC, MOONEY-RIVLIN" in text and kw.count("*ELASTIC") == 2  # VeroWhite and the wall
    assert kw.count("*STEP") == 2 and all("NLGEOM" in ln for ln in text.splitlines() if ln.startswith("*STEP"))
    # every contact pair surface to surface
    pairs = [ln for ln in text.splitlines() if ln.startswith("*CONTACT PAIR")]
    assert pairs and all(ln.endswith("TYPE=SURFACE TO SURFACE") for ln in pairs)
    # the header states the tool version and the design, and the meta reads back
    from granular_cli import __version__

    assert f"written by granular {__version__}" in text
    assert "P8'->P7'" in text.splitlines()[0] and "chi = 0.4" in text
    meta = read_meta(text)
    assert meta["model"] == "full" and meta["dialect"] == "calculix"
    assert meta["width_mm"] == pytest.approx(specimen.width_mm) and meta["height_mm"] == pytest.approx(75.6)
    assert meta["thickness_mm"] == 6.5 and len(meta["particles"]) == 111
    assert meta["design"]["pair"] == "P8'->P7'" and meta["strain"] == STRAIN


def test_dialects_differ_where_ccx_does(specimen):
    abq = full_specimen_deck(specimen, mesh_mm=MESH, strain=STRAIN, dialect="abaqus").text
    ccx = full_specimen_deck(specimen, mesh_mm=MESH, strain=STRAIN, dialect="calculix").text
    assert "PRESSURE-OVERCLOSURE=HARD" in abq and "PRESSURE-OVERCLOSURE=LINEAR" not in abq
    assert "PRESSURE-OVERCLOSURE=LINEAR" in ccx and "PRESSURE-OVERCLOSURE=HARD" not in ccx
    assert "*STEP, NLGEOM=YES" in abq and "*STEP, NLGEOM," in ccx
    assert "*OUTPUT, FIELD" in abq and "*NODE FILE" in ccx
    assert "TOTALS=YES" in abq and "TOTALS=ONLY" in ccx
    # CalculiX friction carries a stick slope, ABAQUS only μ
    assert [lines for _, lines in blocks(abq, "*FRICTION")][0] == ["0.1"]
    assert re.fullmatch(r"0\.1, [0-9.e+-]+", blocks(ccx, "*FRICTION")[0][1][0])
    # CalculiX only: every step keeps the real contact stiffness when ccx reattempts an increment
    # (KSCALEMAX = 1; the default 100 made the run to ε = −0.2 stop at −0.165, full_specimen.py)
    controls = blocks(ccx, "*CONTROLS")
    assert [ln for ln, _ in controls] == ["*CONTROLS, PARAMETERS=CONTACT"] * 2
    assert all(lines == ["0.001, 0.1, 1, 60"] for _, lines in controls)
    assert "*CONTROLS" not in abq


def test_every_part_is_meshed_with_quads_filling_its_outline(deck, specimen, tmp_path):
    path = tmp_path / "full.inp"
    path.write_text(deck.text)
    nodes, elems = read_inp_mesh(path)
    meta = deck.meta
    covered = set()
    for row, part in zip(meta["particles"], specimen.parts):
        kind, cx, cy, r, pid, _, _, n0, n1, e0, e1 = row
        assert pid == part.id and (kind == "L") == (part.kind == "soft")
        ids = range(e0, e1 + 1)
        assert len(ids) >= 4
        covered.update(ids)
        xy = np.array([[nodes[n] for n in elems[e]] for e in ids])
        x, y = xy[..., 0], xy[..., 1]
        area = 0.5 * (x * np.roll(y, -1, 1) - np.roll(x, -1, 1) * y).sum(1)
        assert (area > 0).all(), f"part {pid} has clockwise or flat quads"
        # the polygonal mesh is inscribed in the exact outline: a little less area, within the sagitta
        assert 0.93 * part.area_mm2 < area.sum() <= part.area_mm2 * (1 + 1e-9), (pid, part.shape)
        # nothing outside the cavity
        pts = np.array([nodes[n] for n in range(n0, n1 + 1)])
        assert pts[:, 0].min() > -1e-9 and pts[:, 0].max() < specimen.width_mm + 1e-9
        assert pts[:, 1].min() > -1e-9 and pts[:, 1].max() < specimen.height_mm + 1e-9
    assert covered == set(range(1, deck.stats["elements"] + 1))
    assert {p.shape for p in specimen.parts} == {"full", "half", "segment"}


def test_initial_contact_points_are_nodes_of_both_parts(specimen):
    # a tangent contact between inscribed polygons would start open by up to two sagittas
    layout = specimen_layout(specimen, strain=STRAIN)
    meshes = [part_mesh(b.part, MESH, layout.contact_angles(b.index)) for b in layout.bodies]
    touching = [c for c in layout.contacts if abs(c.initial_gap) < 1e-6]
    assert len(touching) == 198  # every soft–hard contact of the specimen
    for c in touching:
        a, b = layout.bodies[c.slave], layout.bodies[c.master]
        d = np.subtract(b.centre, a.centre)
        point = np.asarray(a.centre) + d * a.radius / np.linalg.norm(d)
        for body in (a, b):
            xy = meshes[body.index].nodes + body.centre
            assert np.min(np.linalg.norm(xy - point, axis=1)) < 1e-6


@pytest.mark.parametrize("jitter", [1e-3, 5e-3])
def test_a_perturbed_layout_keeps_a_node_at_every_contact(specimen, jitter):
    """``perturbed_specimen`` leaves no pair tangent (gaps of ± a few jitters); each part still
    gets a node where its own circle faces every neighbour it (nearly) touches, so the two
    polygons start the jitter apart, not two sagittas (up to 0.1 mm at 2.5 mm) — before the
    tenth session's TOUCH_MM none of the 198 contacts got one."""
    from granular_cli.decks.specimen_layout import TOUCH_MM
    from granular_cli.fabrication import MAX_JITTER_MM, perturbed_specimen

    assert jitter <= MAX_JITTER_MM
    for seed in range(12):                     # at the largest jitter the margin is 7 std of a gap
        lay = specimen_layout(perturbed_specimen(specimen, MAX_JITTER_MM, seed=seed), strain=STRAIN)
        assert sum(abs(c.initial_gap) <= TOUCH_MM for c in lay.contacts) == 198, seed
    layout = specimen_layout(perturbed_specimen(specimen, jitter, seed=3), strain=STRAIN)
    near = [c for c in layout.contacts if abs(c.initial_gap) <= TOUCH_MM]
    assert len(near) == 198 and not any(abs(c.initial_gap) < 1e-9 for c in near)
    assert max(abs(c.initial_gap) for c in near) < 5 * jitter
    meshes = {}
    for c in near[::7]:                        # a sample: meshing every part takes a while
        a, b = layout.bodies[c.slave], layout.bodies[c.master]
        d = np.subtract(b.centre, a.centre)
        u = d / np.linalg.norm(d)
        for body, point in ((a, np.asarray(a.centre) + u * a.radius), (b, np.asarray(b.centre) - u * b.radius)):
            if body.index not in meshes:
                meshes[body.index] = part_mesh(body.part, MESH, layout.contact_angles(body.index))
            xy = meshes[body.index].nodes + body.centre
            assert np.min(np.linalg.norm(xy - point, axis=1)) < 1e-6


def test_contact_pairs_only_between_neighbours(deck, specimen):
    parts = specimen.parts
    n = len(parts)
    layout = specimen_layout(specimen, strain=STRAIN)
    assert deck.stats["contact_pairs"] == len(layout.contacts) == 198
    assert deck.stats["contact_pairs"] < 0.05 * n * (n - 1) / 2  # 198 of 6105 possible pairs
    R = max(p.radius for p in parts)
    seen = set()
    for c in layout.contacts:
        a, b = parts[c.slave], parts[c.master]
        gap = math.dist(a.centre, b.centre) - a.radius - b.radius
        assert gap < 0.35 * R + 1e-9, (a.id, b.id, gap)  # within the neighbour margin
        assert not (a.kind == "hard" and b.kind == "soft"), "the soft surface is the slave"
        seen.add(frozenset((c.slave, c.master)))
    assert len(seen) == len(layout.contacts)  # each pair once
    # brute force: every pair that touches at the start is a contact pair
    for i in range(n):
        for j in range(i + 1, n):
            gap = math.dist(parts[i].centre, parts[j].centre) - parts[i].radius - parts[j].radius
            if gap < 1e-6:
                assert frozenset((i, j)) in seen, (parts[i].id, parts[j].id)
    # at the design's strain (−0.2) the compression brings soft–soft and hard–hard neighbours in
    wide = specimen_layout(specimen)
    kinds = {(wide.bodies[c.slave].kind, wide.bodies[c.master].kind) for c in wide.contacts}
    assert kinds == {("L", "S"), ("L", "L"), ("S", "S")} and 198 < len(wide.contacts) < 400


def test_walls_and_plate(deck, specimen):
    text, meta = deck.text, deck.meta
    nsets = {ln.split("=")[1] for ln in text.splitlines() if ln.startswith("*NSET")}
    assert {"NBOTTOM", "NLEFT", "NRIGHT", "NPLATE"} <= nsets and deck.stats["wall_elements"] > 0
    # final step: walls fixed, the plate moved to ε H
    last = blocks(text, "*BOUNDARY")[-1][1]
    for w in ("NBOTTOM", "NLEFT", "NRIGHT"):
        assert f"{w}, 1, 2, 0." in last
    assert "NPLATE, 1, 1, 0." in last
    u = [float(ln.split(",")[3]) for ln in last if ln.startswith("NPLATE, 2, 2")]
    assert u == [pytest.approx(STRAIN * specimen.height_mm)]
    # RF of the plate is printed on its node set (its nodes belong to elements)
    assert "*NODE PRINT, NSET=NPLATE, TOTALS=ONLY" in text
    # every trimmed piece has a pair with the wall that cut it, every bottom/top half with the plate/bottom
    layout = specimen_layout(specimen, strain=STRAIN)
    walls_of = {}
    for w in layout.wall_contacts:
        walls_of.setdefault(w.body, set()).add(w.wall)
    for b in layout.bodies:
        if b.shape == "half":
            assert walls_of[b.index] & {"BOTTOM", "PLATE"}
        elif b.shape == "segment":
            assert walls_of[b.index] & {"LEFT", "RIGHT"}
    assert meta["wall_pairs"] == len(layout.wall_contacts) == 36
    # wall friction from the contact table (particle–fixture μ = 0.1) on the wall interactions
    wall_it = text[text.index("*SURFACE INTERACTION, NAME=WALL_SOFT"):]
    assert wall_it.split("\n")[3].startswith("*FRICTION") and wall_it.split("\n")[4].startswith("0.1,")


def test_friction_card_left_out_when_mu_is_zero(specimen):
    text = full_specimen_deck(specimen, mesh_mm=MESH, strain=STRAIN, mu=0.0, mu_wall=0.0).text
    assert "*FRICTION" not in text
    text = full_specimen_deck(specimen, mesh_mm=MESH, strain=STRAIN, mu_wall=0.0).text
    blocks_ = text.split("*SURFACE INTERACTION, NAME=")
    by_name = {b.split("\n")[0]: b for b in blocks_[1:]}
    assert "*FRICTION" in by_name["PARTICLES"] and "*FRICTION" not in by_name["WALL_SOFT"].split("*CONTACT PAIR")[0]


@pytest.mark.parametrize("kwargs,words", [
    ({"mesh_mm": 7.0}, ["mesh size = 7", "soft radius 6"]),
    ({"mesh_mm": -1.0}, ["mesh size", "positive"]),
    ({"strain": 0.1}, ["strain = 0.1", "[-0.6, 0)"]),
    ({"dialect": "ansys"}, ["ansys", "abaqus, calculix"]),
    ({"mu_wall": -0.1}, ["wall friction", "-0.1"]),
])
def test_bad_input_names_the_value(specimen, kwargs, words):
    with pytest.raises(InputError) as err:
        full_specimen_deck(specimen, **{"strain": STRAIN, **kwargs})
    for w in words:
        assert w in str(err.value)


def test_a_design_is_not_a_specimen():
    with pytest.raises(InputError, match="specimen"):
        full_specimen_deck(make_design())


def test_reader_gives_sigma_eng_from_plate_force(deck, tmp_path):
    # a .dat as ccx writes it: σ_eng = F_plate / (W0 T0), ε_eng = t ε
    path = tmp_path / "full.inp"
    path.write_text(deck.text)
    W, T = deck.meta["width_mm"], deck.meta["thickness_mm"]
    rows = []
    for t, f in ((0.5, -2.0), (1.0, -5.0)):
        for name, fy in (("NBOTTOM", -f), ("NLEFT", 0.0), ("NRIGHT", 0.0), ("NPLATE", f)):
            rows.append(f" total force (fx,fy,fz) for set {name} and time  {t:.7E}\n\n"
                        f"        1.000000E-03 {fy: .6E}  0.000000E+00\n")
    path.with_suffix(".dat").write_text("\n".join(rows))
    res = read_specimen_result(path)
    assert res.strain.tolist() == pytest.approx([0.5 * STRAIN, STRAIN])
    assert res.stress_MPa.tolist() == pytest.approx([-2.0 / (W * T), -5.0 / (W * T)])
    assert res.wall_forces_N["BOTTOM"][1, 1] == pytest.approx(5.0)
    # the hold step ends at |ε| = 0.01 (larger than −0.015): the first point is held
    assert res.hold_strain == pytest.approx(-0.01) and res.released.tolist() == [True, True]


def test_geo_script_meshes_to_quads_with_every_part(specimen, tmp_path):
    text = specimen_geo(specimen, mesh_mm=MESH)
    assert text.count("Plane Surface(") == 111 + 4 and "Recombin" in text
    path = tmp_path / "full.geo"
    path.write_text(text)
    import gmsh

    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(str(path))
        gmsh.model.mesh.generate(2)
        types, _, _ = gmsh.model.mesh.getElements(2)
        assert list(types) == [3]
        names = {gmsh.model.getPhysicalName(*g): len(gmsh.model.getEntitiesForPhysicalGroup(*g))
                 for g in gmsh.model.getPhysicalGroups(2)}
    finally:
        gmsh.finalize()
    assert names == {"SOFT": 45, "HARD": 66, "WALL_BOTTOM": 1, "WALL_LEFT": 1, "WALL_RIGHT": 1, "WALL_PLATE": 1}


@pytest.fixture(scope="module")
def files(specimen, tmp_path_factory):
    d = tmp_path_factory.mktemp("full")
    (d / "specimen.json").write_text(specimen.to_json())
    (d / "design.json").write_text(make_design().to_json())
    return d


def run(*args):
    return subprocess.run(EXE + [str(a) for a in args], capture_output=True, text=True)


def test_cli_deck_full_abaqus_and_gmsh(files):
    out = files / "full.inp"
    r = run("deck", "abaqus", files / "specimen.json", "--model", "full", "--mesh", MESH, "--strain", STRAIN,
            "-o", out, "--json")
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["model"] == "full" and s["parts"] == 111 and s["contact_pairs"] == 198 and s["wall_pairs"] == 36
    assert read_meta(out)["dialect"] == "abaqus"
    geo = files / "full.geo"
    r = run("deck", "gmsh", files / "specimen.json", "--model", "full", "--mesh", MESH, "-o", geo)
    assert r.returncode == 0, r.stderr
    assert geo.read_text().count("Plane Surface(") == 115


def test_cli_deck_full_jitter_moves_the_parts_and_keeps_the_model(files):
    """--jitter: the same model (parts, contact and wall pairs) on a perturbed layout — other
    node coordinates over the same extent, the jitter in the header; refused outside 0 … 0.005 mm,
    for the unit cell, and
    with a negative seed, in one line and without writing the file."""
    exact, shaken = files / "exact.inp", files / "shaken.inp"
    base = ("deck", "abaqus", files / "specimen.json", "--model", "full", "--mesh", MESH, "--json")
    a = run(*base, "-o", exact)
    b = run(*base, "--jitter", "0.001", "--seed", "2", "-o", shaken)
    assert a.returncode == 0 and b.returncode == 0, a.stderr + b.stderr
    sa, sb = json.loads(a.stdout), json.loads(b.stdout)
    assert sb["jitter_mm"] == 0.001 and sb["seed"] == 2 and sa["jitter_mm"] == 0.0 and sa["seed"] is None
    assert "jitter of 0.001 mm (seed 2)" in shaken.read_text() and "jitter" not in exact.read_text()
    for k in ("parts", "contact_pairs", "wall_pairs"):
        assert sa[k] == sb[k]

    def nodes(path):                           # every *NODE block's coordinates
        out, inside = [], False
        for line in path.read_text().splitlines():
            if line.startswith("*"):
                inside = line.upper().startswith("*NODE") and not line.upper().startswith("*NODE ")
                continue
            if inside and line.strip():
                out.append([float(v) for v in line.split(",")[1:3]])
        return np.array(out)

    na, nb = nodes(exact), nodes(shaken)
    # other meshes (every part's contact nodes move with it), over the same extent
    assert len(na) > 1000 and len(nb) > 1000 and (len(na) != len(nb) or not np.array_equal(na, nb))
    assert np.abs(na.min(axis=0) - nb.min(axis=0)).max() < 0.01 and np.abs(na.max(axis=0) - nb.max(axis=0)).max() < 0.01
    for bad, what in ((("--jitter", "0.5"), "jitter"), (("--jitter", "nan"), "--jitter"),
                      (("--jitter", "-0.001"), "jitter"), (("--seed", "-1"), "--seed")):
        out = files / "bad.inp"
        r = run(*base[:-1], *bad, "-o", out)
        assert r.returncode == 2 and what in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
        assert not out.exists()
    r = run("deck", "abaqus", files / "specimen.json", "--jitter", "0.001", "-o", files / "cell.inp")
    assert r.returncode == 2 and "--model full" in r.stderr and not (files / "cell.inp").exists()


def test_cli_full_needs_a_specimen(files):
    out = files / "x.inp"
    r = run("deck", "abaqus", files / "design.json", "--model", "full", "-o", out)
    assert r.returncode == 2 and "granular specimen" in r.stderr and not out.exists()
    r = run("deck", "abaqus", files / "specimen.json", "--model", "full", "--mesh", "7", "-o", out)
    assert r.returncode == 2 and "soft radius" in r.stderr and len(r.stderr.strip().splitlines()) == 1


@pytest.mark.calculix
@pytest.mark.skipif(shutil.which("ccx") is None, reason="ccx (calculix-ccx) is not installed")
def test_paper_specimen_compresses_in_ccx(files):
    deck = files / "full_ccx.inp"
    r = run("deck", "abaqus", files / "specimen.json", "--model", "full", "--dialect", "calculix",
            "--mesh", MESH, "--strain", STRAIN, "-o", deck)
    assert r.returncode == 0, r.stderr
    r = run("verify", deck, "--json", "--timeout", "400")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["model"] == "full" and out["converged"] is True
    eps, sig = np.array(out["strain"]), np.array(out["stress_MPa"])
    released = np.array(out["released"])
    assert eps[-1] == pytest.approx(STRAIN) and released.sum() > 5
    # after the holding step the plate force is compressive and, once the first increment has
    # relaxed the held state (σ_eng drops from −0.0078 to about −0.0035 MPa), grows with the strain
    s = sig[released]
    assert np.all(s < 0) and s[-1] < -0.005, s
    assert np.all(np.diff(s[1:]) < 2e-5), s
    assert s[-1] < 2 * s[1]  # at least doubles from the release to ε = −0.03
    # the load goes through the contacts into the fixture: plate + walls + (weak springs) ≈ 0
    F = {k: np.array(v) for k, v in out["wall_forces_N"].items()}
    total = F["PLATE"][-1, 1] + F["BOTTOM"][-1, 1] + F["LEFT"][-1, 1] + F["RIGHT"][-1, 1]
    assert abs(total) < 0.02 * abs(F["PLATE"][-1, 1])
    assert F["BOTTOM"][-1, 1] > 0.9 * -F["PLATE"][-1, 1]
    # the side walls push back symmetrically (the specimen is mirror-symmetric)
    assert F["LEFT"][-1, 0] > 0 and F["LEFT"][-1, 0] == pytest.approx(-F["RIGHT"][-1, 0], rel=0.05)
    assert max(out["max_contact_pressure_MPa"]) > 0.05


@pytest.mark.parametrize("strain,jitter", [(STRAIN, 0.0), (-0.2, 0.0), (-0.6, 0.0), (-0.2, 5e-3)])
def test_neighbour_search_keeps_exactly_the_pairs_of_a_search_over_all_pairs(specimen, strain, jitter, monkeypatch):
    """``_pairs_within`` (a k-d tree, the bound |F(t) D| ≥ (1 + ε)|D|) leaves out only pairs the
    path sampling would drop: the layout is the one every pair gives (np.triu_indices, the
    search before the k-d tree), contact for contact and wall for wall, in the same order."""
    from granular_cli.fabrication import perturbed_specimen

    sl = importlib.import_module("granular_cli.decks.specimen_layout")   # the module: the package exports the function

    s = perturbed_specimen(specimen, jitter, seed=1) if jitter else specimen
    fast = sl.specimen_layout(s, strain=strain)
    monkeypatch.setattr(sl, "_pairs_within", lambda C, reach: np.triu_indices(len(C), 1))
    every = sl.specimen_layout(s, strain=strain)
    assert fast.contacts == every.contacts and fast.wall_contacts == every.wall_contacts
    assert len(fast.contacts) >= 198
    assert [fast.contact_angles(b.index) for b in fast.bodies] == [every.contact_angles(b.index) for b in every.bodies]


def test_a_large_specimen_lays_out_in_seconds(monkeypatch):
    """20×20 periods (2400 parts): the search over every pair held a 3.4 GB array and the
    contact angles scanned every pair per body (29 s for `granular make --cells 20x20`); the
    tree keeps it linear. Checked on what it returns, not on the time: each body's angles are
    those of its own pairs."""
    sl = importlib.import_module("granular_cli.decks.specimen_layout")
    big = make_specimen(make_design(), (20, 20))
    seen = []
    within = sl._pairs_within
    monkeypatch.setattr(sl, "_pairs_within", lambda C, reach: seen.append(within(C, reach)) or seen[-1])
    layout = sl.specimen_layout(big, strain=STRAIN)
    n = len(layout.bodies)
    assert n > 2000 and len(seen[0][0]) < 20 * n           # candidates linear in the bodies, not n²/2
    touching = sum(abs(c.initial_gap) <= sl.TOUCH_MM for c in layout.contacts)
    angles = sum(len(layout.contact_angles(b.index, tol_mm=sl.TOUCH_MM)) for b in layout.bodies)
    walls = sum(abs(w.initial_gap) <= sl.TOUCH_MM for w in layout.wall_contacts)
    assert angles == 2 * touching + walls        # each touching pair seen from both of its bodies
