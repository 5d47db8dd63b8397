"""``granular make``: the paper's specimen (or any design) as a complete package in one folder."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from .common import check_finite, check_mesh, console, err_console, parse_cells, print_json

__all__ = ["register"]


def make(
    pair: str = typer.Argument("P8'->P7'", help="Transformation pair (default: the paper's P8'->P7')."),
    chi: float = typer.Option(0.4, "--chi", help="Radius ratio χ = r/R."),
    cells: Optional[str] = typer.Option(None, "--cells", help="Fixture as rectangular periods NxM (paper: 5x3)."),
    width: Optional[float] = typer.Option(None, "--width", help="Fixture width, mm (with --height)."),
    height: Optional[float] = typer.Option(None, "--height", help="Fixture height, mm (with --width)."),
    radius: float = typer.Option(6.0, "--radius", "-R", help="Large (soft) radius R, mm (0.1–1000)."),
    thickness: float = typer.Option(6.5, "--thickness", "-T", help="Cylinder length T, mm (0.1–1000)."),
    strain: float = typer.Option(-0.20, "--strain", help="Target engineering strain (negative)."),
    soft: str = typer.Option("DM60", "--soft", help="Soft (large) material from the database."),
    hard: str = typer.Option("VeroWhite", "--hard", help="Hard (small) material from the database."),
    mesh: float = typer.Option(1.0, "--mesh", help="FE mesh size for the decks, mm (paper: 0.3)."),
    no_sim: bool = typer.Option(False, "--no-sim", help="Skip the quick built-in simulation."),
    db: Optional[str] = typer.Option(None, "--db", help="Materials database file (default: user data dir)."),
    output: Path = typer.Option(Path("granular-out"), "--output", "-o", help="Output folder."),
    force: bool = typer.Option(False, "--force", help="Replace the folder of an earlier 'granular make' "
                               "(refused if it holds any file not in that package's manifest.json)."),
    json_out: bool = typer.Option(False, "--json", help="Print the summary as JSON."),
):
    """Build the whole package: design, plots, specimen, STL, DXF, FE decks, simulation, report.

    Everything goes into one folder with a manifest (file, what it is, SHA-256) and a
    self-contained report.html. With no arguments: the paper's specimen.

    Examples:  granular make -o out      granular make P8p-P3p --chi 0.5 -o out-p3
    """
    from ..bundle import MakeOptions, build_package
    from ..errors import InputError

    for name, v in (("χ", chi), ("R", radius), ("T", thickness), ("ε", strain)):
        check_finite(name, v)
    check_mesh("--mesh", mesh)
    if (width is None) != (height is None):
        raise InputError("--width and --height go together (or use --cells NxM)")
    if cells and width is not None:
        raise InputError("give either --cells NxM or --width/--height, not both")
    opts = MakeOptions(pair=pair, chi=chi, radius_mm=radius, thickness_mm=thickness, strain=strain,
                       cells=parse_cells(cells) if cells else None, width_mm=width, height_mm=height,
                       soft=soft, hard=hard, mesh_mm=mesh, simulate=not no_sim, db=db)
    from ..bundle.build import check_output

    check_output(output, force)   # refused before the progress display starts (checked again at the swap)
    if json_out:
        summary = build_package(opts, output, force=force)
        return print_json(summary)
    from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

    with Progress(SpinnerColumn(), TextColumn("{task.description}"), TimeElapsedColumn(),
                  console=err_console(), transient=False,
                  disable=not err_console().is_terminal) as progress:   # piped: only an error, in one line
        task = {"id": None}

        def on_stage(name, label):
            if task["id"] is not None:
                progress.update(task["id"], completed=1)
            task["id"] = progress.add_task(label, total=1)

        summary = build_package(opts, output, force=force, on_stage=on_stage)
        progress.update(task["id"], completed=1)
    c = console()
    d = summary["design"]
    c.print(f"[bold]{d['pair']}[/] χ = {d['chi']:g}, θ = {d['theta_deg']:.3f}°  →  {output}/")
    for p in summary.get("parts", []):
        h = f", height {p['height_mm']:.2f} mm" if p.get("height_mm") else ""
        c.print(f"  {p['count']:4d} × {p['material']} {p['shape']}{h}")
    c.print(f"  {len(summary['files'])} files; open {output}/report.html")


def register(app: typer.Typer) -> None:
    app.command("make")(make)
