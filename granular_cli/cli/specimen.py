"""``granular specimen``: tile a design in a snug fixture and trim the boundary particles."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from .common import check_finite, check_suffix, console, err_console, parse_cells, print_json

__all__ = ["register", "specimen_summary"]


def specimen_summary(s) -> dict:
    """What ``specimen --json`` prints: the fixture size and the parts list."""
    return {
        "pair": s.design.pair, "pattern": s.pattern, "cells": list(s.cells),
        "width_mm": s.width_mm, "height_mm": s.height_mm, "thickness_mm": s.thickness_mm,
        "min_piece_mm": s.min_piece_mm, "covered_fraction": s.covered_fraction,
        "parts": [{"material": b.material, "kind": b.kind, "shape": b.shape, "count": b.count,
                   "radius_mm": b.radius_mm, "height_mm": b.height_mm if b.shape != "full" else None}
                  for b in s.bill_of_materials],
        "dropped": _dropped(s), "warnings": list(s.warnings),
    }


def _dropped(s) -> list[dict]:
    groups: dict[tuple, int] = {}
    for p in s.dropped:
        key = (p.material, p.shape, round(p.height_mm, 3), p.dropped)
        groups[key] = groups.get(key, 0) + 1
    return [{"material": m, "shape": sh, "height_mm": h, "reason": why, "count": n}
            for (m, sh, h, why), n in groups.items()]


def specimen(
    design_file: Path = typer.Argument(..., help="Design document (JSON) from `granular design`."),
    cells: Optional[str] = typer.Option(None, "--cells", "-c", help="Rectangular periods NxM along x and y (paper: 5x3)."),
    width: Optional[float] = typer.Option(None, "--width", help="Fixture width in mm (snapped to the snug size)."),
    height: Optional[float] = typer.Option(None, "--height", help="Fixture height in mm (snapped to the snug size)."),
    min_piece: float = typer.Option(1.5, "--min-piece", help="Smallest height (mm) of a trimmed soft piece; thinner ones are left out."),
    output: Path = typer.Option(..., "--output", "-o", help="Specimen document to write (JSON)."),
    force: bool = typer.Option(False, "--force", help="Overwrite an existing output file."),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON document instead of a table."),
):
    """Lay out the design's initial pattern in a rectangular fixture, θ vertical, boundary particles trimmed.

    Example:  granular specimen design.json --cells 5x3 -o specimen.json
    """
    from ..documents import load_document
    from ..errors import InputError
    from ..fabrication.layout import make_specimen
    from ..files import check_writable, write_text

    check_suffix("--output", output, (".json",), "a specimen document")
    check_writable(output, force=force)
    if (cells is None) == (width is None and height is None):
        raise InputError("give the fixture either as --cells NxM or as --width W --height H")
    if cells is None and (width is None or height is None):
        raise InputError("--width and --height must be given together (mm)")
    check_finite("--min-piece", min_piece, valid="a height in mm ≥ 0 (default 1.5)")
    design = load_document(design_file, expect=("design",))
    if not 0 <= min_piece <= 2 * design.radius_mm:         # a trimmed piece is never deeper than 2R
        raise InputError(f"--min-piece = {min_piece:g} mm; valid: 0 … {2 * design.radius_mm:g} mm (2R: a larger "
                         "one leaves every trimmed piece out)")
    if cells is not None:
        s = make_specimen(design, parse_cells(cells), min_piece_mm=min_piece)
    else:
        check_finite("--width", width, positive=True, valid="a length in mm")
        check_finite("--height", height, positive=True, valid="a length in mm")
        s = make_specimen(design, size_mm=(width, height), min_piece_mm=min_piece)
    write_text(output, s.to_json() + "\n", force=force)
    for w in s.warnings:
        err_console().print(f"warning: {w}")
    summary = specimen_summary(s)
    if json_out:
        return print_json(summary)
    from rich.table import Table

    t = Table(title=f"{s.design.pair} specimen {s.cells[0]}x{s.cells[1]}: "
                    f"{s.width_mm:.3f} × {s.height_mm:.3f} mm, T = {s.thickness_mm:g} mm")
    for col in ("material", "shape", "count", "height (mm)"):
        t.add_column(col)
    for p in summary["parts"]:
        t.add_row(p["material"], p["shape"], str(p["count"]), "" if p["height_mm"] is None else f"{p['height_mm']:.3f}")
    c = console()
    c.print(t)
    for d in summary["dropped"]:
        c.print(f"  left out: {d['count']} {d['material']} {d['shape']} (height {d['height_mm']:.3f} mm, "
                f"{'hard particles are never trimmed' if d['reason'] == 'hard' else 'below --min-piece'})")
    c.print(f"wrote {output}")


def register(app: typer.Typer) -> None:
    app.command("specimen")(specimen)
