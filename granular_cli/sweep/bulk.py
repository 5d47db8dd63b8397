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
    ensure_dir(out / "decks")
    ensure_dir(out / "logs")  # Slurm opens the --output files before the script runs
    manifest = []
    for name, c, deck in rendered:
        write_text(out / "decks" / f"{name}.inp", deck.text, force=force)
        # the engine is the solver the deck is written for, not the sweep's --engine (no case runs here)
        manifest.append({"job": name, "deck": f"decks/{name}.inp", **c.to_dict(),
                         "engine": "abaqus" if dialect == "abaqus" else "calculix"})
    write_text(out / "cases.txt", "".join(f"{name}\n" for name, _, _ in rendered), force=force)
    write_text(out / "manifest.json", json.dumps({"dialect": dialect, "mesh_mm": mesh_mm, "cases": manifest},
                                                 indent=2) + "\n", force=force)
    write_text(out / "run_array.sbatch", slurm_script(len(rendered), dialect), force=force)
    return {"decks": len(rendered), "dialect": dialect, "folder": str(out)}
