"""``granular simulate SCENE``: run the built-in quasi-static simulator on a scene."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from .common import check_suffix, console, print_json, progress_bar

__all__ = ["register"]


def simulate(
    scene_file: Path = typer.Argument(..., help="A scene document (granular scene DESIGN|SPECIMEN -o scene.json)."),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON document (effects, strain, stress_MPa, "
                                                        "transformed, order_parameter, ...)."),
    frames: Optional[Path] = typer.Option(None, "--frames", help="Write snapshots into this folder."),
    frame_format: str = typer.Option("png", "--frame-format", help="Snapshot format: png or svg."),
    animate: Optional[Path] = typer.Option(None, "--animate", help="Write an animated GIF of the snapshots."),
    force: bool = typer.Option(False, "--force", help="Replace earlier frames (the folder must hold only "
                               "frame_NNN.png/.svg files) / overwrite the GIF."),
):
    """Simulate the scene: effects used, time share of each, σ_eng(ε), pairing of the hard discs.

    Example:  granular simulate scene.json --frames frames/ --animate run.gif
    """
    from ..documents import load_document
    from ..errors import InputError
    from ..files import check_writable, write_bytes
    from ..sim import simulate as run

    if frame_format not in ("png", "svg"):
        raise InputError(f"--frame-format = {frame_format!r}; valid: png, svg")
    check_suffix("--animate", animate, (".gif",), "the animation")
    sc = load_document(scene_file, expect=("scene",))
    if animate is not None:
        check_writable(animate, force=force)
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
    if json_out:
        out = result.to_dict()
        out["frames"] = written
        out["animation"] = str(animate) if animate is not None else None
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
    step = max(1, len(result.strain) // 10)
    for k in list(range(0, len(result.strain), step)) + ([len(result.strain) - 1] if (len(result.strain) - 1) % step else []):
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


def register(app: typer.Typer) -> None:
    app.command("simulate")(simulate)
