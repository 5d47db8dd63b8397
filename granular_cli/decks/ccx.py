"""Running CalculiX (``ccx``) on a deck: timeout, hang and failure detection, progress.

Facts from the CalculiX reference sheet: run as ``OMP_NUM_THREADS=2 ccx -i JOB``; a run that
ends without "Job finished" failed; a surface-to-surface contact can hang at 100 % CPU with
no output, so a run whose ``JOB.sta`` has not grown for ``stall_s`` seconds is killed.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from .. import BLAS_THREAD_VARS
from ..errors import InputError, OutputError, SolverError

__all__ = ["CcxRun", "find_ccx", "run_ccx", "check_deck_path", "earlier_results", "RESULT_SUFFIXES", "DEFAULT_TIMEOUT_S",
           "DEFAULT_STALL_S"]

#: the files a ccx run writes beside ``JOB.inp`` (``JOB.log`` is its screen output)
RESULT_SUFFIXES = (".dat", ".frd", ".log", ".sta", ".cvg", ".12d")

DEFAULT_TIMEOUT_S = 1800.0
#: the hang: no new increment in this long (a healthy increment of a 2×2 cell takes < 60 s)
DEFAULT_STALL_S = 300.0


@dataclass(frozen=True)
class CcxRun:
    """Outcome of one ccx run: ``converged`` (finished to the last step's end),
    ``status`` ("finished", "diverged", "error", "timeout", "hang"), a one-line ``message``,
    ``wall_s`` seconds, ``last_time`` the total step time reached, and the job's paths."""

    converged: bool
    status: str
    message: str
    wall_s: float
    last_time: float
    job: Path

    @property
    def dat(self) -> Path:
        return self.job.with_suffix(".dat")

    @property
    def frd(self) -> Path:
        return self.job.with_suffix(".frd")

    @property
    def log(self) -> Path:
        return self.job.with_suffix(".log")


def find_ccx() -> str | None:
    """Path of the ``ccx`` executable, or None (``GRANULAR_CCX`` overrides)."""
    exe = os.environ.get("GRANULAR_CCX") or shutil.which("ccx")
    return exe


def _last_sta_time(sta: Path) -> float:
    try:
        lines = sta.read_text(errors="replace").splitlines()
    except FileNotFoundError:
        return 0.0
    for line in reversed(lines):
        f = line.split()
        if len(f) >= 6 and f[0].isdigit():
            try:
                return float(f[4])
            except ValueError:
                pass
    return 0.0


def check_deck_path(deck: Path) -> Path:
    """Refuse (``InputError``, one line) a deck that is not an existing ``.inp`` file."""
    deck = Path(deck)
    if deck.suffix.lower() != ".inp":
        raise InputError(f"deck {str(deck)!r} must be an .inp file")
    if not deck.exists():
        raise InputError(f"deck {str(deck)!r} does not exist")
    if deck.is_dir():
        raise InputError(f"deck {str(deck)!r} is a folder; give a CalculiX .inp file "
                         "(from 'granular deck abaqus ... --dialect calculix')")
    if not deck.is_file():
        raise InputError(f"deck {str(deck)!r} is not a regular file; give a CalculiX .inp file")
    return deck


def earlier_results(deck: Path, *, force: bool) -> list[Path]:
    """The result files (``RESULT_SUFFIXES``) of an earlier run beside ``deck``, which only
    ``force`` may replace (else ``OutputError``); a folder where one would go is refused even with
    it — --force replaces result files, never a folder the user keeps."""
    existing = [deck.with_suffix(ext) for ext in RESULT_SUFFIXES if deck.with_suffix(ext).exists()]
    folder = next((p for p in existing if p.is_dir()), None)
    if folder is not None:
        raise OutputError(f"{str(folder)!r} is a folder where ccx writes its {folder.suffix} results; "
                          "valid: move it, or run the deck from another folder")
    if existing and not force:
        raise OutputError(f"{str(existing[0])!r} exists (results of an earlier run of {deck.name}); "
                          "pass --force to replace them")
    return existing


def run_ccx(deck: Path, *, threads: int = 2, timeout_s: float = DEFAULT_TIMEOUT_S,
            stall_s: float = DEFAULT_STALL_S, total_time: float = 1.0,
            progress: Callable[[float], None] | None = None, force: bool = False) -> CcxRun:
    """Run ``ccx`` on ``deck`` (``JOB.inp``) in its folder; results land beside it.

    Result files of an earlier run there (``RESULT_SUFFIXES``) are replaced only with
    ``force`` (else ``OutputError``); ``run_deck`` runs a copy in a fresh folder instead.
    ``progress(fraction)`` is called as increments complete.  Raises ``SolverError`` only
    when ccx cannot be started; a failed run returns ``converged=False`` with the reason.
    """
    deck = check_deck_path(deck)
    exe = find_ccx()
    if exe is None:
        raise SolverError("ccx (CalculiX) is not installed; install it with 'apt-get install calculix-ccx'")
    job = deck.with_suffix("")
    for p in earlier_results(deck, force=force):
        p.unlink(missing_ok=True)
    # every thread knob ccx builds may read (SPOOLES/PARDISO, OpenBLAS/MKL): the granular command
    # sets the BLAS ones to 1 for itself (one_blas_thread), and they must not hold CalculiX to one
    env = dict(os.environ, CCX_NPROC_EQUATION_SOLVER=str(threads), **{v: str(threads) for v in BLAS_THREAD_VARS})
    log = job.with_suffix(".log")
    start = time.monotonic()
    status = None
    with open(log, "wb") as out:
        try:
            proc = subprocess.Popen([exe, "-i", job.name], cwd=str(job.parent) or ".", stdout=out,
                                    stderr=subprocess.STDOUT, env=env, start_new_session=True)
        except OSError as exc:
            raise SolverError(f"cannot start ccx ({exe}): {exc.strerror}") from None
        sta, last_size, last_change = job.with_suffix(".sta"), -1, start
        try:
            while proc.poll() is None:
                time.sleep(0.25)
                now = time.monotonic()
                size = sta.stat().st_size if sta.exists() else 0
                if size != last_size:
                    last_size, last_change = size, now
                    if progress is not None:
                        progress(min(1.0, _last_sta_time(sta) / total_time))
                if now - start > timeout_s:
                    status = "timeout"
                elif now - last_change > stall_s:
                    status = "hang"
                if status:
                    os.killpg(proc.pid, signal.SIGKILL)
                    proc.wait()
                    break
        except BaseException:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            raise
    wall = time.monotonic() - start
    text = log.read_text(errors="replace")
    reached = _last_sta_time(job.with_suffix(".sta"))
    if status == "timeout":
        msg = f"ccx did not finish within {timeout_s:g} s (reached time {reached:.3g} of {total_time:g})"
    elif status == "hang":
        msg = (f"ccx made no progress for {stall_s:g} s at time {reached:.3g} of {total_time:g} "
               "(the surface-to-surface contact hang); killed")
    elif "Job finished" in text and reached >= total_time * (1 - 1e-6):
        return CcxRun(True, "finished", "ccx finished the job", wall, reached, job)
    else:
        errors = [ln.strip() for ln in text.splitlines() if "*ERROR" in ln]
        diverged = any("increment size smaller" in e or "too many cutbacks" in e or "divergence" in e.lower()
                       for e in errors)
        status = "diverged" if diverged else "error"
        first = errors[0] if errors else f"ccx exited with code {proc.returncode} without 'Job finished'"
        msg = (f"ccx did not converge at time {reached:.3g} of {total_time:g}: {first}" if diverged
               else f"ccx failed at time {reached:.3g} of {total_time:g}: {first} (see {log.name})")
    return CcxRun(False, status, msg, wall, reached, job)
