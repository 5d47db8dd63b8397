"""Every command's --help reads well: a summary and an example."""

import pytest
from typer.testing import CliRunner

from granular_cli.cli.app import app

COMMANDS = ["make", "groups", "packings", "pairs", "theta", "window", "design", "specimen", "deck", "verify",
            "sweep", "scene", "simulate", "export stl", "export dxf", "export preview", "materials list",
            "materials show", "materials add", "materials remove", "materials export", "bench accuracy"]


@pytest.mark.parametrize("command", COMMANDS)
def test_help_has_an_example(command):
    r = CliRunner().invoke(app, [*command.split(), "--help"])
    assert r.exit_code == 0, r.output
    assert "Example" in r.output and "Usage" in r.output


def test_bench_help_names_the_fixture_levels_the_simulator_runs():
    """``bench accuracy --help`` writes the default levels from a constant (formatting them from
    ``sim.accuracy`` imported the simulator into every command's start-up): it must be those levels."""
    from granular_cli.cli.bench import FIXTURE_LEVELS_TEXT
    from granular_cli.sim.accuracy import FIXTURE_LEVELS, fixture_level_text

    assert FIXTURE_LEVELS_TEXT == ",".join(fixture_level_text(lv) for lv in FIXTURE_LEVELS)


def test_help_does_not_import_the_simulator():
    """``granular --help`` answers without numba, scipy or the simulator (start-up time)."""
    import subprocess
    import sys

    code = ("import sys; import granular_cli.cli.app; "
            "print(','.join(m for m in ('numba', 'scipy', 'granular_cli.sim') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout.strip()
    assert out == ""
