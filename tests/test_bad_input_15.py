"""Bad input, fifth round: work without bound refused before any work starts — a sweep's unit
cell too large for any case to run, and ``granular make``'s mesh size refused as soon as the
specimen exists, not after the print sets and the fixture drawing have been built for nothing.
"""

from __future__ import annotations

import pytest

from granular_cli.errors import InputError
from tests.conftest import run_cli


def test_sweep_refuses_a_unit_cell_too_large_before_any_case(tmp_path):
    out = tmp_path / "sweep.csv"
    r = run_cli("sweep", "P8p-P7p", "--chi", "0.4", "--cells", "1000x1000", "--workers", "0", "-o", out,
                env={"GRANULAR_DB": str(tmp_path / "db.sqlite")})
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "--cells = 1000x1000" in lines[0] and "limit of 100,000" in lines[0], r.stderr
    assert "Traceback" not in r.stderr
    assert not out.exists()


def test_sweep_cases_take_the_largest_valid_cell():
    """The limit is M1·M2 ≤ MAX_PARTICLES // (discs per primitive cell): the largest cell it names
    is accepted, one more disc is not."""
    from granular_cli.fabrication.layout import MAX_PARTICLES
    from granular_cli.sweep import make_cases

    per_cell = 3                                       # P8': one L and two S discs per primitive cell
    largest = MAX_PARTICLES // per_cell
    assert len(make_cases("P8p-P7p", [0.4], strain=-0.3, engine="geometry", cells=(largest, 1))) == 1
    with pytest.raises(InputError, match=f"M1·M2 ≤ {largest:,}"):
        make_cases("P8p-P7p", [0.4], strain=-0.3, engine="geometry", cells=(largest + 1, 1))


def test_make_refuses_a_too_fine_mesh_before_the_print_sets(tmp_path):
    """The decks' checks run in the specimen stage: the stages after it never start."""
    from granular_cli.bundle import MakeOptions, build_package

    started = []
    with pytest.raises(InputError, match="limit of 500,000"):
        build_package(MakeOptions(mesh_mm=0.001, simulate=False, db=str(tmp_path / "db.sqlite")),
                      tmp_path / "out", on_stage=lambda name, label: started.append(name))
    assert started == ["design", "plots", "specimen"]
    assert not (tmp_path / "out").exists()
