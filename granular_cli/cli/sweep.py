"""``granular sweep``: one scene per case, in parallel on Dask, results appended case by case."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from .common import check_finite, check_mesh, check_suffix, console, err_console, parse_cells, print_json

__all__ = ["register"]

#: local Dask worker processes at most: each is a Python process with the simulator loaded
MAX_WORKERS = 256


def sweep(
    pair: str = typer.Argument(..., help="Pair, e.g. P8p-P7p."),
    chi: str = typer.Option(..., "--chi", help="χ values: LO:HI:STEP or a,b,c."),
    theta: Optional[str] = typer.Option(None, "--theta", help="θ values (deg): LO:HI:STEP or a,b,c; default: the design's θ."),
    strain: float = typer.Option(-0.3, "--strain", help="Target engineering strain (negative)."),
    engine: str = typer.Option("builtin", "--engine", help="builtin | calculix | geometry."),
    cells: str = typer.Option("1x1", "--cells", help="Unit cell as M1xM2 primitive cells."),
    workers: int = typer.Option(2, "--workers", help="Local Dask worker processes (0 = serial, here)."),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="Existing Dask scheduler, tcp://host:port."),
    db: Optional[str] = typer.Option(None, "--db", help="Materials database file."),
    output: Path = typer.Option(..., "--output", "-o", help="Results CSV (appended; an existing one resumes), "
                                "or with --decks-only the output folder."),
    decks_only: bool = typer.Option(False, "--decks-only", help="Write one FE deck per case + Slurm array script; run nothing."),
    dialect: str = typer.Option("abaqus", "--dialect", help="Deck dialect for --decks-only: abaqus | calculix."),
    mu: Optional[float] = typer.Option(None, "--mu", help="Particle friction μ for the builtin and calculix "
                                                           "engines (default: builtin 0, calculix the contact "
                                                           "table's 0.1)."),
    mesh: float = typer.Option(1.0, "--mesh", help="FE mesh size for decks and the calculix engine, mm."),
    force: bool = typer.Option(False, "--force", help="With --decks-only: write into a non-empty folder."),
    json_out: bool = typer.Option(False, "--json", help="Print a JSON summary."),
):
    """Parametric sweep over χ (and θ): runs the missing cases, records failures, resumes.

    Example:  granular sweep P8p-P7p --chi 0.2:0.6:0.05 --engine builtin -o p8p7.csv
    """
    from ..errors import InputError
    from ..files import check_writable
    from ..sweep import ENGINES, ResultsFile, make_cases, parse_range
    from ..sweep.runner import check_scheduler, connect_scheduler

    check_finite("--strain", strain)
    if engine not in ENGINES:
        raise InputError(f"--engine {engine!r} is unknown (valid: {', '.join(ENGINES)})")
    if not 0 <= workers <= MAX_WORKERS:
        raise InputError(f"--workers {workers} is out of range; valid: 0 (serial) … {MAX_WORKERS} local processes "
                         "(a larger cluster: --scheduler)")
    check_mesh("--mesh", mesh)
    if scheduler is not None and not decks_only:
        check_scheduler(scheduler)
    if db is not None:                    # only read: it must exist (else every case would fail on its own)
        from ..materials import read_db

        read_db(db).close()
    cases = make_cases(pair, parse_range(chi), strain=strain, engine=engine,
                       thetas=parse_range(theta, "--theta") if theta else None, cells=parse_cells(cells),
                       mesh_mm=mesh, mu=mu)
    if decks_only:
        from ..sweep.bulk import write_decks

        info = write_decks(cases, output, dialect=dialect, mesh_mm=mesh, force=force)
        if json_out:
            return print_json(info)
        return console().print(f"wrote {info['decks']} {dialect} decks, cases.txt, manifest.json and "
                               f"run_array.sbatch into {output}/  (submit: cd {output} && sbatch run_array.sbatch)")
    check_suffix("-o", output, (".csv",), "the results of a sweep (or --decks-only and a folder)")
    if output.exists():
        check_writable(output, force=True)
        results = ResultsFile(output)
        results.rows()                  # a folder, binary, foreign or damaged file: one error before any case runs
        if results.cut_off:
            err_console().print(f"note: the last line of {output} was cut off (an interrupted write); "
                                "its case runs again", soft_wrap=True)
    else:
        check_writable(output)
    # connect before the progress bar starts: an unreachable scheduler is one line on stderr
    client = connect_scheduler(scheduler) if scheduler is not None else None
    try:
        return _run(cases, output, workers, scheduler, db, client, json_out)
    finally:
        if client is not None:
            client.close()


def _run(cases, output: Path, workers: int, scheduler, db, client, json_out: bool):
    from ..sweep import run_sweep

    if json_out:
        stats = run_sweep(cases, output, workers=workers, scheduler=scheduler, db=db, client=client)
        return print_json({"results": str(output), **stats})
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    with Progress(TextColumn("sweep"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  TextColumn("{task.fields[last]}"), console=err_console(),
                  disable=not err_console().is_terminal) as prog:
        task = prog.add_task("sweep", total=len(cases), last="")

        def on_done(row, done, todo):
            note = f"χ={float(row['chi']):.4f} " + ("FAILED" if row.get("error") else f"transformed={row.get('transformed')}")
            prog.update(task, completed=len(cases) - todo + done, last=note)

        stats = run_sweep(cases, output, workers=workers, scheduler=scheduler, db=db, on_done=on_done,
                          client=client)
        prog.update(task, completed=len(cases))
    console().print(f"{stats['ran']} case{'' if stats['ran'] == 1 else 's'} run ({stats['failed']} failed), "
                    f"{stats['skipped']} already in {output}")


def register(app: typer.Typer) -> None:
    app.command("sweep")(sweep)
