"""Run a granular deck in CalculiX and read the response back: the verification API.

    >>> from granular_cli.decks import run_unit_cell, run_full_specimen
    >>> result = run_unit_cell(design, mesh_mm=1.2, strain=-0.1)   # doctest: +SKIP
    >>> result.strain, result.stress_MPa, result.converged         # doctest: +SKIP
    >>> full = run_full_specimen(specimen, mesh_mm=2.5, strain=-0.03)   # doctest: +SKIP
"""

from __future__ import annotations

import math

import shutil
import tempfile
from pathlib import Path
from typing import Callable

from ..files import write_text
from .ccx import DEFAULT_STALL_S, DEFAULT_TIMEOUT_S, run_ccx
from .cell_result import CellResult, read_cell_result
from .full_specimen import full_specimen_deck
from .specimen_result import SpecimenResult, read_specimen_result
from .unit_cell import unit_cell_deck

__all__ = ["run_deck", "check_deck", "run_unit_cell", "run_full_specimen"]


def run_deck(deck: Path, *, timeout_s: float = DEFAULT_TIMEOUT_S, stall_s: float = DEFAULT_STALL_S,
             threads: int = 2, progress: Callable[[float], None] | None = None,
             force: bool = False) -> CellResult | SpecimenResult:
    """Run ccx on a granular ``deck``: a ``CellResult`` for a periodic cell, a
    ``SpecimenResult`` for the full specimen (its meta says ``model: full``).

    ccx runs on a copy of the deck in a hidden folder beside it; its result files
    (``JOB.dat``, ``.frd``, ``.log``, ``.sta``, ``.cvg``, ``.12d``) are moved next to the
    deck only when they can be read, over the results of an earlier run only with ``force``
    (else ``OutputError`` before ccx starts).  A run that stops early still returns what it
    reached, with ``converged=False`` and the reason in ``message``.  When nothing can be
    read, only ``JOB.log`` is kept beside the deck and ``InputError`` (ccx rejected the
    deck) or ``SolverError`` is raised.  A deck cut short (fewer ``*END STEP`` cards than its
    steps) is refused before ccx starts."""
    from ..errors import InputError, OutputError, SolverError
    from .ccx import RESULT_SUFFIXES

    deck = Path(deck)
    meta = check_deck(deck, force=force)
    total = float(sum(meta.get("periods", [1.0])))
    try:
        work = Path(tempfile.mkdtemp(prefix=f".{deck.stem}.ccx-", dir=deck.parent))
    except OSError as exc:
        raise OutputError(f"cannot write beside the deck in {str(deck.parent)!r}: {exc.strerror or exc}") from None
    try:
        job = work / (deck.stem + ".inp")
        shutil.copyfile(deck, job)
        run = run_ccx(job, timeout_s=timeout_s, stall_s=stall_s, threads=threads, total_time=total,
                      progress=progress)
        reader = read_specimen_result if meta.get("model") == "full" else read_cell_result
        try:
            result = reader(job, converged=run.converged, message=run.message, wall_s=run.wall_s)
        except OutputError as exc:
            errors = _ccx_errors(job.with_suffix(".log"))
            try:
                log = _move_beside(job.with_suffix(".log"), deck, force)   # the one file that says why
            except OutputError:
                log = None
            kept = f"; ccx's output is in {str(log)!r}" if log is not None else ""
            if run.status == "error" and errors:
                raise InputError(f"ccx rejected deck {str(deck)!r}: {errors[0][:200]}{kept}") from None
            raise SolverError(f"{run.message}; no results to read ({exc}){kept}") from None
        if not force:
            for ext in RESULT_SUFFIXES:
                if job.with_suffix(ext).exists() and deck.with_suffix(ext).exists():
                    raise OutputError(f"{str(deck.with_suffix(ext))!r} appeared while ccx ran; "
                                      "pass --force to replace it")
        for ext in RESULT_SUFFIXES:
            _move_beside(job.with_suffix(ext), deck, force)
        return result
    finally:
        shutil.rmtree(work, ignore_errors=True)


