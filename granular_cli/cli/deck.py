"""``granular deck abaqus|gmsh``: FE verification decks (paper, section 3) from a design or specimen."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..errors import InputError
from .common import check_finite, check_mesh, check_suffix, console, err_console, parse_cells, print_json

__all__ = ["register"]

_FORMATS = ("abaqus", "gmsh")
_SUFFIX = {"abaqus": ".inp", "gmsh": ".geo"}     # what verify and gmsh open
_MODELS = ("unit-cell", "full")


def _design_of(path: Path, model: str):
    """(the document the model is built from, the kind of the file read)."""
    from ..documents import load_document

    doc = load_document(path, expect=("design", "specimen"))
    if model == "full":
        if doc.kind != "specimen":
            raise InputError(f"--model full needs a specimen document (from 'granular specimen'); "
                             f"{str(path)!r} is a {doc.kind}")
        return doc, doc.kind
    return (doc.design if doc.kind == "specimen" else doc), doc.kind


def deck(
    fmt: str = typer.Argument(..., metavar="FORMAT", help="abaqus (.inp deck) or gmsh (.geo script)."),
    document: Path = typer.Argument(..., metavar="DESIGN_OR_SPECIMEN", help="A design (or specimen) JSON file."),
    output: Path = typer.Option(..., "--output", "-o", help="File to write: .inp (abaqus) or .geo (gmsh)."),
    model: str = typer.Option("unit-cell", "--model", "-m", help="unit-cell (periodic, Fig. 1C) or full (specimen in its fixture)."),
    cells: str = typer.Option("1x1", "--cells", help="Primitive cells M1xM2 of the unit-cell model (paper Fig. 1C: 1x1; Figs. 9-10: 5x5); not used by --model full."),
    mesh: float = typer.Option(1.0, "--mesh", help="Mesh size in mm (paper: 0.3 mm; default coarser for speed)."),
    dialect: str = typer.Option("abaqus", "--dialect", help="abaqus (ABAQUS/Standard) or calculix (what ccx 2.20 accepts)."),
    strain: Optional[float] = typer.Option(None, "--strain", help="Final engineering strain along θ, or u_plate/H0 for --model full (default: the design's)."),
    jitter: float = typer.Option(0.0, "--jitter", help="--model full: move every full part rigidly by a seeded "
                                 "normal jitter of this std, mm (0 … 0.005; e.g. 0.001 as the built-in scenes do). "
                                 "An exact layout is symmetric, and an FE run can hold a symmetric path that any "
                                 "imperfection leaves (docs/sim.md)."),
    seed: int = typer.Option(0, "--seed", help="Seed of --jitter."),
    force: bool = typer.Option(False, "--force", help="Overwrite an existing output file."),
    json_out: bool = typer.Option(False, "--json", help="Print a JSON summary."),
):
    """Write an FE verification deck: ABAQUS/CalculiX .inp or gmsh .geo.

    Examples:  granular deck abaqus design.json --dialect calculix --mesh 1.0 -o cell.inp
               granular deck abaqus specimen.json --model full --dialect calculix --mesh 2.5 -o full.inp
               granular deck abaqus specimen.json --model full --jitter 0.001 --seed 1 -o full-1.inp
    """
    from ..files import check_writable, write_text

    f = fmt.strip().lower()
    if f not in _FORMATS:
        raise InputError(f"format {fmt!r} is not known; valid: {', '.join(_FORMATS)}")
    check_suffix("--output", output, (_SUFFIX[f],), "an ABAQUS/CalculiX deck" if f == "abaqus" else "a gmsh script")
    m = model.strip().lower()
    if m not in _MODELS:
        raise InputError(f"--model {model!r} is not known; valid: {', '.join(_MODELS)}")
    check_mesh("--mesh", mesh)
    if strain is not None:
        check_finite("--strain", strain)
    ncells = parse_cells(cells)
    from ..fabrication import check_jitter

    check_jitter(jitter, "--jitter")
    if jitter and m != "full":
        raise InputError(f"--jitter {jitter:g} is for --model full; the unit cell's deck is the exact periodic cell")
    if m == "full" and ncells != (1, 1):
        raise InputError(f"--cells {cells} is for the unit-cell model; --model full meshes the specimen as it is "
                         "(its cells: granular specimen --cells)")
    if seed < 0:
        raise InputError(f"--seed {seed} must be ≥ 0")
    check_writable(output, force=force)
    doc, given = _design_of(document, m)
    if m == "full" and jitter:
        from ..fabrication import perturbed_specimen

        doc = perturbed_specimen(doc, jitter, seed)
    with err_console().status(f"meshing and writing the {m} {f} model ..."):
        if m == "full":
            if f == "abaqus":
                from ..decks import full_specimen_deck

                deck_ = full_specimen_deck(doc, mesh_mm=mesh, dialect=dialect, strain=strain)
                text, stats = deck_.text, deck_.stats
            else:
                from ..decks.geo import specimen_geo

                text, stats = specimen_geo(doc, mesh_mm=mesh, strain=strain), {"parts": len(doc.parts)}
        elif f == "abaqus":
            from ..decks import unit_cell_deck

            deck_ = unit_cell_deck(doc, cells=ncells, mesh_mm=mesh, dialect=dialect, strain=strain)
            text, stats = deck_.text, deck_.stats
        else:
            from ..decks.geo import unit_cell_geo

            text, stats = unit_cell_geo(doc, cells=ncells, mesh_mm=mesh, strain=strain), {}
    write_text(output, text, force=force)
    summary = {"output": str(output), "format": f, "model": m, "dialect": dialect if f == "abaqus" else None,
               "cells": list(ncells) if m == "unit-cell" else None, "mesh_mm": mesh,
               **({"jitter_mm": jitter, "seed": seed if jitter else None} if m == "full" else {}), **stats}
    if json_out:
        return print_json(summary)
    details = ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in stats.items())
    console().print(f"wrote {output}" + (f" ({details})" if details else ""))
    if m == "unit-cell" and given == "specimen":
        console().print("note: the periodic unit cell of the specimen's design; --model full writes the "
                        "specimen in its fixture")


def register(app: typer.Typer) -> None:
    app.command("deck")(deck)
