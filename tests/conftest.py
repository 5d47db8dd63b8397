import json
import os
import subprocess
import sys

import pytest


def run_cli(*args, env=None, cwd=None, input=None):
    """Run the real ``granular`` console script; returns CompletedProcess (text)."""
    e = dict(os.environ)
    if env:
        e.update(env)
    return subprocess.run([sys.executable, "-m", "granular_cli.cli.app", *map(str, args)],
                          capture_output=True, text=True, env=e, cwd=cwd, input=input, timeout=600)


@pytest.fixture(autouse=True)
def _private_materials_db(tmp_path, monkeypatch):
    """No test opens the user's real materials database: GRANULAR_DB points into tmp_path
    (inherited by the subprocesses and Dask workers the tests start)."""
    monkeypatch.setenv("GRANULAR_DB", str(tmp_path / "test-materials.sqlite"))


@pytest.fixture
def cli(tmp_path, monkeypatch):
    """``cli(*args)`` runs granular with a private materials database."""
    db = tmp_path / "materials.sqlite"

    def _run(*args, **kw):
        env = {"GRANULAR_DB": str(db), **kw.pop("env", {})}
        return run_cli(*args, env=env, **kw)

    return _run


def one_line_error(r, *needles: str) -> str:
    """Assert the project's bad-input answer: exit 2, no traceback, exactly one stderr line, starting
    ``error:`` and naming every needle; returns that line."""
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    assert "Traceback" not in r.stderr and "Traceback" not in r.stdout, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:"), r.stderr
    for n in needles:
        assert n in lines[0], (n, lines[0])
    return lines[0]


def made_documents(folder, *commands):
    """Run each granular command (a tuple of arguments) in ``folder`` with a materials database
    of its own, asserting that each succeeds; returns ``folder`` (the bad-input tests' documents)."""
    env = {"GRANULAR_DB": str(folder / "db.sqlite")}
    for args in commands:
        r = run_cli(*args, cwd=folder, env=env)
        assert r.returncode == 0, (args, r.stderr)
    return folder


def edited_document(src, out, change):
    """The JSON document ``src`` with ``change(doc)`` applied, written to ``out`` (a hand edit)."""
    doc = json.loads(src.read_text())
    change(doc)
    out.write_text(json.dumps(doc))
    return out
