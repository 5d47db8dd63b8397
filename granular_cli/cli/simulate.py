"""``granular simulate SCENE``: run the built-in quasi-static simulator on a scene."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from .common import PLOT_SUFFIXES, check_suffix, console, print_json, progress_bar

__all__ = ["register"]


def simulate(
    scene_file: Path = typer.Argument(..., help="A scene document (granular scene DESIGN|SPECIMEN -o scene.json)."),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON document (effects, strain, stress_MPa, "
                                                        "transformed, order_parameter, ...)."),
    frames: Optional[Path] = typer.Option(None, "--frames", help="Write snapshots into this folder."),
    frame_format: str = typer.Option("png", "--frame-format", help="Snapshot format: png or svg."),
    animate: Optional[Path] = typer.Option(None, "--animate", help="Write an animated GIF of the snapshots."),
    seeds: Optional[str] = typer.Option(None, "--seeds", help="Run the scene once per seed, as granular scene "
                                        "--seed N writes it (the jitter's and the imperfections' seeds), e.g. 0-7 "
                                        "or 0,3,5: the median σ_eng(ε), the seeds' range and each seed's figures."),
    workers: Optional[int] = typer.Option(None, "--workers", help="With --seeds: processes at a time "
                                          "(default: one per core)."),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Draw σ_eng(ε) (with --seeds: every seed, the "
                                        "median and the range) into a .png/.svg/.pdf."),
    force: bool = typer.Option(False, "--force", help="Replace earlier frames (the folder must hold only "
                               "frame_NNN.png/.svg files) / overwrite the GIF or the plot."),
):
    """Simulate the scene: effects used, time share of each, σ_eng(ε), pairing of the hard discs.

    Examples:  granular simulate scene.json --frames frames/ --animate run.gif
               granular simulate scene.json --seeds 0-7 --plot seeds.png
    """
    from ..documents import load_document
    from ..errors import InputError
    from ..files import check_writable, write_bytes
    from ..sim import simulate as run

    if frame_format not in ("png", "svg"):
        raise InputError(f"--frame-format = {frame_format!r}; valid: png, svg")
    check_suffix("--animate", animate, (".gif",), "the animation")
    check_suffix("--plot", plot, PLOT_SUFFIXES, "a plot")
    seed_list = None
    if seeds is not None:
        from ..sim.ensemble import parse_seeds

        seed_list = parse_seeds(seeds)
        if frames is not None or animate is not None:
            raise InputError("--seeds runs the scene once per seed and keeps no snapshots; valid: --frames or "
                             "--animate on one run (granular scene --seed N), --seeds without them")
    if workers is not None:
        from ..sim.ensemble import MAX_WORKERS

        if seed_list is None:
            raise InputError(f"--workers = {workers} runs the seeds of --seeds side by side; valid: with --seeds")
        if not 1 <= workers <= MAX_WORKERS:
            raise InputError(f"--workers = {workers}; valid: 1 … {MAX_WORKERS} processes")
    sc = load_document(scene_file, expect=("scene",))
    if plot is not None:
        check_writable(plot, force=force)
    if animate is not None:
        check_writable(animate, force=force)
    if seed_list is not None:
        return _seeds(sc, scene_file, seed_list, workers, plot, force, json_out)
    if frames is not None:
        from ..sim.snapshots import check_frames

        check_frames(frames, force=force)   # before the run: earlier frames need --force, foreign files refuse it
    with progress_bar(f"simulate {scene_file.name}", detail=True) as bar:
        task = bar.add_task("", total=1.0)
        result = run(sc, progress=lambda f, text: bar.update(task, completed=f, description=text))
    written = []
    if animate is not None:
        import io

        from PIL import Image

        from ..sim.snapshots import snapshot_png

        images = [Image.open(io.BytesIO(snapshot_png(result, i))).convert("P", palette=Image.ADAPTIVE)
                  for i in range(len(result.frames))]
        buf = io.BytesIO()
        images[0].save(buf, format="GIF", save_all=True, append_images=images[1:], duration=400, loop=0)
        write_bytes(animate, buf.getvalue(), force=force)
    if frames is not None:
        from ..sim.snapshots import write_frames

        written = [str(p) for p in write_frames(result, frames, frame_format, force=force)]
    if plot is not None:
        from ..figures import save_figure
        from ..sim.ensemble import ensemble_figure, from_result

        save_figure(ensemble_figure(from_result(result)), plot, force=force)
    if json_out:
        out = result.to_dict()
        out["frames"] = written
        out["animation"] = str(animate) if animate is not None else None
        out["plot"] = str(plot) if plot is not None else None
        return print_json(out)
    from rich.table import Table

    c = console()
    passes = sc.resolution.friction_passes       # > 0 only with friction (derive_effects refuses it otherwise)
    samples = sc.resolution.contact_samples
    notes = ([f"friction lagged from each increment's end: {passes} pass{'es' if passes > 1 else ''}"] if passes else [])
    if samples and "rigid-hard" in result.effects:
        notes.append(f"contact: {samples} arc sample{'s' if samples > 1 else ''} per soft boundary segment")
    c.print(f"effects: {', '.join(result.effects)}" + (f" ({'; '.join(notes)})" if notes else ""))
    t = Table(title="time share per effect")
    t.add_column("effect")
    t.add_column("share", justify="right")
    for k, v in result.time_shares().items():
        t.add_row(k, f"{100 * v:.1f} %")
    c.print(t)
    t = Table(title=f"σ_eng(ε) — {result.n_dof} dof, {result.wall_time_s:.2f} s")
    for col in ("ε", "σ_eng (MPa)", "dimer fraction", "min hard gap (mm)", "converged"):
        t.add_column(col, justify="right")
    for k in _shown_rows(len(result.strain)):
        t.add_row(f"{result.strain[k]:.3f}", f"{result.stress_MPa[k]:.4f}", f"{result.order_parameter[k]:.2f}",
                  f"{result.min_hard_gap_mm[k]:.4f}", "yes" if result.converged[k] else "NO")
    c.print(t)
    if result.compiled:
        c.print("this run compiled the simulator's kernels (numba), seconds of its time: later runs load them "
                "from the cache beside the package and are faster")
    if sc.geometry == "fixture":
        c.print("fixture: σ_eng = plate force per mm of thickness / W0 (= F / (W0·T0)), ε = plate displacement / H0; "
                "pairing over all hard discs, pattern match over the interior ones")
        from ..sim.accuracy import fixture_level_trust

        other = " and ".join(w for w, on in (("arc contact samples", sc.resolution.contact_samples),
                                              ("meshed hard discs", "deformable-hard" in result.effects)) if on)
        c.print(fixture_level_trust(sc.resolution.rings, sc.loading.d_strain, sc.resolution.friction_passes, other)
                + f"; the path branches with the seed (this run: {sc.seed}; rerun with granular scene --seed N)")
    if "deformable-hard" in result.effects:
        c.print("meshed hard discs (deformable-hard): pairing and the min hard gap read their centre nodes and "
                "undeformed radii — a gap below 0 is their flattening where they press together")
    touch = result.first_touch_strain()
    c.print(f"first hard–hard touch: {'none' if touch is None else f'ε = {touch:.3f}'};  "
            f"transformed: {'yes' if result.transformed else 'no'}")
    for w in result.warnings:
        c.print(f"[yellow]warning:[/] {w}")
    if written:
        c.print(f"{len(written)} frames -> {frames}")
    if animate is not None:
        c.print(f"animation ({len(result.frames)} frames) -> {animate}")
    if plot is not None:
        c.print(f"σ_eng(ε) -> {plot}")


def _shown_rows(n: int) -> list[int]:
    """The increments a σ_eng(ε) table shows: about ten, evenly, and always the last."""
    step = max(1, n // 10)
    return list(range(0, n, step)) + ([n - 1] if (n - 1) % step else [])


def _seeds(sc, scene_file: Path, seeds: list[int], workers, plot, force: bool, json_out: bool):
    """``--seeds``: the scene once per seed; the median σ_eng(ε), the range, each seed's figures."""
    from ..sim.ensemble import default_workers, ensemble_figure, run_seeds

    n = default_workers(len(seeds)) if workers is None else workers
    with progress_bar(f"simulate {scene_file.name}, {len(seeds)} seeds", detail=True) as bar:
        task = bar.add_task("", total=1.0)
        ens = run_seeds(sc, seeds, workers=n, progress=lambda f, text: bar.update(task, completed=f, description=text))
    if plot is not None:
        from ..figures import save_figure

        save_figure(ensemble_figure(ens), plot, force=force)
    if json_out:
        return print_json({**ens.to_dict(), "plot": str(plot) if plot is not None else None})
    from rich.table import Table

    c = console()
    c.print(f"effects: {', '.join(ens.effects)}; {len(seeds)} seeds, {ens.workers} at a time, "
            f"{ens.wall_time_s:.1f} s in all")
    t = Table(title=f"σ_eng(ε) over seeds {', '.join(map(str, seeds))} — {ens.n_dof} dof (MPa)")
    for col in ("ε", "median", "least compressive", "most compressive"):
        t.add_column(col, justify="right")
    for k in _shown_rows(len(ens.strain)):
        t.add_row(f"{ens.strain[k]:.3f}", f"{ens.median[k]:.4f}", f"{ens.low[k]:.4f}", f"{ens.high[k]:.4f}")
    c.print(t)
    t = Table(title="each seed")
    for col in ("seed", f"σ_eng at ε = {ens.strain[ens.peak]:.3f}", "Newton iterations", "converged", "transformed",
                "run (s)"):
        t.add_column(col, justify="right")
    for k, s in enumerate(ens.seeds):
        t.add_row(str(s), f"{ens.stress_MPa[k, ens.peak]:.4f}", str(ens.iterations[k]), "yes" if ens.converged[k] else "NO",
                  "yes" if ens.transformed[k] else "no", f"{ens.seed_wall_s[k]:.2f}")
    c.print(t)
    spread = ens.spread()
    if spread == spread:                       # not NaN
        c.print(f"the seeds' range at ε = {ens.strain[ens.peak]:.3f}: {100 * spread:.1f} % of the median's magnitude")
    if not ens.converged.all():
        bad = [str(s) for s, ok in zip(ens.seeds, ens.converged) if not ok]
        c.print(f"[yellow]warning:[/] seed{'s' if len(bad) > 1 else ''} {', '.join(bad)}: an increment did not "
                "converge (granular scene --seed N and granular simulate show which)")
    if plot is not None:
        c.print(f"σ_eng(ε) of every seed -> {plot}")


def register(app: typer.Typer) -> None:
    app.command("simulate")(simulate)
