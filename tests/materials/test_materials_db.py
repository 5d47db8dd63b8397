"""The SQLite materials database: seeding, writes, safety with bad files, concurrency."""

import os
import sqlite3
import subprocess
import sys
import textwrap
import time

import pytest

from granular_cli.errors import DatabaseError, MaterialError
from granular_cli.materials import (
    SCHEMA_VERSION,
    LinearElastic,
    NeoHookean,
    default_db_path,
    get_material,
    load_catalogue,
    open_db,
    shipped_materials,
    to_toml,
)
from granular_cli.materials.catalogue import materials_from_document, parse_toml


def soft(name, c10=0.2):
    return NeoHookean(name=name, C10_MPa=c10, D1_per_MPa=0.1, source="test")


def snapshot(path):
    return path.read_bytes(), path.stat().st_mtime_ns


def test_new_db_is_seeded_with_the_catalogue(db):
    assert db.names() == ["DM60", "VeroWhite"]
    assert db.get("dm60") == get_material("DM60", db) == [m for m in shipped_materials() if m.name == "DM60"][0]
    assert {c.kind: c.mu for c in db.contacts()} == {"particle-particle": 0.1, "particle-fixture": 0.1}
    assert sqlite3.connect(db.path).execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION


def test_unknown_name_lists_valid_names(db):
    with pytest.raises(MaterialError, match=r"unknown material 'DM6' \(did you mean 'DM60'\?\); valid: DM60, VeroWhite"):
        db.get("DM6")


def test_add_list_remove_persist(db, tmp_path):
    db.add(soft("Rubber A"))
    assert db.get("RUBBER a").C10_MPa == 0.2 and not db.is_shipped("rubber a")
    with open_db(db.path) as again:  # persisted, seen by a second connection
        assert again.names() == ["DM60", "Rubber A", "VeroWhite"]
    assert db.remove("rubber A") == "Rubber A"
    assert db.names() == ["DM60", "VeroWhite"]
    with pytest.raises(MaterialError, match="unknown material 'Rubber A'"):
        db.remove("Rubber A")


def test_remove_shipped_is_refused(db):
    with pytest.raises(MaterialError, match="'DM60' is a shipped material .* cannot be removed"):
        db.remove("dm60")
    assert "DM60" in db.names()


def test_add_refuses_shipped_name_and_duplicates(db):
    with pytest.raises(MaterialError, match="'verowhite' is the name of shipped material 'VeroWhite'"):
        db.add(LinearElastic(name="verowhite", E_MPa=1.0, nu=0.3))
    db.add(soft("A"))
    db.add(soft("A"))  # identical: a no-op
    with pytest.raises(MaterialError, match="material 'A' already exists; remove it first or pass --replace"):
        db.add(soft("a", c10=0.5))
    db.add(soft("a", c10=0.5), replace=True)
    assert db.get("A").C10_MPa == 0.5


def test_add_many_is_all_or_none(db):
    db.add(soft("Taken"))
    with pytest.raises(MaterialError):
        db.add_many([soft("New1"), soft("Taken", c10=9.0), soft("New2")])
    assert db.names() == ["DM60", "Taken", "VeroWhite"]


@pytest.mark.parametrize(
    "content",
    [b"this is my thesis, not a database\n" * 100, b"SQLite format 3\x00" + bytes(range(256)) * 20],
    ids=["not-sqlite", "sqlite-header-garbage-pages"],
)
def test_corrupt_file_gives_clear_error_and_is_untouched(tmp_path, content):
    path = tmp_path / "m.sqlite"
    path.write_bytes(content)
    before = snapshot(path)
    with pytest.raises(DatabaseError) as info:
        open_db(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)
    assert snapshot(path) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.sqlite"]  # no journal or backup left behind


def test_newer_schema_refused_untouched(tmp_path):
    path = tmp_path / "m.sqlite"
    open_db(path).close()
    with sqlite3.connect(path) as conn:
        conn.execute("PRAGMA user_version = 99")
    conn.close()
    before = snapshot(path)
    with pytest.raises(DatabaseError, match=f"schema version 99, newer than this granular knows \\({SCHEMA_VERSION}\\)"):
        open_db(path)
    assert snapshot(path) == before


def test_foreign_sqlite_refused_untouched(tmp_path):
    path = tmp_path / "other.sqlite"
    conn = sqlite3.connect(path)
    conn.execute("CREATE TABLE photos (id INTEGER)")
    conn.commit()
    conn.close()
    before = snapshot(path)
    with pytest.raises(DatabaseError, match="not a granular materials database .*tables: photos"):
        open_db(path)
    assert snapshot(path) == before