def check_deck(deck: Path, *, force: bool = False) -> dict:
    """Everything ``run_deck`` refuses before ccx starts (``InputError`` / ``OutputError``, one line):
    not an existing .inp file, no granular meta, not the calculix dialect, cut short, or result
    files of an earlier run beside it (without ``force``).  Returns the deck's meta."""
    from ..errors import InputError
    from .ccx import check_deck_path, earlier_results
    from .deck import read_meta

    deck = check_deck_path(Path(deck))
    meta = read_meta(deck)
    if meta.get("dialect") != "calculix":
        raise InputError(f"deck {str(deck)!r} is in the {meta.get('dialect')!r} dialect; ccx needs one written "
                         "with --dialect calculix")
    _check_meta(deck, meta)
    _check_complete(deck, meta)
    earlier_results(deck, force=force)
    return meta


def _check_meta(deck: Path, meta: dict) -> None:
    """Refuse, in one line naming the field, a deck whose granular-meta values were edited into ones
    its results cannot be read with (a thickness of 0 made σ = −inf; empty dep_sets or periods a
    traceback after the run; a strain of 5 or a θ of 1e300 results for a load never applied)."""
    from ..errors import InputError

    def bad(field: str, valid: str):
        raise InputError(f"deck {str(deck)!r}: granular-meta {field} = {meta.get(field)!r}; valid: {valid} "
                         "(write the deck again with 'granular deck')")

    def number(v) -> float:
        return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else math.nan

    t = number(meta.get("thickness_mm"))
    if not (math.isfinite(t) and 0 < t <= 1000):
        bad("thickness_mm", "a thickness in mm, 0 < T ≤ 1000")
    e = number(meta.get("strain"))
    if meta.get("model") in ("unit-cell", "full") and not (math.isfinite(e) and -1 < e < 0):
        bad("strain", "a compressive strain, −1 < ε < 0")
    if not (math.isfinite(e) and e != 0):                # a homogeneous cell's load factor, any sign
        bad("strain", "a finite, non-zero load")
    if "theta_deg" in meta and not (math.isfinite(number(meta["theta_deg"])) and abs(meta["theta_deg"]) <= 360):
        bad("theta_deg", "an angle in degrees, |θ| ≤ 360")
    periods = meta.get("periods")
    if periods is not None and not (isinstance(periods, list) and periods
                                    and all(math.isfinite(number(v)) and number(v) > 0 for v in periods)):
        bad("periods", "a non-empty list of positive step periods")
    if meta.get("model") in ("unit-cell", "homogeneous-cell"):
        for field in ("A1", "A2"):
            v = meta.get(field)
            if not (isinstance(v, list) and len(v) == 2 and all(math.isfinite(number(c)) for c in v)):
                bad(field, "a lattice vector of two numbers, mm")
        (a, b), (c, d) = meta["A1"], meta["A2"]
        if abs(a * d - b * c) <= 1e-12:
            bad("A2", "lattice vectors A1, A2 that span a cell of positive area")
        sets = meta.get("dep_sets")
        if not (isinstance(sets, dict) and sets and all(isinstance(v, list) and len(v) == 2 and
                                                         all(isinstance(k, int) for k in v) for v in sets.values())):
            bad("dep_sets", "the periodic images' node sets, each with its two integer shifts")


def _check_complete(deck: Path, meta: dict) -> None:
    """Refuse a deck cut short: every step it declares must end with ``*END STEP``, and it ends with one."""
    from ..errors import InputError

    text = deck.read_text(encoding="utf-8", errors="replace")
    cards = [ln.strip().upper() for ln in text.splitlines() if ln.startswith("*") and not ln.startswith("**")]
    starts = sum(c.startswith("*STEP") for c in cards)
    ends = sum(c.startswith("*END STEP") for c in cards)
    periods = meta.get("periods")
    want = len(periods) if isinstance(periods, list) and periods else max(starts, 1)
    if not cards or not cards[-1].startswith("*END STEP") or starts != want or ends != want:
        last = cards[-1].split(",")[0] if cards else "no keyword card"
        raise InputError(f"deck {str(deck)!r} is incomplete: {ends} of its {want} step(s) end with *END STEP "
                         f"(last card: {last}); was it cut short? Write it again with 'granular deck'")


