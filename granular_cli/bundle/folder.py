"""Output folders that are built in a staging folder and then put in place, never over the user's files.

``granular make`` and ``granular export stl`` write a whole folder with a ``manifest.json``.
With ``--force`` they replace an existing folder, but only one that holds nothing except
what an earlier run of the same command wrote: every file is listed in its
``manifest.json`` (with an unchanged SHA-256 where the manifest has one), or is that
manifest.  Anything else in the folder (the user's notes, ccx results, an edited file, an
empty sub-folder) makes the command refuse, naming the folder and the first such file,
before any work, and again at the moment of the swap.

The new folder is built in a hidden sibling staging folder; a run that fails removes it
and leaves the old folder as it was.
"""

from __future__ import annotations

import json
import os
import shutil
import stat
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Callable

from ..errors import OutputError
from ..files import new_file_mode

__all__ = [
    "staged",
    "MANIFEST", "make_manifest_files", "stl_manifest_files", "first_foreign", "check_target",
    "new_staging", "put_in_place", "merge_into", "remove_staging",
]

MANIFEST = "manifest.json"

#: reader of a manifest document: {relative path: sha256 or None}, or None when not ours
ManifestReader = Callable[[dict], "dict[str, str | None] | None"]


def make_manifest_files(doc: dict) -> dict[str, str | None] | None:
    """Files of a ``granular make`` manifest ({"files": [{file, what, sha256, bytes}, ...]})."""
    files = doc.get("files") if isinstance(doc, dict) else None
    if not isinstance(files, list) or not files:
        return None
    out = {}
    for f in files:
        if not (isinstance(f, dict) and isinstance(f.get("file"), str) and isinstance(f.get("sha256"), str)):
            return None
        out[f["file"]] = f["sha256"]
    return out


def stl_manifest_files(doc: dict) -> dict[str, str | None] | None:
    """Files of a ``granular export stl`` manifest ({"files": [names], "shapes": ..., "plates": ...,
    "sha256": {name: hex}}; manifests written before the checksums were added list names only)."""
    if not isinstance(doc, dict) or "shapes" not in doc or "plates" not in doc:
        return None
    files = doc.get("files")
    if not isinstance(files, list) or not all(isinstance(f, str) for f in files):
        return None
    sums = doc.get("sha256") if isinstance(doc.get("sha256"), dict) else {}
    return {f: sums.get(f) if isinstance(sums.get(f), str) else None for f in files}


def _sha256(path: Path) -> str:
    from .manifest import sha256

    return sha256(path)


def _listed(folder: Path, reader: ManifestReader) -> dict[str, str | None]:
    p = folder / MANIFEST
    try:
        if p.is_symlink() or not p.is_file():
            return {}
        doc = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError, UnicodeDecodeError):
        return {}
    return reader(doc) or {}


def first_foreign(folder: Path, reader: ManifestReader) -> tuple[str, str] | None:
    """(relative path, why) of the first entry of ``folder`` its manifest does not account for, or None.

    Sorted walk (a folder's files before its sub-folders), symlinks never followed: a symlink,
    a special file, a folder holding no listed file, a file not listed, or a listed file whose
    SHA-256 differs from the manifest's are all foreign.  ``why`` completes "holds 'x', ..."
    (``{w}`` stands for the writer's name)."""
    folder = Path(folder)
    listed = _listed(folder, reader)
    parents = {q for rel in listed for q in _ancestors(rel)}
    for dirpath, dirnames, filenames in os.walk(folder, followlinks=False):
        dirnames.sort()
        here = Path(dirpath)
        rel_dir = here.relative_to(folder).as_posix()
        for name in sorted(filenames):
            rel = name if rel_dir == "." else f"{rel_dir}/{name}"
            p = here / name
            if not stat.S_ISREG(os.lstat(p).st_mode):
                return rel, "a link or special file {w} did not write"
            if rel == MANIFEST and listed:
                continue
            if rel == MANIFEST:
                return rel, "which is not a manifest {w} wrote"
            if rel not in listed:
                return rel, "which {w} did not write (not in the folder's manifest.json)"
            want = listed[rel]
            if want is not None and _sha256(p) != want:
                return rel, "changed since {w} wrote it (SHA-256 differs from manifest.json)"
        for d in dirnames:
            rel = d if rel_dir == "." else f"{rel_dir}/{d}"
            if (here / d).is_symlink():
                return rel, "a link {w} did not write"
            if rel not in parents:
                return rel + "/", "a folder {w} did not write"
    return None


def _refusal(shown: str, foreign: tuple[str, str], writer: str) -> str:
    rel, why = foreign
    return (f"output folder {shown!r} holds {rel!r}, {why.format(w=writer)}; --force replaces only a folder "
            f"holding nothing but an earlier {writer}'s output: move {rel!r} away or give another folder")


def _ancestors(rel: str):
    parts = rel.split("/")[:-1]
    for i in range(1, len(parts) + 1):
        yield "/".join(parts[:i])


def _inside_cwd(target: Path) -> bool:
    try:
        cwd = Path.cwd().resolve()
    except OSError:
        return False
    real = target.resolve()
    return real == cwd or real in cwd.parents