def test_db_path_resolution(tmp_path, monkeypatch):
    monkeypatch.setenv("GRANULAR_DB", str(tmp_path / "env.sqlite"))
    assert default_db_path() == tmp_path / "env.sqlite"
    assert get_material("VeroWhite").E_MPa == 2000.0  # default db from the env var
    assert (tmp_path / "env.sqlite").exists()
    monkeypatch.delenv("GRANULAR_DB")
    fallback = default_db_path()  # not opened: the user's real data dir is never touched here
    assert fallback.name == "materials.sqlite" and "granular" in fallback.parts


def write_catalogue(folder, entries):
    folder.mkdir(exist_ok=True)
    for p in folder.glob("*.toml"):
        p.unlink()
    for name, text in entries.items():
        (folder / f"{name}.toml").write_text(text)


def test_reseed_when_catalogue_changes(tmp_path, caplog):
    cat = tmp_path / "cat"
    write_catalogue(cat, {"a": 'name = "A"\nmodel = "neo-hookean"\nC10_MPa = 1.0\nD1_per_MPa = 1.0\nsource = "s"\n',
                          "gone": 'name = "Gone"\nmodel = "neo-hookean"\nC10_MPa = 1.0\nD1_per_MPa = 1.0\n'})
    path = tmp_path / "m.sqlite"
    with open_db(path, catalogue_dir=cat) as db:
        assert db.names() == ["A", "Gone"] and not db.get("Gone").sourced
        db.add(soft("B"))
        db.add(soft("Mine"))
    write_catalogue(cat, {"a": 'name = "A"\nmodel = "neo-hookean"\nC10_MPa = 2.0\nD1_per_MPa = 1.0\nsource = "s"\n',
                          "b": 'name = "b"\nmodel = "neo-hookean"\nC10_MPa = 3.0\nD1_per_MPa = 1.0\nsource = "s"\n'})
    with open_db(path, catalogue_dir=cat) as db:
        assert db.get("A").C10_MPa == 2.0  # shipped entry updated
        assert "Gone" not in db.names()  # dropped from the catalogue
        assert db.get("b").C10_MPa == 3.0 and db.is_shipped("b")
        assert db.get("B (user)").C10_MPa == 0.2  # the user's entry kept under a new name
        assert db.get("Mine").C10_MPa == 0.2
    assert "renamed" in caplog.text


def test_toml_round_trip(db):
    db.add(soft("Round"))
    text = to_toml(db.list(), db.contacts())
    assert materials_from_document(parse_toml(text, "x"), "x") == db.list()


def test_shipped_catalogue_entries_all_cite_a_source():
    materials, contacts = load_catalogue()
    assert {m.name for m in materials} >= {"DM60", "VeroWhite"}
    assert all(m.sourced for m in materials) and all(c.source for c in contacts)


WORKER = textwrap.dedent(
    """
    import sys, time
    from pathlib import Path
    from granular_cli.materials import NeoHookean, open_db
    path, prefix, go = sys.argv[1], sys.argv[2], Path(sys.argv[3])
    while not go.exists():
        time.sleep(0.001)
    for i in range(100):
        with open_db(path) as db:   # open (and maybe create) every time: races on seeding too
            db.add(NeoHookean(name=f"{prefix}-{i:03d}", C10_MPa=0.1 + i / 1000, D1_per_MPa=0.1, source="test"))
    """
)


@pytest.mark.slow
def test_two_processes_adding_100_each_end_with_200(tmp_path):
    path = tmp_path / "shared.sqlite"  # does not exist yet: both processes race to create it
    go = tmp_path / "go"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    procs = [
        subprocess.Popen([sys.executable, "-c", WORKER, str(path), prefix, str(go)], env=env, stderr=subprocess.PIPE)
        for prefix in ("alpha", "beta")
    ]
    time.sleep(1.0)  # let both import and wait at the line
    go.touch()
    for p in procs:
        _, err = p.communicate(timeout=300)
        assert p.returncode == 0, err.decode()
    with open_db(path) as db:
        names = db.names()
    user = [n for n in names if n.startswith(("alpha-", "beta-"))]
    assert len(user) == 200 and len(set(user)) == 200
    assert len(names) == 200 + len(shipped_materials())


def test_an_entry_stored_under_looser_checks_reads_as_one_error_and_can_be_removed(db):
    """An entry an older version stored that today's checks refuse (here K0 = 2e-300 MPa) is never
    rewritten: reading it is one DatabaseError naming it, and it can still be removed."""
    import json

    from granular_cli.errors import DatabaseError

    bad = {"name": "Old", "model": "neo-hookean", "C10_MPa": 0.2, "D1_per_MPa": 1e300}
    with db._write() as conn:
        conn.execute("INSERT INTO materials (key, name, model, data, shipped, added) VALUES (?, ?, ?, ?, 0, ?)",
                     ("old", "Old", "neo-hookean", json.dumps(bad), "2026-01-01T00:00:00Z"))
    with pytest.raises(DatabaseError, match="entry 'old' is unreadable"):
        db.get("Old")
    assert db.remove("old") == "Old" and "Old" not in db.names()