def _ccx_errors(log: Path) -> list[str]:
    """ccx's ``*ERROR`` messages in ``log``, each with its detail line (ccx writes it on the next line)."""
    try:
        lines = log.read_text(errors="replace").splitlines()
    except OSError:
        return []
    out = []
    for i, ln in enumerate(lines):
        if "*ERROR" in ln:
            msg = ln.strip().rstrip(":")
            nxt = lines[i + 1].strip() if i + 1 < len(lines) else ""
            if nxt and not nxt.startswith("*"):
                msg += ": " + nxt
            out.append(" ".join(msg.split()))
    return out


def _move_beside(src: Path, deck: Path, force: bool) -> Path | None:
    """Move ``src`` (a result of the copy's run) next to ``deck`` under the same name; never over
    a file without ``force``.  Returns where it went, or None when there was nothing to move."""
    import os

    from ..errors import OutputError

    if not src.exists():
        return None
    dst = deck.parent / src.name
    if force:
        os.replace(src, dst)
        return dst
    try:
        os.link(src, dst)
    except FileExistsError:
        raise OutputError(f"{str(dst)!r} appeared while ccx ran; pass --force to replace it") from None
    except OSError:                      # no hard links here
        if dst.exists():
            raise OutputError(f"{str(dst)!r} appeared while ccx ran; pass --force to replace it") from None
        os.replace(src, dst)
        return dst
    os.unlink(src)
    return dst


def run_unit_cell(design, *, workdir: Path | None = None, timeout_s: float = DEFAULT_TIMEOUT_S,
                  stall_s: float = DEFAULT_STALL_S, threads: int = 2,
                  progress: Callable[[float], None] | None = None, **deck_options) -> CellResult:
    """Write the unit-cell deck of ``design`` (``unit_cell_deck`` options: cells, mesh_mm,
    strain, max_dt, mu, ...), run it in CalculiX and return σ_eng(ε), P̄(ε), centroids.

    ``workdir`` keeps the job files (a temporary folder, removed afterwards, by default)."""
    deck = unit_cell_deck(design, dialect="calculix", **deck_options)
    return _run_text(deck.text, "unit_cell.inp", workdir, timeout_s=timeout_s, stall_s=stall_s, threads=threads,
                     progress=progress)


def run_full_specimen(specimen, *, workdir: Path | None = None, timeout_s: float = DEFAULT_TIMEOUT_S,
                      stall_s: float = DEFAULT_STALL_S, threads: int = 2,
                      progress: Callable[[float], None] | None = None, **deck_options) -> SpecimenResult:
    """Write the full-size deck of ``specimen`` (``full_specimen_deck`` options: mesh_mm, strain,
    max_dt, mu, mu_wall, ...), run it in CalculiX and return σ_eng(ε_eng), the wall forces and the
    part centroids.  ``workdir`` keeps the job files (default: a temporary folder)."""
    deck = full_specimen_deck(specimen, dialect="calculix", **deck_options)
    return _run_text(deck.text, "full_specimen.inp", workdir, timeout_s=timeout_s, stall_s=stall_s,
                     threads=threads, progress=progress)


def _run_text(text: str, name: str, workdir: Path | None, **run_options):
    """Write a rendered deck as ``name`` into ``workdir`` (kept) or a temporary folder (removed) and run it."""
    if workdir is None:
        with tempfile.TemporaryDirectory(prefix="granular-ccx-") as tmp:
            return run_deck(write_text(Path(tmp) / name, text), force=True, **run_options)
    return run_deck(write_text(Path(workdir) / name, text, force=True), force=True, **run_options)
