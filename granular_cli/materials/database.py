"""The embedded materials database: SQLite (stdlib), seeded from the shipped catalogue.

Location: the ``path`` given (the CLI's ``--db PATH``), else ``$GRANULAR_DB``, else
``<user data dir>/granular/materials.sqlite`` (platformdirs).  The file holds the
shipped entries (``shipped = 1``, refreshed whenever ``materials/`` changes) and the
user's additions.  Schema version in ``PRAGMA user_version``.

Safety: every write is one ``BEGIN IMMEDIATE`` transaction (writers queue on the
file lock, ``busy_timeout`` 30 s, so concurrent processes never lose an addition);
a file that is not SQLite, not ours, or of a newer schema raises ``DatabaseError``
before anything is written, and is never overwritten or deleted.
"""

from __future__ import annotations

import json
import os
import sqlite3
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from ..errors import DatabaseError, MaterialError
from ..files import ensure_dir
from ..paths import MATERIALS_DIR
from .catalogue import catalogue_fingerprint, material_to_dict
from .contacts import ContactPair
from .models import Material, parse_material
from .schema import SCHEMA_VERSION, TABLES, create_tables, now_utc, seed

__all__ = ["SCHEMA_VERSION", "ENV_VAR", "default_db_path", "open_db", "read_db", "MaterialsDB", "get_material"]

ENV_VAR = "GRANULAR_DB"
_BUSY_TIMEOUT_S = 30.0  # long enough for another process's burst of writes
_SQLITE_MAGIC = b"SQLite format 3\x00"


def default_db_path() -> Path:
    """``$GRANULAR_DB`` if set, else the platform's user data dir + ``granular/materials.sqlite``."""
    env = os.environ.get(ENV_VAR, "").strip()
    if env:
        return Path(env).expanduser()
    import platformdirs

    return Path(platformdirs.user_data_dir("granular", appauthor=False)) / "materials.sqlite"


