"""``granular bench accuracy``: the accuracy-vs-time frontier a user picks a resolution from."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import typer

from ..documents import MAX_FRICTION_PASSES, MIN_STRAIN
from ..errors import InputError, SolverError
from .common import MIN_MESH_MM, PLOT_SUFFIXES, check_finite, check_suffix, console, err_console, print_json

__all__ = ["register"]

#: ``sim.accuracy.FIXTURE_LEVELS`` as ``--rings`` writes them, for the help text: importing the
#: simulator (numba, scipy) to format it cost every command, ``granular --help`` included, 0.37 s
#: of start-up (a test holds the two equal)
FIXTURE_LEVELS_TEXT = "3,4,5@0.01,5:1@0.01"

bench_app = typer.Typer(help="Benchmarks a user runs: what accuracy costs in time.", no_args_is_help=True)


@bench_app.command("accuracy")
def accuracy(
    design_file: Optional[Path] = typer.Argument(None, help="Design JSON (default: the paper's design)."),
    strain: float = typer.Option(-0.2, "--strain", help="Final strain of every run."),
    ccx_mesh: Optional[str] = typer.Option(None, "--ccx-mesh", help="CalculiX mesh sizes (mm), coarse to fine; "
                                           "'' = none (default: 1.2,0.6 for the unit cell, 2.5,1.8,1.25 for the "
                                           "specimen)."),
    specimen: bool = typer.Option(False, "--specimen", help="The design's 5×3 specimen in its fixture (the "
                                  "paper's 111 parts) instead of the periodic unit cell."),
    rings: Optional[str] = typer.Option(None, "--rings", help="With --specimen: the built-in levels, mesh rings "
                                        f"per soft piece (default {FIXTURE_LEVELS_TEXT}, without the "
                                        "friction passes when frictionless); "
                                        "R:P adds P friction passes, R@D sets the strain increment (e.g. "
                                        "4,4:1,6@0.005)."),
    mu: Optional[float] = typer.Option(None, "--mu", help="Friction, particles and walls, in both codes "
                                       "(default: 0 for the unit cell, the paper's 0.1 for the specimen)."),
    ccx_jitter: Optional[float] = typer.Option(None, "--ccx-jitter", help="With --specimen: CalculiX's full parts "
                                               "moved by a seeded rigid jitter of this std, mm — the size of the built-in "
                                               "scene's perturbation, not its draws (default 1e-3; 0 = the exact "
                                               "layout)."),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Draw error against wall time (.png/.svg/.pdf)."),
    force: bool = typer.Option(False, "--force", help="Overwrite the plot file."),
    db: Optional[str] = typer.Option(None, "--db", help="Materials database file."),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON document."),
):
    """Run the simulator at increasing resolution and CalculiX at each mesh level; print each
    level's σ_eng error against the finest CalculiX run, and its wall time.

    The unit cell takes seconds to minutes; the specimen (--specimen) about five minutes per CalculiX level and up to a few minutes per built-in level.  Errors are measured over the reference's increments in [strain, 0) — for the specimen those after CalculiX's holding step.

    Example:  granular bench accuracy --ccx-mesh 1.2,0.6 --plot frontier.png
              granular bench accuracy --specimen --plot specimen-frontier.png
    """
    import time

    from ..documents import load_document
    from ..files import check_writable
    from ..geometry.design import make_design
    from ..materials import read_db, soft_and_hard
    from ..sim.accuracy import Level, relative_rms, run_fixture_levels, run_levels

    check_finite("--strain", strain)
    if not MIN_STRAIN <= strain < 0:
        raise InputError(f"--strain = {strain:g} must be a compression in [{MIN_STRAIN:g}, 0)")
    if mu is not None:
        from ..sim.scene import check_friction

        check_friction(mu, "--mu")
    mu = (0.1 if specimen else 0.0) if mu is None else mu
    if plot is not None:
        check_suffix("--plot", plot, PLOT_SUFFIXES, "a plot")    # before minutes of runs
        check_writable(plot, force=force)
    if ccx_mesh is None:
        ccx_mesh = "2.5,1.8,1.25" if specimen else "1.2,0.6"
    items = [s.strip() for s in ccx_mesh.split(",")] if ccx_mesh.strip() else []     # '' = no CalculiX level
    try:
        sizes = [float(s) for s in items]
    except ValueError:
        raise InputError(f"--ccx-mesh {ccx_mesh!r} is not a comma-separated list of sizes in mm "
                         f"(valid: e.g. 1.2,0.6, each {MIN_MESH_MM:g} mm or more; '' for none)") from None
    if not all(math.isfinite(h) and h >= MIN_MESH_MM for h in sizes):
        raise InputError(f"--ccx-mesh {ccx_mesh!r}: valid: sizes of {MIN_MESH_MM:g} mm or more (paper: 0.3), "
                         "comma-separated; '' for none")
    if rings is not None and not specimen:
        raise InputError(f"--rings {rings!r} is for --specimen; the unit cell's levels are sim/accuracy.py's LEVELS")
    if ccx_jitter is not None and not specimen:
        raise InputError(f"--ccx-jitter {ccx_jitter:g} is for --specimen; the unit cell's deck is the exact cell")
    if ccx_jitter is not None:
        from ..fabrication import check_jitter

        check_jitter(ccx_jitter, "--ccx-jitter")
    rings = default_fixture_levels(mu) if rings is None else rings
    ring_levels = parse_fixture_levels(rings, mu) if specimen else []
    d = load_document(design_file, expect=("design",)) if design_file else make_design()
    mats = read_db(db)
    soft, hard = soft_and_hard(d.soft_material, d.hard_material, mats)
    say = err_console()
    spec = None
    if specimen:
        from ..documents import Scene
        from ..fabrication import make_specimen, perturbed_specimen

        spec = make_specimen(d, (5, 3))
        jitter = Scene.model_fields["perturbation_mm"].default if ccx_jitter is None else ccx_jitter
        ccx_spec = perturbed_specimen(spec, jitter, seed=Scene.model_fields["seed"].default)   # InputError if bad
    levels: list[Level] = []
    failed: list[dict] = []               # CalculiX levels that produced no result
    for h in sizes:
        from ..decks import find_ccx, run_full_specimen, run_unit_cell

        if find_ccx() is None:
            raise InputError("--ccx-mesh needs CalculiX (ccx) on PATH; install calculix-ccx or pass --ccx-mesh ''")
        say.print(f"CalculiX {'specimen' if specimen else 'unit cell'}, mesh {h:g} mm …")
        t = time.perf_counter()
        if specimen:
            r = run_full_specimen(ccx_spec, mesh_mm=h, strain=strain, mu=mu, mu_wall=mu)
            keep = r.released                              # the specimen's own response, after the hold
            e, sig = r.strain[keep], r.stress_MPa[keep]
        else:
            r = run_unit_cell(d, mesh_mm=h, strain=strain, mu=mu)
            e, sig = r.strain, r.stress_MPa
        if not len(e):
            # left out, said; the run fails only if no level is left (below)
            failed.append({"name": f"CalculiX {h:g} mm", "message": f"reached no increment"
                           f"{' past its holding step' if specimen else ''} ({r.message})"})
            say.print(f"[yellow]{failed[-1]['name']} {failed[-1]['message']}: left out of the frontier[/yellow]")
            continue
        levels.append(Level(f"CalculiX {h:g} mm", "calculix", time.perf_counter() - t, 0, e, sig,
                            converged=bool(r.converged)))
    if failed and not levels:
        raise SolverError("no CalculiX level finished: " + "; ".join(f"{f['name']} {f['message']}" for f in failed)
                          + "; try other --ccx-mesh sizes")
    report = lambda lv: say.print(f"{lv.name}: {lv.wall_s:.2f} s")  # noqa: E731
    if specimen:
        levels += run_fixture_levels(spec, soft, hard, strain=strain, mu=mu, levels=ring_levels, on_level=report)
    else:
        levels += run_levels(d, soft, hard, strain=strain, mu=mu, on_level=report)
    ref = next((lv for lv in reversed(levels) if lv.engine == "calculix"), levels[-1])
    rows = []
    for lv in levels:
        # over the strains both curves reached: a run that stopped early (CalculiX's cut-backs) is
        # compared where it has results, not held flat beyond them; the range is in the output
        lo = max(strain, float(ref.strain.min()), float(lv.strain.min()))
        err = relative_rms(lv.strain, lv.stress_MPa, ref.strain, ref.stress_MPa, lo=lo)
        rows.append({**lv.to_dict(), "error": err if lv is not ref else 0.0, "reference": lv is ref,
                     "compared_over": [lo, 0.0]})
    out = {"reference": ref.name, "strain": strain, "model": "specimen" if specimen else "unit cell", "mu": mu,
           **({"ccx_jitter_mm": jitter} if specimen and sizes else {}),
           "levels": rows, "failed_levels": failed,
           "error_measure": "RMS of σ_eng differences over the reference's increments in [lo, 0), lo the "
                            "most compressed strain both runs reached (≥ strain), / RMS of the reference there"}
    if plot is not None:
        plot_frontier(rows, plot, force=force)
        out["plot"] = str(plot)
    if json_out:
        return print_json(out)
    from rich.table import Table

    what = "the 5×3 specimen in its fixture" if specimen else "the unit cell"
    if specimen and sizes:
        what += f", CalculiX's parts jittered by {jitter:g} mm" if jitter else ", CalculiX's exact layout"
    t = Table(title=f"Accuracy vs time, {d.pair} χ = {d.chi:g}, {what}, μ = {mu:g}, to ε = {strain:g} "
                    f"(reference: {ref.name})")
    for col in ("level", "dof", "wall time (s)", "error", "reached ε"):
        t.add_column(col)
    for r in rows:
        t.add_row(r["name"], str(r["dof"] or "—"), f"{r['wall_s']:.2f}",
                  "reference" if r["reference"] else f"{100 * r['error']:.1f} %",
                  f"{min(r['strain']):.3f}" + ("" if r["converged"] else
                                               " (stopped)" if r["engine"] == "calculix" else " (not all converged)"))
    console().print(t)
    for f in failed:
        console().print(f"not in the frontier: {f['name']} {f['message']}")


def plot_frontier(rows: list[dict], path: Path, *, force: bool = False) -> None:
    """Error against wall time per engine (log–log), each level labelled, the reference as a
    dashed line at its wall time; ``rows`` as in ``granular bench accuracy --json``'s levels."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..figures import save_figure

    ref = next(r for r in rows if r["reference"])
    fig, ax = plt.subplots(figsize=(6, 4))
    for eng, mk in (("builtin", "o"), ("calculix", "s")):
        sel = [r for r in rows if r["engine"] == eng and not r["reference"]]
        ax.loglog([r["wall_s"] for r in sel], [max(r["error"], 1e-4) for r in sel], mk + "-", label=eng)
        for r in sel:
            ax.annotate(r["name"].replace("built-in ", ""), (r["wall_s"], max(r["error"], 1e-4)), fontsize=6)
    ax.axvline(ref["wall_s"], ls="--", lw=0.8, color="0.4", label=f"reference: {ref['name']}")
    ax.set_xlabel("wall time (s)")
    ax.set_ylabel(f"relative RMS error of σ_eng vs {ref['name']}")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, force=force)


