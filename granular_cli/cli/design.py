"""``granular pairs | theta | window | design``: paper §4 as commands."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from .common import PLOT_SUFFIXES, check_finite, check_ratio, check_suffix, console, err_console, print_json

__all__ = ["register"]

_JSON = typer.Option(False, "--json", help="Print one JSON document instead of a table.")


def pairs(
    group: str = typer.Option("1:2", "--group", "-g", help="Particle-ratio group, e.g. 1:2."),
    chi: Optional[float] = typer.Option(None, "--chi", help="Only pairs density-feasible at this χ."),
    json_out: bool = _JSON,
):
    """Transformation pairs of a group: compaction must raise the packing density.

    Example:  granular pairs --group 1:2 --chi 0.4
    """
    from ..geometry.pairs import pairs_in_group

    if chi is not None:
        check_ratio(chi)
    found = [p for p in pairs_in_group(group) if chi is None or p.feasible(chi)]
    rows = [p.to_dict() for p in found]
    if json_out:
        return print_json(rows)
    from rich.table import Table

    t = Table(title=f"Transformation pairs of group {group}" + (f" feasible at χ = {chi:g}" if chi else ""))
    for col in ("pair", "density window (ψ_final > ψ_initial)", "paper FE window"):
        t.add_column(col)
    for r in rows:
        win = ", ".join(f"{a:.4f}–{b:.4f}" for a, b in r["density_window"])
        pw = f"{r['paper_window'][0]}–{r['paper_window'][1]}" if r["paper_window"] else "—"
        t.add_row(r["pair"], win, pw)
    c = console()
    c.print(t if rows else f"no pair of group {group} is density-feasible" + (f" at χ = {chi:g}" if chi else ""))


def theta(
    pair: str = typer.Argument(..., help="Pair, e.g. \"P8'->P7'\" or P8p-P7p."),
    chi: float = typer.Option(..., "--chi", help="Radius ratio χ = r/R."),
    alternatives: int = typer.Option(0, "--alternatives", "-a", help="Also list this many other correspondences."),
    json_out: bool = _JSON,
):
    """Loading angle θ from rigid-body rearrangement (eq. 4 + polar decomposition).

    Example:  granular theta P8p-P7p --chi 0.4
    """
    from ..geometry.design import cell_multiples, theta_of
    from ..geometry.loading import correspondences

    check_finite("χ", chi, positive=True, valid="0 < χ ≤ 1")
    if alternatives < 0:
        from ..errors import InputError

        raise InputError(f"--alternatives = {alternatives}: how many other correspondences to list; valid: 0 or more")
    p, ci, cf, r = theta_of(pair, chi)
    out = {"pair": p.name, "chi": chi, **r.to_dict(),
           "branches": {"initial": p.initial.branch(chi).name, "final": p.final.branch(chi).name}}
    if alternatives:
        mi, mf = cell_multiples(ci, cf)
        out["alternatives"] = [a.to_dict() for a in correspondences(ci.lattice, cf.lattice, multiple=mi,
                                                                    final_multiple=mf)[1:alternatives + 1]]
    warn = None
    if r.theta_deg is None:
        warn = f"θ is undefined at χ = {chi:g}: Ū is the identity (the lattices coincide)"
    elif r.ill_conditioned:
        warn = f"θ is ill-conditioned at χ = {chi:g}: the principal stretches are nearly equal"
    if warn:
        out["warning"] = warn
        err_console().print(f"warning: {warn}")
    if json_out:
        return print_json(out)
    c = console()
    th = "undefined" if r.theta_deg is None else f"{r.theta_deg:.4f}°"
    c.print(f"[bold]{p.name}[/] at χ = {chi:g} ({out['branches']['initial']} → {out['branches']['final']})")
    c.print(f"  θ (compressive direction from horizontal) = [bold]{th}[/]")
    c.print(f"  principal stretches λ = {r.stretches[0]:.6f} (compressive), {r.stretches[1]:.6f}")
    c.print(f"  det F̄ = {r.det_F:.6f}   rotation of R̄ = {r.rotation_deg:.4f}°")
    c.print(f"  F̄ = {r.F.round(6).tolist()}   correspondence M = {r.M.astype(int).tolist()}")
    for a in out.get("alternatives", []):
        t = "undef" if a["theta_deg"] is None else f"{a['theta_deg']:.3f}°"
        c.print(f"  alt M = {a['correspondence']}: θ = {t}, strain {a['strain']:.4f}, rotation {a['rotation_deg']:.2f}°")


#: θ samples over a density window at most: each is a design solve; beyond it the plot is no finer
#: (1e5 took minutes, and a 20-digit count raised out of numpy)
MAX_SAMPLES = 1000


def window(
    pair: str = typer.Argument(..., help="Pair, e.g. P8p-P7p."),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Draw θ(χ) with the windows (.png/.svg/.pdf)."),
    density_plot: Optional[Path] = typer.Option(None, "--density-plot", help="Draw ψ(χ) of the group (.png/.svg/.pdf)."),
    samples: int = typer.Option(25, "--samples", help="θ samples over the density window."),
    simulated: Optional[Path] = typer.Option(None, "--simulated", help="Sweep results CSV: show the simulated window."),
    order_plot: Optional[Path] = typer.Option(None, "--order-plot", help="With --simulated: draw the order parameter over χ."),
    force: bool = typer.Option(False, "--force", help="Overwrite existing plot files."),
    json_out: bool = _JSON,
):
    """χ windows of a pair: density-feasible (computed) beside the paper's FE window, θ over it.

    Example:  granular window P8p-P7p --plot theta.png
    """
    import numpy as np

    from ..errors import InputError
    from ..files import check_writable
    from ..geometry.design import theta_of
    from ..geometry.pairs import PAPER_SOURCE, get_pair

    p = get_pair(pair)
    if order_plot is not None and simulated is None:
        raise InputError(f"--order-plot {str(order_plot)!r} draws the order parameter of a sweep over χ; "
                         "valid with --simulated RESULTS.csv (from granular sweep)")
    if not 3 <= samples <= MAX_SAMPLES:
        raise InputError(f"--samples = {samples}: θ is sampled inside the density window, ends excluded; "
                         f"valid: 3 … {MAX_SAMPLES} (default 25)")
    plots = [(name, f) for name, f in (("--plot", plot), ("--density-plot", density_plot),
                                       ("--order-plot", order_plot)) if f is not None]
    for i, (name, f) in enumerate(plots):
        # all checked before any is drawn: a bad one must not leave the others written
        check_suffix(name, f, PLOT_SUFFIXES, "a plot")
        check_writable(f, force=force)
        same = next((n for n, g in plots[:i] if Path(g).resolve() == Path(f).resolve()), None)
        if same is not None:
            raise InputError(f"{same} and {name} both name {str(f)!r}; valid: a file of its own for each plot")
    thetas = []
    for lo, hi in p.density_window:
        for c in np.linspace(lo, hi, samples)[1:-1] if samples > 2 else []:
            t = theta_of(p.name, float(c))[3].theta_deg
            thetas.append({"chi": float(c), "theta_deg": t})
    out = {"pair": p.name, "density_window": [list(w) for w in p.density_window],
           "paper_window": list(p.paper_window) if p.paper_window else None,
           "paper_source": PAPER_SOURCE, "simulated_window": None, "theta": thetas}
    if simulated is not None:
        from ..sweep import ResultsFile, simulated_windows

        if not simulated.exists():
            raise InputError(f"--simulated {str(simulated)!r} does not exist (a CSV written by granular sweep)")
        wins, pts = simulated_windows(ResultsFile(simulated).rows(), p.name, where=f"--simulated {str(simulated)!r}")
        out["simulated_window"] = [list(w) for w in wins]
        out["simulated_points"] = pts
        out["simulated_criterion"] = ("transformed = pattern match s ≥ 0.5 at the largest strain (and the target's "
                                      "hard partners where it has any); window = maximal run of consecutive "
                                      "χ that transformed")
        if order_plot is not None:
            from ..figures import save_figure
            from ..figures.windows import order_figure

            save_figure(order_figure(p, pts, wins), order_plot, force=force)
            out["order_plot"] = str(order_plot)
    if plot is not None:
        from ..figures import save_figure, theta_figure

        save_figure(theta_figure([p.name]), plot, force=force)
        out["plot"] = str(plot)
    if density_plot is not None:
        from ..figures import density_figure, save_figure

        save_figure(density_figure(p.initial.ratio), density_plot, force=force)
        out["density_plot"] = str(density_plot)
    if json_out:
        return print_json(out)
    c = console()
    c.print(f"[bold]{p.name}[/]  density window: "
            + ", ".join(f"{a:.4f}–{b:.4f}" for a, b in p.density_window)
            + (f"   paper FE window: {p.paper_window[0]}–{p.paper_window[1]} ({PAPER_SOURCE})" if p.paper_window else ""))
    if out["simulated_window"] is None:
        c.print("  simulated window: not computed (run granular sweep, then --simulated RESULTS.csv)")
    else:
        sw = ", ".join(f"{a:.4f}–{b:.4f}" for a, b in out["simulated_window"]) or "none (no case transformed)"
        c.print(f"  simulated window: {sw}  ({len(out['simulated_points'])} cases; {out['simulated_criterion']})")
    ths = [t["theta_deg"] for t in thetas if t["theta_deg"] is not None]
    if ths:
        span = f"{min(ths):.2f}°" if max(ths) - min(ths) < 0.005 else f"{min(ths):.2f}° … {max(ths):.2f}°"
        c.print(f"  θ inside the density window ({len(ths)} χ samples, its ends excluded): {span}")
    for key in ("plot", "density_plot", "order_plot"):
        if key in out:
            c.print(f"  wrote {out[key]}")


def design(
    pair: str = typer.Argument("P8'->P7'", help="Pair, e.g. P8p-P7p (default: the paper's)."),
    chi: float = typer.Option(0.4, "--chi", help="Radius ratio χ = r/R."),
    radius: float = typer.Option(6.0, "--radius", "-R", help="Large (soft) radius R, mm (0.1–1000)."),
    thickness: float = typer.Option(6.5, "--thickness", "-T", help="Cylinder length T, mm (0.1–1000)."),
    strain: float = typer.Option(-0.20, "--strain", help="Target engineering strain along θ (negative)."),
    soft: str = typer.Option("DM60", "--soft", help="Material of the large particles."),
    hard: str = typer.Option("VeroWhite", "--hard", help="Material of the small particles."),
    output: Optional[Path] = typer.Option(None, "--output", "-o", help="Write the design document (JSON)."),
    db: Optional[str] = typer.Option(None, "--db", help="Materials database file to read the materials from "
                                     "(an existing one; default: $GRANULAR_DB or the user data dir)."),
    force: bool = typer.Option(False, "--force", help="Overwrite an existing output file."),
    json_out: bool = _JSON,
):
    """Resolve pair, χ, θ and F̄app(ε) into a design document for the later steps.

    Example:  granular design P8p-P7p --chi 0.4 -o design.json
    """
    from ..files import check_writable, write_text
    from ..geometry.design import make_design

    for name, v in (("χ", chi), ("R", radius), ("T", thickness), ("ε", strain)):
        check_finite(name, v)
    if output is not None:
        check_suffix("--output", output, (".json",), "a design document")
        check_writable(output, force=force)
    from ..materials import read_db, soft_and_hard

    soft, hard = (m.name for m in soft_and_hard(soft, hard, read_db(db)))   # unknown or swapped: one line, before writing
    d = make_design(pair, chi, radius_mm=radius, thickness_mm=thickness, strain=strain, soft=soft, hard=hard)
    for w in d.warnings:
        err_console().print(f"warning: {w}")
    if output is not None:
        write_text(output, d.to_json() + "\n", force=force)
    if json_out:
        return print_json(d.model_dump(mode="json"))
    c = console()
    c.print(f"[bold]{d.pair}[/] group {d.group}, χ = {d.chi:g}: R = {d.radius_mm:g} mm, r = {d.small_radius_mm:g} mm, "
            f"T = {d.thickness_mm:g} mm")
    c.print(f"  θ = {d.theta_deg:.4f}°  stretches {d.stretches[0]:.5f}, {d.stretches[1]:.5f}  det F̄ = {d.det_F:.5f}")
    c.print(f"  ψ: {d.density_initial:.5f} → {d.density_final:.5f}   F̄app(ε = {d.strain:g}) = "
            f"{[[round(x, 5) for x in row] for row in d.F_app]}")
    if output is not None:
        c.print(f"  wrote {output}")


def register(app: typer.Typer) -> None:
    for fn in (pairs, theta, window, design):
        app.command(fn.__name__)(fn)