def check_target(out: Path, *, force: bool, reader: ManifestReader, writer: str,
                 allow_merge: bool = False) -> Path:
    """Refuse (``OutputError``, one line) before any work unless ``out`` may be written; returns it absolute.

    Without ``force`` the folder must be missing or empty (or, with ``allow_merge``, may hold
    other files: the caller then writes beside them and checks its own file names).  With
    ``force`` a non-empty folder must hold nothing but an earlier ``writer`` run's files.  A
    folder that is, or holds, the current directory is refused whenever it would be replaced.
    A symbolic link to a folder stands for that folder."""
    target = Path(os.path.abspath(out))
    shown = str(out)
    if target.exists() and not target.is_dir():
        raise OutputError(f"output {shown!r} exists and is not a folder")
    if target.is_symlink():
        if not target.exists():
            raise OutputError(f"output {shown!r} is a broken symbolic link")
        target = target.resolve()
    merge = allow_merge and not force and target.exists()
    if not merge and _inside_cwd(target):
        raise OutputError(f"output folder {shown!r} is the current folder or holds it; give a separate "
                          "folder, e.g. -o granular-out")
    if target.exists() and any(target.iterdir()):
        foreign = first_foreign(target, reader)
        if foreign is not None and (force or not allow_merge):
            raise OutputError(_refusal(shown, foreign, writer))
        if foreign is None and not force:
            raise OutputError(f"output folder {shown!r} holds an earlier {writer}'s files; pass --force to replace it")
    probe = target.parent
    while not probe.exists():
        probe = probe.parent
    if not os.access(probe, os.W_OK):
        raise OutputError(f"cannot write into {str(probe)!r}: permission denied")
    return target


def new_staging(target: Path, *, inside: bool = False) -> Path:
    """A hidden, empty staging folder beside ``target`` (or inside it, with ``inside``)."""
    where = target if inside else target.parent
    try:
        where.mkdir(parents=True, exist_ok=True)
        return Path(tempfile.mkdtemp(prefix=f".{target.name}.staging.", dir=where))
    except OSError as exc:
        raise OutputError(f"cannot write into {str(where)!r}: {exc.strerror or exc}") from None


def remove_staging(staging: Path) -> None:
    shutil.rmtree(staging, ignore_errors=True)


@contextmanager
def staged(target: Path, *, inside: bool = False, what: str = "write into", shown: str | None = None):
    """A staging folder (``new_staging``) for the body of a ``with``; removed afterwards whatever
    happens, and any OSError in the body other than an ``OutputError`` becomes one:
    "cannot {what} '{shown or target}': reason"."""
    staging = new_staging(target, inside=inside)
    try:
        yield staging
    except OSError as exc:
        if isinstance(exc, OutputError):
            raise
        raise OutputError(f"cannot {what} {(shown or str(target))!r}: {exc.strerror or exc}") from None
    finally:
        if staging.exists():
            remove_staging(staging)


def _umask_modes(root: Path) -> None:
    """mkdtemp makes the staging folder 0700; give it the mode a plain mkdir would."""
    os.chmod(root, new_file_mode(0o777))


def put_in_place(staging: Path, target: Path, *, force: bool, reader: ManifestReader, writer: str,
                 shown: str | None = None) -> None:
    """Move the finished ``staging`` folder to ``target``.

    A missing or empty target is replaced by one rename.  An existing one (``force``,
    checked by ``check_target``) is first renamed aside, checked again there (nothing can
    be added to it any more), and removed only if it still holds nothing foreign; otherwise
    it is put back and the run refused.  On any failure the old folder stays as it was."""
    shown = shown or str(target)
    _umask_modes(staging)
    if not target.exists() or not any(target.iterdir()):
        try:
            os.rename(staging, target)      # replaces an empty folder; fails if one was filled meanwhile
            return
        except OSError as exc:
            if not target.exists() or not any(target.iterdir()):
                raise OutputError(f"cannot create folder {shown!r}: {exc.strerror or exc}") from None
        if not force:
            raise OutputError(f"output folder {shown!r} was filled while {writer} ran; nothing was replaced")
    try:
        trash = Path(tempfile.mkdtemp(prefix=f".{target.name}.old.", dir=target.parent))
    except OSError as exc:
        raise OutputError(f"cannot replace folder {shown!r}: {exc.strerror or exc}") from None
    old = trash / target.name
    try:
        os.rename(target, old)
    except OSError as exc:
        os.rmdir(trash)
        raise OutputError(f"cannot replace folder {shown!r}: {exc.strerror or exc}") from None
    foreign = first_foreign(old, reader)
    if foreign is not None:
        os.rename(old, target)
        os.rmdir(trash)
        raise OutputError(_refusal(shown, foreign, writer)
                          + " (it appeared while the command ran; nothing was replaced)")
    try:
        os.rename(staging, target)
    except OSError as exc:
        os.rename(old, target)
        os.rmdir(trash)
        raise OutputError(f"cannot replace folder {shown!r}: {exc.strerror or exc}") from None
    shutil.rmtree(trash, ignore_errors=True)


def merge_into(staging: Path, target: Path, *, force: bool = False) -> list[Path]:
    """Move every file of ``staging`` into the existing folder ``target`` (same file system).

    Without ``force`` a file is never put over one that exists (hard link, then unlink: an
    existing name fails); should a move fail, the files moved so far are taken back out."""
    moved: list[Path] = []
    files = sorted(p for p in staging.rglob("*") if p.is_file())
    try:
        for src in files:
            dst = target / src.relative_to(staging)
            dst.parent.mkdir(parents=True, exist_ok=True)
            if not force:
                try:
                    os.link(src, dst)       # fails if the name exists: never over a file
                    os.unlink(src)
                    moved.append(dst)
                    continue
                except FileExistsError:
                    raise OutputError(f"output {str(dst)!r} exists; pass --force to overwrite it") from None
                except OSError:             # no hard links on this file system
                    if dst.exists() or dst.is_symlink():
                        raise OutputError(f"output {str(dst)!r} exists; pass --force to overwrite it") from None
            os.replace(src, dst)
            moved.append(dst)
    except BaseException:
        if not force:
            for dst in moved:
                dst.unlink(missing_ok=True)
        raise
    return moved