def register(app: typer.Typer) -> None:
    app.add_typer(bench_app, name="bench")


#: the smallest strain increment a ``--rings`` level may ask for: 0.0005 is 400 increments to −0.2,
#: already hours at 6 rings (the fine level is 0.01, the fourteenth session's 0.005)
MIN_LEVEL_D_STRAIN = 0.0005


def default_fixture_levels(mu: float) -> str:
    """``--rings`` when not given: ``FIXTURE_LEVELS`` written out — without their friction passes
    when μ = 0 (nothing to re-solve; a level that then repeats another is dropped)."""
    from ..sim.accuracy import FIXTURE_LEVELS, fixture_level, fixture_level_text

    levels = [fixture_level(lv) for lv in FIXTURE_LEVELS]
    if mu == 0:
        levels = [(r, 0, d) for r, _, d in levels]
    return ",".join(dict.fromkeys(fixture_level_text(lv) for lv in levels))


def parse_fixture_levels(text: str, mu: float) -> list:
    """``--rings`` of ``bench accuracy --specimen``: "3,4,4:1,6@0.005" -> [3, 4, (4, 1), (6, 0, 0.005)] —
    rings, (rings, friction passes), or (rings, passes, Δε) (``sim.accuracy.fixture_level``);
    InputError naming the option otherwise."""
    valid = (f"each level R[:P][@D]: 2 … 16 rings, 0 … {MAX_FRICTION_PASSES} friction passes after a ':', "
             f"a strain increment {MIN_LEVEL_D_STRAIN:g} ≤ D ≤ 0.1 after an '@'")
    levels = []
    for item in (r.strip() for r in text.split(",")):
        if not item:
            raise InputError(f"--rings {text!r} has an empty level; valid: {valid}")
        head, at, step = item.partition("@")
        try:
            lv = [int(v) for v in head.split(":")]
            d = float(step) if at else None
        except ValueError:
            raise InputError(f"--rings {text!r}: level {item!r} is not R[:P][@D]; valid: {valid}") from None
        if not (len(lv) in (1, 2) and 2 <= lv[0] <= 16 and (len(lv) == 1 or 0 <= lv[1] <= MAX_FRICTION_PASSES)
                and (d is None or (math.isfinite(d) and MIN_LEVEL_D_STRAIN <= d <= 0.1))):
            raise InputError(f"--rings {text!r}: level {item!r} is out of range; valid: {valid}")
        levels.append((lv[0], lv[1] if len(lv) == 2 else 0, d))
    if not levels:
        raise InputError(f"--rings {text!r} names no level; valid: {valid}")
    if mu == 0 and any(p for _, p, _ in levels):
        raise InputError(f"--rings {text!r}: friction passes need friction; valid: --mu > 0 or no ':P'")
    # the plain forms stay plain: "4:0" is level 4, "4:1" is (4, 1)
    return [r if not p and d is None else (r, p) if d is None else (r, p, d) for r, p, d in levels]