def _check_header(path: Path) -> None:
    """Refuse a non-empty file that is not SQLite, before SQLite touches it."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(16)
    except OSError as exc:
        raise DatabaseError(f"cannot read materials database {str(path)!r}: {exc.strerror}") from None
    if head and head != _SQLITE_MAGIC:
        raise DatabaseError(
            f"{str(path)!r} is not a materials database (not an SQLite file); it was left untouched. "
            f"Move it away or choose another file with --db or ${ENV_VAR}"
        )


class MaterialsDB:
    """An open materials database; use ``open_db``.  Usable as a context manager."""

    def __init__(self, path: Path, conn: sqlite3.Connection):
        self.path = path
        self._conn = conn

    def close(self) -> None:
        self._conn.close()

    def __enter__(self) -> "MaterialsDB":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @contextmanager
    def _write(self) -> Iterator[sqlite3.Connection]:
        """One write transaction, taking the file lock up front (no deadlock on upgrade)."""
        try:
            self._conn.execute("BEGIN IMMEDIATE")
        except sqlite3.OperationalError as exc:
            raise DatabaseError(f"cannot write materials database {str(self.path)!r}: {exc}") from None
        try:
            yield self._conn
            self._conn.execute("COMMIT")
        except sqlite3.Error as exc:
            self._rollback()
            raise DatabaseError(f"cannot write materials database {str(self.path)!r}: {exc}") from None
        except BaseException:
            self._rollback()
            raise

    def _rollback(self) -> None:
        if self._conn.in_transaction:
            self._conn.execute("ROLLBACK")

    def _rows(self, sql: str, args=()) -> list[tuple]:
        try:
            return self._conn.execute(sql, args).fetchall()
        except sqlite3.Error as exc:
            raise DatabaseError(f"cannot read materials database {str(self.path)!r}: {exc}") from None

    def _material(self, key: str, data: str) -> Material:
        try:
            return parse_material(json.loads(data))
        except (MaterialError, ValueError) as exc:
            raise DatabaseError(f"materials database {str(self.path)!r}: entry {key!r} is unreadable ({exc})") from None

    # -- reading -------------------------------------------------------------------
    def list(self) -> list[Material]:
        """Every material (shipped and user), sorted by name, case-insensitively."""
        return [self._material(k, d) for k, d in self._rows("SELECT key, data FROM materials ORDER BY key")]

    def names(self) -> list[str]:
        """Every material name, sorted case-insensitively."""
        return [n for (n,) in self._rows("SELECT name FROM materials ORDER BY key")]

    def get(self, name: str) -> Material:
        """The material called ``name`` (case-insensitive); ``MaterialError`` listing valid names if unknown."""
        key = str(name).strip().casefold()
        rows = self._rows("SELECT key, data FROM materials WHERE key = ?", (key,))
        if not rows:
            raise MaterialError(self._unknown(name))
        return self._material(*rows[0])

    def is_shipped(self, name: str) -> bool:
        """True for an entry of the shipped catalogue (``MaterialError`` if unknown)."""
        rows = self._rows("SELECT shipped FROM materials WHERE key = ?", (str(name).strip().casefold(),))
        if not rows:
            raise MaterialError(self._unknown(name))
        return bool(rows[0][0])

    def contacts(self) -> list[ContactPair]:
        """The contact-pair (friction) table."""
        return [ContactPair(**json.loads(d)) for (d,) in self._rows("SELECT data FROM contacts ORDER BY rowid")]

    def _unknown(self, name: str) -> str:
        import difflib

        names = self.names()
        folded = {n.casefold(): n for n in names}
        want = str(name).strip().casefold()
        close = [n for k, n in folded.items() if want and k.startswith(want)]
        close = close or [folded[k] for k in difflib.get_close_matches(want, list(folded), n=1, cutoff=0.6)]
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        return f"unknown material {name!r}{hint}; valid: {', '.join(names) or 'none'}"

    # -- writing -------------------------------------------------------------------
    def add(self, material: Material, *, replace: bool = False) -> None:
        """Add a user material (one transaction).  A shipped name is refused; an existing
        user entry is refused unless ``replace``."""
        self.add_many([material], replace=replace)

    def add_many(self, materials: list[Material], *, replace: bool = False) -> list[str]:
        """Add several user materials in one transaction (all or none).

        An entry identical to the stored one is skipped.  Returns the names written.
        """
        written = []
        with self._write() as conn:
            for m in materials:
                key = m.name.casefold()
                row = conn.execute("SELECT name, data, shipped FROM materials WHERE key = ?", (key,)).fetchone()
                if row is not None:
                    if parse_material(json.loads(row[1])) == m:
                        continue
                    if row[2]:
                        raise MaterialError(f"{m.name!r} is the name of shipped material {row[0]!r}; choose another name")
                    if not replace:
                        raise MaterialError(f"material {row[0]!r} already exists; remove it first or pass --replace")
                conn.execute(
                    "INSERT OR REPLACE INTO materials (key, name, model, data, shipped, added) VALUES (?, ?, ?, ?, 0, ?)",
                    (key, m.name, m.model, json.dumps(material_to_dict(m)), now_utc()),
                )
                written.append(m.name)
        return written

    def remove(self, name: str) -> str:
        """Remove a user material and return its name; shipped materials are refused.  An entry
        this version can no longer read (stored under older, looser checks) can still be removed."""
        key = str(name).strip().casefold()
        with self._write() as conn:
            row = conn.execute("SELECT key, name, shipped FROM materials WHERE key = ?", (key,)).fetchone()
            if row is None:
                raise MaterialError(self._unknown(name))
            if row[2]:
                raise MaterialError(
                    f"{row[1]!r} is a shipped material (materials/ catalogue) and cannot be removed; "
                    "only materials added with 'granular materials add' can"
                )
            conn.execute("DELETE FROM materials WHERE key = ?", (key,))
        return row[1]

    # -- schema and seeding ----------------------------------------------------------
    def _prepare(self, catalogue_dir: Path) -> None:
        version = self._rows("PRAGMA user_version")[0][0]
        if version > SCHEMA_VERSION:
            raise DatabaseError(
                f"materials database {str(self.path)!r} has schema version {version}, newer than this granular "
                f"knows ({SCHEMA_VERSION}); upgrade granular or use another file with --db. It was left untouched"
            )
        tables = {t for (t,) in self._rows("SELECT name FROM sqlite_master WHERE type = 'table'")}
        if version == 0 and tables:
            raise DatabaseError(
                f"{str(self.path)!r} is an SQLite file but not a granular materials database "
                f"(tables: {', '.join(sorted(tables))}); it was left untouched. Use another file with --db"
            )
        if version == SCHEMA_VERSION and not TABLES <= tables:
            raise DatabaseError(f"materials database {str(self.path)!r} is damaged (missing tables); it was left untouched")
        fingerprint = catalogue_fingerprint(catalogue_dir)
        if version == SCHEMA_VERSION and self._meta("catalogue") == fingerprint:
            return
        with self._write() as conn:  # first use, or the shipped catalogue changed
            # re-check under the lock: another process may have created it meanwhile
            if conn.execute("PRAGMA user_version").fetchone()[0] == 0:
                create_tables(conn)
            seed(conn, catalogue_dir, fingerprint)

    def _meta(self, key: str) -> str | None:
        rows = self._rows("SELECT value FROM meta WHERE key = ?", (key,))
        return rows[0][0] if rows else None

def open_db(path: str | os.PathLike | None = None, *, catalogue_dir: Path = MATERIALS_DIR,
            create: bool = True) -> MaterialsDB:
    """Open (creating and seeding if needed) the materials database at ``path``.

    ``path`` None: ``$GRANULAR_DB``, else the user data dir (``default_db_path``).
    ``create=False`` (a command that only reads): a missing file raises ``DatabaseError``
    instead of being created, with its folder.
    Raises ``DatabaseError`` for a corrupt, foreign or newer file (left untouched).
    """
    path = Path(path).expanduser() if path is not None else default_db_path()
    if path.is_dir():
        raise DatabaseError(f"materials database {str(path)!r} is a directory; give a file name")
    if path.exists():
        _check_header(path)
        if not create and path.is_file() and path.stat().st_size == 0:
            raise DatabaseError(f"materials database {str(path)!r} is an empty file, not a database; it was left "
                                "untouched. Valid: an existing database file (a command that writes, e.g. "
                                "'granular materials add', makes one)")
    elif not create:
        raise DatabaseError(f"materials database {str(path)!r} does not exist; valid: an existing database file "
                            "(one is created only by a command that writes to it, e.g. 'granular materials add')")
    else:
        ensure_dir(path.parent)
    try:
        conn = sqlite3.connect(path, timeout=_BUSY_TIMEOUT_S, isolation_level=None)
        conn.execute(f"PRAGMA busy_timeout = {int(_BUSY_TIMEOUT_S * 1000)}")
    except sqlite3.Error as exc:
        raise DatabaseError(f"cannot open materials database {str(path)!r}: {exc}") from None
    db = MaterialsDB(path, conn)
    try:
        db._prepare(Path(catalogue_dir))
    except BaseException:
        conn.close()
        raise
    return db


def read_db(path: str | os.PathLike | None = None) -> MaterialsDB:
    """``open_db`` for a command that only reads: a database named by ``path`` must exist (only
    a command that writes to one creates it, e.g. ``materials add``); the default one (``path``
    None: ``$GRANULAR_DB`` or the user data dir) is created and seeded on first use."""
    return open_db(path, create=path is None)


def get_material(name: str, db: MaterialsDB | None = None) -> Material:
    """The material ``name`` from ``db``, or from the default database (``open_db()``) when None."""
    if db is not None:
        return db.get(name)
    with open_db() as opened:
        return opened.get(name)
