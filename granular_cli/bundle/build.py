"""Run the chain into a staging folder, then move it into place (nothing partial is left).

Stages are small functions ``stage(ctx) -> [(relative path, description)]`` that write
into ``ctx.root`` and record what they learnt in ``ctx.summary``; ``build_package``
runs them in order and reports progress through a callback.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

__all__ = ["MakeOptions", "Context", "build_package", "check_output", "STAGES"]


@dataclass(frozen=True)
class MakeOptions:
    """What ``granular make`` builds (defaults: the paper's specimen)."""

    pair: str = "P8'->P7'"
    chi: float = 0.4
    radius_mm: float = 6.0
    thickness_mm: float = 6.5
    strain: float = -0.20
    cells: tuple[int, int] | None = None
    width_mm: float | None = None
    height_mm: float | None = None
    soft: str = "DM60"
    hard: str = "VeroWhite"
    mesh_mm: float = 1.0
    simulate: bool = True
    db: str | None = None


@dataclass
class Context:
    options: MakeOptions
    root: Path
    summary: dict = field(default_factory=dict)
    objects: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)

    def write_text(self, rel: str, text: str) -> None:
        p = self.root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text, encoding="utf-8")

    def write_bytes(self, rel: str, data: bytes) -> None:
        p = self.root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(data)


def _stage_design(ctx: Context):
    from ..geometry.design import make_design
    from ..materials import read_db, soft_and_hard

    o = ctx.options
    db = read_db(o.db)
    soft, hard = soft_and_hard(o.soft, o.hard, db)  # unknown or swapped names fail here, before any work
    d = make_design(o.pair, o.chi, radius_mm=o.radius_mm, thickness_mm=o.thickness_mm, strain=o.strain,
                    soft=soft.name, hard=hard.name)
    ctx.objects.update(design=d, soft=soft, hard=hard, db=db)
    ctx.summary["design"] = {
        "pair": d.pair, "group": d.group, "chi": d.chi, "radius_mm": d.radius_mm,
        "small_radius_mm": d.small_radius_mm, "thickness_mm": d.thickness_mm, "theta_deg": d.theta_deg,
        "stretches": list(d.stretches), "det_F": d.det_F, "rotation_deg": d.rotation_deg,
        "F_bar": [list(r) for r in d.F_bar], "F_app": [list(r) for r in d.F_app], "strain": d.strain,
        "density_initial": d.density_initial, "density_final": d.density_final,
        "density_window": [list(w) for w in d.density_window],
        "paper_window": list(d.paper_window) if d.paper_window else None,
        "soft_material": d.soft_material, "hard_material": d.hard_material, "warnings": list(d.warnings),
    }
    ctx.summary["materials"] = {
        "soft": soft.model_dump(mode="json"), "hard": hard.model_dump(mode="json"),
    }
    ctx.write_text("design.json", d.to_json() + "\n")
    return [("design.json", "design document: pair, χ, θ, F̄, F̄app (granular design)")]


def _stage_plots(ctx: Context):
    from ..figures import density_figure, figure_bytes, theta_figure

    d = ctx.objects["design"]
    out = []
    for name, fig, what in (
        ("density", density_figure(d.group, mark_chi=d.chi), "ψ(χ) of the group's families (cf. paper Fig. 5)"),
        ("theta", theta_figure(None, mark=(d.pair, d.chi)), "θ(χ) per pair with windows (cf. paper Fig. 6)"),
    ):
        for fmt in ("png", "svg"):
            ctx.write_bytes(f"plots/{name}.{fmt}", figure_bytes(fig, fmt, dpi=130))
            out.append((f"plots/{name}.{fmt}", what))
    return out


def _stage_report(ctx: Context):
    from .report import render_html, render_markdown

    ctx.write_text("report.md", render_markdown(ctx))
    ctx.write_text("report.html", render_html(ctx))
    return [("report.md", "report (Markdown)"), ("report.html", "report (self-contained HTML)")]


from .stages import stage_decks, stage_fixture, stage_print, stage_simulation, stage_specimen  # noqa: E402

#: (name, function, what the progress display says), in order.
STAGES: list[tuple[str, Callable[[Context], list], str]] = [
    ("design", _stage_design, "pair check, θ, design"),
    ("plots", _stage_plots, "ψ(χ) and θ(χ) plots"),
    ("specimen", stage_specimen, "specimen layout, trimming, preview"),
    ("print", stage_print, "STL print sets and build plates"),
    ("fixture", stage_fixture, "DXF fixture drawing"),
    ("decks", stage_decks, "ABAQUS / CalculiX / gmsh decks"),
    ("simulation", stage_simulation, "quick built-in simulation"),
]
REPORT_STAGE = ("report", _stage_report, "report")


def check_output(out: Path, force: bool) -> Path:
    """Refuse before any work: ``out`` must be missing or empty, or (``--force``) hold nothing but
    an earlier ``granular make`` package (every file in its checksummed manifest.json)."""
    from .folder import check_target, make_manifest_files

    return check_target(out, force=force, reader=make_manifest_files, writer="granular make")


def build_package(options: MakeOptions, out: Path, *, force: bool = False,
                  on_stage: Callable[[str, str], None] | None = None,
                  stages: list | None = None) -> dict:
    """Build everything into ``out``; returns the summary (design, parts, files, timings)."""
    from .folder import make_manifest_files, new_staging, put_in_place, remove_staging

    out = Path(out)
    target = check_output(out, force)
    staging = new_staging(target)
    ctx = Context(options, staging)
    artifacts: list[tuple[str, str]] = []
    try:
        chosen = [s for s in (stages or STAGES) if options.simulate or s[0] != "simulation"]
        for name, fn, label in chosen + [REPORT_STAGE]:
            if on_stage:
                on_stage(name, label)
            t0 = time.perf_counter()
            ctx.objects["artifacts"] = artifacts  # the report lists what came before it
            artifacts += fn(ctx)
            ctx.timings[name] = time.perf_counter() - t0
        from .manifest import manifest

        files = manifest(staging, artifacts)
        ctx.summary["files"] = files
        ctx.summary["timings_s"] = ctx.timings
        (staging / "manifest.json").write_text(json.dumps({"files": files}, indent=2) + "\n")
        ctx.summary["files"].append({"file": "manifest.json", "what": "this list with SHA-256 checksums"})
        put_in_place(staging, target, force=force, reader=make_manifest_files, writer="granular make",
                     shown=str(out))
    except BaseException:
        remove_staging(staging)
        raise
    ctx.summary["output"] = str(out)
    return ctx.summary
