"""``granular make`` end to end, as the README's first command runs it."""

import hashlib
import json

import pytest

from tests.conftest import run_cli


@pytest.fixture(scope="module")
def paper_package(tmp_path_factory):
    root = tmp_path_factory.mktemp("make")
    out = root / "out"
    r = run_cli("make", "-o", out, "--json", env={"GRANULAR_DB": str(root / "db.sqlite")})
    assert r.returncode == 0, r.stderr
    return out, json.loads(r.stdout), root


def test_summary_has_design_parts_files(paper_package):
    out, summary, _ = paper_package
    for key in ("design", "files"):
        assert key in summary
    d = summary["design"]
    assert d["pair"] == "P8'->P7'" and d["chi"] == 0.4 and d["theta_deg"] == pytest.approx(30.0, abs=1e-9)


def test_manifest_checksums_match_files(paper_package):
    out, _, _ = paper_package
    files = json.loads((out / "manifest.json").read_text())["files"]
    assert {"design.json", "report.html", "report.md", "plots/theta.png"} <= {f["file"] for f in files}
    for f in files:
        data = (out / f["file"]).read_bytes()
        assert hashlib.sha256(data).hexdigest() == f["sha256"] and len(data) == f["bytes"]


def test_report_is_self_contained(paper_package):
    out, _, _ = paper_package
    html = (out / "report.html").read_text()
    assert "data:image/png;base64," in html and "P8'-&gt;P7'" in html or "P8'->P7'" in html
    assert 'src="plots/' not in html  # images inlined, the HTML travels alone


def test_second_run_refuses_and_changes_nothing(paper_package):
    out, _, root = paper_package
    before = {p: p.stat().st_mtime_ns for p in out.rglob("*")}
    r = run_cli("make", "-o", out, env={"GRANULAR_DB": str(root / "db.sqlite")})
    assert r.returncode == 2 and "--force" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*")} == before


def test_bad_material_leaves_no_folder(tmp_path):
    out = tmp_path / "x"
    r = run_cli("make", "--soft", "Unobtainium", "-o", out, env={"GRANULAR_DB": str(tmp_path / "db.sqlite")})
    assert r.returncode == 2 and "Unobtainium" in r.stderr
    assert not out.exists() and not [p for p in tmp_path.iterdir() if p.name.startswith(".x.")]


def test_paper_parts_list(paper_package):
    _, summary, _ = paper_package
    got = sorted((p["material"], p["shape"], p["count"], round(p["height_mm"], 2) if p["height_mm"] else None)
                 for p in summary["parts"])
    assert got == sorted([("VeroWhite", "full", 66, None), ("DM60", "full", 27, None),
                          ("DM60", "half", 12, 6.0), ("DM60", "segment", 6, 4.73)])
    assert summary["fixture"]["width_mm"] == pytest.approx(84.746, abs=5e-4)
    assert summary["fixture"]["height_mm"] == pytest.approx(75.6, abs=1e-9)


def test_stl_watertight_and_dxf_audit_clean(paper_package):
    import ezdxf
    import trimesh

    out, _, _ = paper_package
    # the assembled specimen is for viewing: its particles touch, so merged vertices make it non-manifold
    stls = sorted(p for p in (out / "stl").rglob("*.stl") if p.name != "specimen_assembled.stl")
    assert len(stls) >= 6
    for p in stls:
        m = trimesh.load(p, force="mesh")
        assert m.is_watertight and m.volume > 0, p
    doc = ezdxf.readfile(out / "fixture.dxf")
    auditor = doc.audit()
    assert not auditor.has_errors and len(doc.modelspace()) > 100


def test_decks_parse(paper_package):
    out, _, _ = paper_package
    for name in ("unit_cell_abaqus.inp", "unit_cell_ccx.inp", "full_specimen_abaqus.inp", "full_specimen_ccx.inp"):
        text = (out / "decks" / name).read_text()
        keywords = {l.split(",")[0].strip().upper() for l in text.splitlines() if l.startswith("*") and not l.startswith("**")}
        need = {"*NODE", "*ELEMENT", "*CONTACT PAIR", "*STEP", "*STATIC", "*BOUNDARY"}
        need |= {"*EQUATION"} if name.startswith("unit_cell") else set()
        assert need <= keywords, (name, need - keywords)
        assert "granular" in text.splitlines()[0].lower() or "granular" in text[:500].lower()
    assert "Disk(" in (out / "decks" / "unit_cell.geo").read_text()
    assert (out / "decks" / "full_specimen.geo").read_text().count("Curve Loop") >= 111


def test_simulation_in_package(paper_package):
    out, summary, _ = paper_package
    res = json.loads((out / "simulation" / "result.json").read_text())
    assert res["transformed"] is True and min(res["strain"]) == pytest.approx(-0.2)   # the design's target
    assert all(s <= 0 for s in res["stress_MPa"])
    assert (out / "simulation" / "pattern_final.png").stat().st_size > 1000
    report = (out / "report.md").read_text()
    assert "transformed into P7'" in report and "to ε = -0.2 (this package's target strain" in report


def test_the_simulation_and_the_report_follow_the_strain(tmp_path):
    """``--strain`` sets the built-in simulation's last strain and the report's loading note, as
    it sets the design's and the decks'; the report names the target pattern it checked for."""
    out = tmp_path / "p3"
    r = run_cli("make", "P8p-P3p", "--chi", "0.5", "--strain", "-0.1", "-o", out, "--json",
                env={"GRANULAR_DB": str(tmp_path / "db.sqlite")})
    assert r.returncode == 0, r.stderr
    res = json.loads((out / "simulation" / "result.json").read_text())
    assert min(res["strain"]) == pytest.approx(-0.1)
    report = (out / "report.md").read_text()
    assert "to ε = -0.1 (this package's target strain" in report
    assert "into P3'" in report and "dimers" not in report


def test_other_pair_and_chi(tmp_path):
    out = tmp_path / "p3"
    r = run_cli("make", "P8p-P3p", "--chi", "0.5", "--cells", "4x2", "--no-sim", "-o", out, "--json",
                env={"GRANULAR_DB": str(tmp_path / "db.sqlite")})
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["design"]["pair"] == "P8'->P3'" and s["design"]["theta_deg"] == pytest.approx(0.0, abs=1e-9)
    assert s["parts"] and (out / "fixture.dxf").exists() and (out / "decks" / "unit_cell_ccx.inp").exists()
    assert not (out / "simulation").exists()
