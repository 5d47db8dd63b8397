"""The one place that writes files: atomically, never over a file without ``force``.

A write goes to a temporary file in the target folder and is renamed into place,
so an interrupted run leaves either the old file or the new one, never half of one.
"""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

from .errors import OutputError

__all__ = ["write_bytes", "write_text", "check_writable", "ensure_dir", "new_file_mode"]


def check_writable(path: Path, *, force: bool = False) -> Path:
    """Raise ``OutputError`` unless ``path`` may be (over)written.

    Checked before any work so a refused run writes nothing.
    """
    path = Path(path)
    try:
        return _check_writable(path, force)
    except OSError as exc:          # e.g. a name too long for the file system
        if isinstance(exc, OutputError):
            raise
        raise OutputError(f"cannot write {str(path)!r}: {_reason(exc)}") from None


def _check_writable(path: Path, force: bool) -> Path:
    if path.exists() and path.is_dir():
        raise OutputError(f"output {str(path)!r} is a directory; give a file name")
    if path.exists() and not force:
        raise OutputError(f"output {str(path)!r} exists; pass --force to overwrite it")
    parent = path.parent if str(path.parent) else Path(".")
    if parent.exists() and not parent.is_dir():
        raise OutputError(f"cannot write {str(path)!r}: {str(parent)!r} is not a directory")
    probe = parent
    while not probe.exists():
        probe = probe.parent
    if not os.access(probe, os.W_OK):
        raise OutputError(f"cannot write {str(path)!r}: folder {str(probe)!r} is not writable")
    _probe_folder(path, probe)
    return path


def _reason(exc: OSError) -> str:
    """The operating system's words for ``exc`` (no errno, no file name: the message names the path)."""
    return exc.strerror or exc.__class__.__name__


def _probe_folder(path: Path, folder: Path) -> None:
    """Create and remove a temporary file in ``folder``: ``os.access`` says yes to folders that
    refuse new files (``/proc``, ``/sys``, read-only mounts, root's view of them)."""
    try:
        fd, tmp = tempfile.mkstemp(prefix=".granular-probe.", dir=folder)
    except OSError as exc:
        raise OutputError(f"cannot write {str(path)!r}: folder {str(folder)!r} takes no new files "
                          f"({_reason(exc)}); give a path in a writable folder") from None
    os.close(fd)
    try:
        os.unlink(tmp)
    except OSError:
        pass


def ensure_dir(path: Path) -> Path:
    """Create folder ``path`` (and parents), with a clear error when impossible."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create folder {str(path)!r}: {exc.strerror}") from None
    return path


def new_file_mode(base: int = 0o666) -> int:
    """The mode ``open()`` or ``mkdir`` would give a new file (``base`` 0o666) or folder (0o777):
    ``base`` less the process's umask.  (mkstemp and mkdtemp make theirs 0600 and 0700.)"""
    return base & ~_umask()


def _umask() -> int:
    """The process's umask, read where the kernel shows it (Linux: /proc/self/status) so that no
    other thread ever runs under a cleared one; elsewhere set and restored at once."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _mode_for(path: Path) -> int:
    """A replaced file keeps its permission bits; a new one gets the usual ``new_file_mode()``."""
    try:
        return stat.S_IMODE(os.stat(path).st_mode)
    except OSError:
        return new_file_mode()


def write_bytes(path: Path, data: bytes, *, force: bool = False) -> Path:
    """Write ``data`` to ``path`` atomically (temp file + rename), with the mode a plain write
    would leave: that of the file it replaces, else 0o666 less the umask."""
    path = check_writable(Path(path), force=force)
    ensure_dir(path.parent if str(path.parent) else Path("."))
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name[:64]}.", suffix=".tmp", dir=path.parent or ".")
    except OSError as exc:
        raise OutputError(f"cannot write {str(path)!r}: {_reason(exc)}") from None
    try:
        with os.fdopen(fd, "wb") as fh:
            os.fchmod(fh.fileno(), _mode_for(path))
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(exc, OSError) and not isinstance(exc, OutputError):
            raise OutputError(f"cannot write {str(path)!r}: {_reason(exc)}") from None
        raise
    return path


def write_text(path: Path, text: str, *, force: bool = False) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return write_bytes(path, text.encode("utf-8"), force=force)
