"""Decks in bulk for a cluster: one deck per case, a manifest, and a Slurm job-array script.

The array script reads line ``$SLURM_ARRAY_TASK_ID`` of ``cases.txt`` (one deck name per
line) and runs it with ABAQUS/Standard or, for ``dialect="calculix"``, with ``ccx``.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

from .cases import Case
from .engines import case_design

__all__ = ["deck_name", "write_decks", "slurm_script"]


def deck_name(case: Case) -> str:
    """A file-system-safe job name for a case (also a valid ABAQUS job name)."""
    th = "design" if case.theta_deg is None else f"t{case.theta_deg:+.2f}"
    pair = case.pair.replace("'", "p").replace("->", "_")
    name = f"{pair}_chi{case.chi:.4f}_{th}_e{case.strain:+.3f}_{case.cells[0]}x{case.cells[1]}"
    return re.sub(r"[^A-Za-z0-9_.+-]", "_", name).replace(".", "p").replace("+", "").replace("-", "m")


def slurm_script(n: int, dialect: str, *, time: str = "04:00:00", cpus: int = 2) -> str:
    if dialect == "abaqus":
        run = 'abaqus job="$job" input="$job.inp" cpus=$SLURM_CPUS_PER_TASK interactive'
    else:
        run = 'OMP_NUM_THREADS=$SLURM_CPUS_PER_TASK ccx -i "$job"'
    return f"""#!/bin/bash
# Slurm job array written by granular: one FE deck per array task.
# Submit from this folder:  sbatch run_array.sbatch
#SBATCH --job-name=granular-sweep
#SBATCH --array=1-{n}
#SBATCH --cpus-per-task={cpus}
#SBATCH --time={time}
#SBATCH --output=logs/%x-%A_%a.out
set -euo pipefail
cd "$SLURM_SUBMIT_DIR"
job=$(sed -n "${{SLURM_ARRAY_TASK_ID}}p" cases.txt)
cd "decks"
{run}
"""


def write_decks(cases: list[Case], out: Path, *, dialect: str = "abaqus", mesh_mm: float = 1.0,
                force: bool = False) -> dict:
    """Render every case's unit-cell deck into ``out/decks`` with ``manifest.json``, ``cases.txt`` and
    ``run_array.sbatch``.  Nothing is written if any case fails to render (all or nothing)."""
    from ..decks import unit_cell_deck
    from ..errors import InputError, OutputError
    from ..files import check_writable, ensure_dir, write_text

    if dialect not in ("abaqus", "calculix"):
        raise InputError(f"--dialect {dialect!r} is unknown (valid: abaqus, calculix)")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise OutputError(f"output {str(out)!r} is a file; with --decks-only give a folder (new or empty)")
    try:
        non_empty = out.exists() and any(out.iterdir())
    except OSError as exc:
        raise OutputError(f"cannot read output folder {str(out)!r}: {exc.strerror or exc.__class__.__name__}") from None
    if non_empty and not force:
        raise OutputError(f"output folder {str(out)!r} is not empty; pass --force to write into it")
    check_writable(out / "cases.txt", force=True)   # an unwritable folder: refused before any deck renders
    rendered = []
    for c in cases:  # render all first: a bad case stops the run before any file exists
        deck = unit_cell_deck(case_design(c), cells=c.cells, mesh_mm=mesh_mm, dialect=dialect)
        rendered.append((deck_name(c), c, deck))
    manifest = [{"job": name, "deck": f"decks/{name}.inp", **c.to_dict(),
                 # the engine is the solver the deck is written for, not the sweep's --engine (no case runs here)
                 "engine": "abaqus" if dialect == "abaqus" else "calculix"} for name, c, _ in rendered]
    files = [(out / "decks" / f"{name}.inp", deck.text) for name, _, deck in rendered] + [
        (out / "cases.txt", "".join(f"{name}\n" for name, _, _ in rendered)),
        (out / "manifest.json", json.dumps({"dialect": dialect, "mesh_mm": mesh_mm, "cases": manifest}, indent=2) + "\n"),
        (out / "run_array.sbatch", slurm_script(len(rendered), dialect))]
    made_dirs = [d for d in (out, out / "decks", out / "logs") if not d.exists()]
    written = []
    try:
        ensure_dir(out / "decks")
        ensure_dir(out / "logs")  # Slurm opens the --output files before the script runs
        for path, text in files:
            existed = path.exists()
            write_text(path, text, force=force)
            if not existed:
                written.append(path)
    except BaseException:
        # all or nothing on a failed write too (a full disk, a name the file system refuses):
        # what this call created goes again; files it replaced under --force stay replaced
        for path in written:
            path.unlink(missing_ok=True)
        for d in reversed(made_dirs):
            try:
                d.rmdir()
            except OSError:
                pass
        raise
    return {"decks": len(rendered), "dialect": dialect, "folder": str(out)}
