"""``granular verify DECK`` (run ccx, read σ_eng(ε) back) and ``granular verify refine DESIGN``."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..errors import InputError, SolverError
from .common import check_finite, check_mesh, check_suffix, console, print_json, progress_bar

__all__ = ["register"]


def _run_deck(deck: Path, timeout: float, threads: int, json_out: bool, force: bool):
    from ..decks import run_deck
    from ..decks.run import check_deck

    # a missing file, a folder, a foreign or cut-short deck, or earlier results without --force
    # fail here, before the progress display starts (run_deck checks them again)
    check_deck(deck, force=force)
    with progress_bar(f"ccx {deck.name}") as bar:
        task = bar.add_task("ccx", total=1.0)
        res = run_deck(deck, timeout_s=timeout, threads=threads, force=force,
                       progress=lambda f: bar.update(task, completed=f))
    if json_out:
        print_json(res.to_dict())
    else:
        from rich.table import Table

        full = hasattr(res, "plate_force_N")
        if full:
            t = Table(title=f"{deck.name}: full specimen, σ_eng = F_plate / (W0 T0), ε_eng = u_plate / H0")
            cols = ("ε_eng", "σ_eng (MPa)", "plate force (N)")
        else:
            t = Table(title=f"{deck.name}: σ_eng = P̄*₁₁ along θ (loading frame)")
            cols = ("ε_eng", "σ_eng (MPa)", "P̄*₂₂ (MPa)")
        for col in cols:
            t.add_column(col, justify="right")
        step = max(1, len(res.strain) // 20)
        for i in list(range(0, len(res.strain), step))[:-1] + [len(res.strain) - 1]:
            last = f"{res.plate_force_N[i]:.4f}" + ("" if res.released[i] else " (held)") if full else f"{res.P_star[i, 1, 1]:.5f}"
            t.add_row(f"{res.strain[i]:.4f}", f"{res.stress_MPa[i]:.5f}", last)
        c = console()
        c.print(t)
        if full and res.hold_strain < 0:
            c.print(f"(held): the first step holds every part's centre at its affine position to ε = {res.hold_strain:g}; "
                    "the specimen's own curve starts after it")
        c.print(("converged: " if res.converged else "NOT converged: ") + res.message + f" ({res.wall_s:.1f} s)")
    if not res.converged:
        raise SolverError(res.message)


def _refine(design_path: Path, sizes: str, cells: str, strain: float, timeout: float, threads: int,
            json_out: bool, plot: Optional[Path], force: bool):
    from ..decks.refine import refinement_study
    from ..documents import MIN_STRAIN, load_document
    from .common import parse_cells

    doc = load_document(design_path, expect=("design", "specimen"))
    design = doc.design if doc.kind == "specimen" else doc
    try:
        hs = [float(s) for s in sizes.split(",") if s.strip()]
    except ValueError:
        raise InputError(f"--sizes {sizes!r} is not a comma-separated list of mesh sizes in mm (e.g. 1.2,0.6,0.3)") from None
    for h in hs:
        check_mesh("--sizes", h)
    check_finite("--strain", strain, valid="a compressive strain, e.g. -0.2")
    if not MIN_STRAIN <= strain < 0:
        raise InputError(f"--strain = {strain:g}; valid: a compressive strain in [{MIN_STRAIN:g}, 0)")
    if len(hs) < 2:
        raise InputError(f"--sizes {sizes!r} needs at least two mesh sizes")
    if any(a <= b for a, b in zip(hs, hs[1:])):
        raise InputError(f"--sizes {sizes!r} must go from coarse to fine, each size smaller than the one before "
                         f"(e.g. {','.join(f'{h:g}' for h in sorted(set(hs), reverse=True))})")
    from ..fabrication.layout import check_unit_cell_size

    ncells = parse_cells(cells)
    check_unit_cell_size(*ncells, len(design.initial_cell.discs))
    if plot is not None:
        from ..files import check_writable

        check_suffix("--plot", plot, (".png",), "the refinement plot (a PNG)")
        check_writable(plot, force=force)
    with progress_bar("mesh refinement") as bar:
        task = bar.add_task("refine", total=float(len(hs)))
        study = refinement_study(design, hs, cells=ncells, strain=strain, timeout_s=timeout,
                                 threads=threads, progress=lambda f: bar.update(task, completed=f))
    if plot is not None:
        from ..decks.refine import plot_study
        from ..files import write_bytes

        write_bytes(plot, plot_study(study), force=force)
    if json_out:
        return print_json(study)
    from rich.table import Table

    targets = study["targets"]
    t = Table(title=f"Mesh refinement, {design.pair} χ = {design.chi:g} unit cell {cells}")
    for col in ["h (mm)", "elements", "wall (s)"] + [f"σ(ε={e:g}) MPa" for e in targets] + [f"error at {e:g}" for e in targets]:
        t.add_column(col, justify="right")
    for lv in study["levels"]:
        t.add_row(f"{lv['mesh_mm']:g}", str(lv["elements"]), f"{lv['wall_s']:.1f}",
                  *[f"{v:.5f}" if v == v else "—" for v in lv["stress_MPa"]],
                  *[f"{v:.2%}" if v == v else "—" for v in lv["error"]])
    c = console()
    c.print(t)
    for e, r in zip(targets, study["richardson"]):
        c.print(f"Richardson estimate at ε = {e:g}: {r['value']:.5f} MPa (observed order {r['order']:.2f})"
                if r["value"] == r["value"] else f"Richardson estimate at ε = {e:g}: not available ({r['note']})")


def verify(
    target: str = typer.Argument(..., metavar="DECK | refine", help="A CalculiX deck (.inp from 'granular deck --dialect calculix'), or 'refine'."),
    design: Optional[Path] = typer.Argument(None, metavar="[DESIGN]", help="With 'refine': the design JSON file (or a specimen: its design's unit cell)."),
    timeout: float = typer.Option(1800.0, "--timeout", help="Seconds before a ccx run is stopped."),
    threads: int = typer.Option(2, "--threads", help="OMP_NUM_THREADS for ccx."),
    sizes: str = typer.Option("1.2,0.6,0.3", "--sizes", help="With 'refine': mesh sizes in mm, coarse to fine."),
    cells: str = typer.Option("1x1", "--cells", help="With 'refine': primitive cells M1xM2."),
    strain: float = typer.Option(-0.2, "--strain", help="With 'refine': final strain of each run."),
    plot: Optional[Path] = typer.Option(None, "--plot", help="With 'refine': write a PNG of σ against elements and time."),
    force: bool = typer.Option(False, "--force", help="Replace the result files (.dat, .frd, .log, .sta, .cvg, "
                               ".12d) of an earlier run beside the deck, or the --plot file."),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON document (strain, stress_MPa, converged, ...)."),
):
    """Run a deck in CalculiX (ccx) and read σ_eng(ε), P̄(ε) (or the plate force of a full
    specimen deck) and the particle centroids back.

    Examples:  granular verify cell.inp --json
               granular verify refine design.json --sizes 1.2,0.6,0.3
    """
    check_finite("--timeout", timeout, positive=True)
    if not 1 <= threads <= 256:
        raise InputError(f"--threads {threads} is out of range; valid: 1 … 256 (OMP_NUM_THREADS for ccx)")
    if target == "refine":
        if design is None:
            raise InputError("'granular verify refine' needs a DESIGN file")
        return _refine(design, sizes, cells, strain, timeout, threads, json_out, plot, force)
    if design is not None:
        raise InputError(f"unexpected argument {str(design)!r}: 'granular verify DECK' takes one deck")
    _run_deck(Path(target), timeout, threads, json_out, force)


def register(app: typer.Typer) -> None:
    app.command("verify")(verify)
