"""The ten most likely mistakes with ``granular make``: one clear line, exit 2, nothing written."""

import pytest

from tests.conftest import run_cli

MISTAKES = [
    (("P9p-P7p",), "P9'"),                                   # a pattern with no constructed family
    (("P8p-P4p",), "crosses groups"),                        # a pair across groups
    (("--chi", "0.1"), "outside"),                           # χ below the family's range
    (("--chi", "nan"), "nan"),                               # not a number
    (("--cells", "5by3"), "5by3"),                           # malformed cell counts
    (("--cells", "0x3"), "at least 1"),                      # a fixture smaller than one cell
    (("--width", "84.7"), "--height"),                       # width without height
    (("--width", "80", "--height", "70"), "snug"),           # a size the lattice does not fit
    (("--soft", "Rubber"), "Rubber"),                        # a material not in the database
    (("--radius", "-6"), "-6"),                              # a negative size
    (("--strain", "0.2"), "compressive"),                    # tension instead of compression
    (("--mesh", "-1"), "--mesh = -1"),                       # a negative mesh size
    (("--mesh", "0.001"), "0.1 or more"),                    # finer than gmsh quads the discs
    (("--mesh", "0.1"), "limit of 500,000"),                 # a mesh no deck could hold
]


@pytest.mark.parametrize("args,needle", MISTAKES, ids=[m[1] for m in MISTAKES])
def test_mistake_is_one_clear_line(tmp_path, args, needle):
    out = tmp_path / "out"
    r = run_cli("make", *args, "--no-sim", "-o", out, env={"GRANULAR_DB": str(tmp_path / "db.sqlite")})
    lines = r.stderr.strip().splitlines()         # piped: no progress display, the error alone
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert len(lines) == 1 and lines[0].startswith("error:") and needle.lower() in lines[0].lower(), r.stderr
    assert "Traceback" not in r.stderr
    assert not out.exists() and not [p for p in tmp_path.iterdir() if p.name.startswith(".out")]


def test_output_is_a_file(tmp_path):
    f = tmp_path / "out"
    f.write_text("my notes")
    r = run_cli("make", "--no-sim", "-o", f, env={"GRANULAR_DB": str(tmp_path / "db.sqlite")})
    assert r.returncode == 2 and "not a folder" in r.stderr
    assert f.read_text() == "my notes"


def test_unwritable_parent(tmp_path):
    r = run_cli("make", "--no-sim", "-o", "/proc/granular-out", env={"GRANULAR_DB": str(tmp_path / "db.sqlite")})
    assert r.returncode == 2 and "/proc" in r.stderr and "Traceback" not in r.stderr
