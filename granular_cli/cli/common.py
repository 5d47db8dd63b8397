"""What every command shares: JSON output, rich console, option parsing helpers."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

from ..errors import InputError

__all__ = ["print_json", "console", "err_console", "check_finite", "check_suffix", "parse_cells", "PLOT_SUFFIXES"]

#: image files a plot option writes (matplotlib's format follows the suffix: figures.save_figure)
PLOT_SUFFIXES = (".png", ".svg", ".pdf")


def _default(obj: Any):
    try:
        import numpy as np

        if isinstance(obj, np.ndarray):
            return obj.tolist()
        if isinstance(obj, np.generic):
            return obj.item()
    except ImportError:  # pragma: no cover
        pass
    if hasattr(obj, "model_dump"):
        return obj.model_dump(mode="json")
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def print_json(data: Any) -> None:
    """One JSON document on stdout, nothing else."""
    sys.stdout.write(json.dumps(data, default=_default, indent=2, allow_nan=False))
    sys.stdout.write("\n")


#: the width of stdout when it is not a terminal (a pipe, a file): rich's 80 columns would cut the
#: tables' names and numbers ("VeroWhi…"); a terminal keeps its own width
PIPED_WIDTH = 200


def console():
    from rich.console import Console

    c = Console()
    return c if c.is_terminal else Console(width=PIPED_WIDTH)


def progress_bar(label: str, detail: bool = False):
    """A transient progress bar on stderr (stdout stays clean for --json); with ``detail``
    a column shows each task's ``description`` as it is updated.  Off when stderr is not a
    terminal: there a transient bar shows nothing and only leaves a blank line, which would
    stand before an error's one line."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    cols = [TextColumn(label), BarColumn(), TextColumn("{task.percentage:>3.0f}%"), TimeElapsedColumn()]
    if detail:
        cols.append(TextColumn("{task.description}"))
    console = err_console()
    return Progress(*cols, console=console, transient=True, disable=not console.is_terminal)


def err_console():
    from rich.console import Console

    return Console(stderr=True)


def check_finite(name: str, value: float, *, positive: bool = False, valid: str = "") -> float:
    """Reject NaN/inf (and non-positive values when asked) with the value named."""
    if value is None:
        return value
    if not math.isfinite(value):
        raise InputError(f"{name} = {value} is not a finite number{'; valid: ' + valid if valid else ''}")
    if positive and value <= 0:
        raise InputError(f"{name} = {value:g} must be positive{'; valid: ' + valid if valid else ''}")
    return value


#: the finest FE mesh size a deck may ask for, mm: below it gmsh's recombination leaves triangles
#: in the paper's discs (measured: 0.1 mm meshes, 0.08 mm does not), and the paper's own is 0.3 mm
MIN_MESH_MM = 0.1


def check_mesh(name: str, mesh: float) -> float:
    """An FE mesh size (mm): finite and ≥ ``MIN_MESH_MM``, else ``InputError`` naming it."""
    valid = f"a size in mm, {MIN_MESH_MM:g} or more, e.g. 1.0 (paper: 0.3)"
    check_finite(name, mesh, positive=True, valid=valid)
    if mesh < MIN_MESH_MM:
        raise InputError(f"{name} = {mesh:g} mm is finer than gmsh meshes these discs with quadrilaterals; "
                         f"valid: {valid}")
    return mesh


def check_ratio(chi: float) -> float:
    """``--chi`` as a radius ratio χ = r/R: a finite number in (0, 1], else ``InputError``."""
    check_finite("χ", chi, positive=True, valid="0 < χ ≤ 1")
    if not chi <= 1:
        raise InputError(f"χ = {chi:g} is outside (0, 1]: χ = r/R with r < R")
    return chi


def check_suffix(name: str, path: Path | None, suffixes: tuple[str, ...], what: str = "") -> Path | None:
    """Refuse (before any work) a file name whose type is not one of ``suffixes`` (".inp", ...),
    naming the option, the name and what is valid; ``what`` says what the file is ("an abaqus deck")."""
    if path is None:
        return path
    path = Path(path)
    if path.suffix.lower() not in suffixes:
        kind = f"file type {path.suffix!r}" if path.suffix else "no file type"
        raise InputError(f"{name} {str(path)!r} has {kind}; valid{' for ' + what if what else ''}: a file name "
                         f"ending in {', '.join(suffixes)}")
    return path


def parse_cells(text: str, name: str = "--cells") -> tuple[int, int]:
    """Parse ``"5x3"`` into (5, 3)."""
    parts = text.lower().replace("×", "x").split("x")
    try:
        nx, ny = (int(p) for p in parts)
    except ValueError:
        raise InputError(f"{name} = {text!r} is not of the form NxM (e.g. 5x3)") from None
    if nx < 1 or ny < 1:
        raise InputError(f"{name} = {text!r}: both counts must be at least 1")
    return nx, ny
