"""Where the full specimen's Newton iterations go: per increment, how far the solve has to move
the specimen and in what steps it gets there.

Run:  python benchmarks/iterations.py [--strain -0.2] [--rings 4] [--d-strain 0.02] [--mu 0.1] [--seed 0]
      [--plot FILE.png|.svg] [--ccx ccx.json]

A diagnostic, not a timing (the ≥ 100× goal on the specimen needs about half today's iterations,
docs/sim.md).  It wraps ``minimiser.init``, ``minimiser.step`` and ``minimiser.Factor.solve``
and keeps every iterate of every solve.  Per increment it prints:

- its: Newton iterations;
- full: the share of steps the line search accepted at α ≥ 1;
- fact/it: LDLᵀ factorisations per iteration (more than one when the damping μ had to rise
  for the step to stay within ``System.max_step``);
- net max / mean: the largest and the mean distance (mm) a point moves from Newton's start
  (the predictor) to the converged state — the non-affine rearrangement of that increment;
- path/net: the summed length of the iterates' steps over the straight distance, for the
  whole dof vector (1 for a solve that goes straight there);
- cos: the median cosine between successive steps (near 1: the solve keeps going the same way
  in short steps);
- step: the median longest point move of a step, in units of ``max_step``;
- near: the first iteration from which no point is further than 0.05 mm from the solution.

``--ccx`` (a ``ccx_reference.py --specimen`` result with its parts' centroids) compares the
non-affine flow of the two codes over the same strain steps (the built-in's increments after
CalculiX's hold): per step the RMS of the parts' centres' move beyond the affine map
diag(1, (1 + ε_b)/(1 + ε_a)), the cosine between successive steps' moves, and over the path
the summed step RMS against the RMS of the net move — a steady flow has cosines near 1 and a
path near its net, one that goes back and forth does not.

``--plot`` draws, per increment, the move of every part's centre from Newton's start to the
solution (soft parts' centre nodes blue, hard discs red), arrows five times their length.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from granular_cli import one_blas_thread

one_blas_thread()

import numpy as np  # noqa: E402

from granular_cli.documents import SceneResolution  # noqa: E402
from granular_cli.fabrication import make_specimen  # noqa: E402
from granular_cli.geometry.design import make_design  # noqa: E402
from granular_cli.materials import shipped_material  # noqa: E402
from granular_cli.sim import (FIXTURE_D_STRAIN, FIXTURE_MAX_ITERATIONS, FIXTURE_RINGS, minimiser,  # noqa: E402
                              scene_from_specimen, simulate)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--strain", type=float, default=-0.2)
    ap.add_argument("--rings", type=int, default=FIXTURE_RINGS)
    ap.add_argument("--d-strain", type=float, default=FIXTURE_D_STRAIN)
    ap.add_argument("--mu", type=float, default=0.1, help="particle and wall friction")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--plot", default=None, help="draw each increment's non-affine move of the parts' centres "
                    "here (.png or .svg)")
    ap.add_argument("--ccx", default=None, help="a ccx_reference.py --specimen result: compare the parts' "
                    "non-affine flow per increment with CalculiX's")
    a = ap.parse_args()
    for bad, text in ((not (np.isfinite(a.strain) and -0.5 <= a.strain < 0), f"--strain {a.strain}: must be in [-0.5, 0)"),
                      (a.rings < 2, f"--rings {a.rings}: must be at least 2"),
                      (not 0 < a.d_strain <= 0.1, f"--d-strain {a.d_strain}: must be in (0, 0.1]"),
                      (not (np.isfinite(a.mu) and a.mu >= 0), f"--mu {a.mu}: must be a finite friction coefficient ≥ 0")):
        if bad:
            _refuse(text)
    if a.plot is not None:
        _check_plot_path(Path(a.plot))
    ccx = _ccx_centroids(a.ccx) if a.ccx is not None else None

    solves = []                       # per solve: {"x": iterates, "alpha": [...], "factor": count, "limit": mm}
    init, step, solve = minimiser.init, minimiser.step, minimiser.Factor.solve

    def watched_init(x, energy_fn, *args, **kwargs):
        state = init(x, energy_fn, *args, **kwargs)
        target = float(energy_fn.__self__.F_bar[1, 1] - 1.0)         # System.energy: the plate's strain
        solves.append({"x": [state.x.copy()], "full": [], "factor": 0, "limit": np.inf, "strain": target})
        return state

    def watched_step(state, energy_fn, max_step=np.inf):
        new = step(state, energy_fn, max_step)
        rec = solves[-1]
        rec["limit"] = max_step
        if not new.failed:
            rec["x"].append(new.x.copy())
            rec["full"].append(new.full)
        return new

    def watched_solve(self, A, b):
        solves[-1]["factor"] += 1
        return solve(self, A, b)

    minimiser.init, minimiser.step, minimiser.Factor.solve = watched_init, watched_step, watched_solve
    try:
        spec = make_specimen(make_design(), (5, 3))
        scene = scene_from_specimen(spec, shipped_material("DM60"), shipped_material("VeroWhite"), strain=a.strain,
                                    d_strain=a.d_strain, mu=a.mu, mu_wall=a.mu, seed=a.seed,
                                    resolution=SceneResolution(rings=a.rings, max_iterations=FIXTURE_MAX_ITERATIONS))
        r = simulate(scene.model_copy(update={"snapshot_every": 1}))     # every increment's positions
    finally:
        minimiser.init, minimiser.step, minimiser.Factor.solve = init, step, solve

    print(f"full specimen, {a.rings} rings, μ = {a.mu:g}, Δε {a.d_strain:g}, seed {a.seed}, to ε = {a.strain:g}: "
          f"{int(r.iterations.sum())} iterations in {len(solves)} solves")
    print(f"{'solve':>5} {'to ε':>6} {'its':>4} {'full':>5} {'fact/it':>7} {'net max':>8} {'mean':>6} {'path/net':>8} "
          f"{'cos':>5} {'step':>5} {'near':>5}")
    totals = {"its": 0, "full": 0, "factor": 0}
    for k, rec in enumerate(solves):
        X = np.array(rec["x"])
        its = len(X) - 1
        if its == 0:
            continue
        steps = np.diff(X, axis=0)
        net = (X[-1] - X[0]).reshape(-1, 2)
        net_pt = np.hypot(net[:, 0], net[:, 1])
        lengths = np.linalg.norm(steps, axis=1)
        path_net = lengths.sum() / max(float(np.linalg.norm(X[-1] - X[0])), 1e-300)
        cos = [float(steps[i] @ steps[i + 1]) / max(lengths[i] * lengths[i + 1], 1e-300) for i in range(its - 1)]
        longest = np.hypot(steps[:, 0::2], steps[:, 1::2]).max(axis=1) / rec["limit"]
        off = X - X[-1]
        far = np.hypot(off[:, 0::2], off[:, 1::2]).max(axis=1)
        near = int(np.argmax(far < 0.05))
        full = float(np.mean(rec["full"]))
        print(f"{k:5d} {rec['strain']:6.3f} {its:4d} {full:5.2f} {rec['factor'] / its:7.2f} {net_pt.max():8.3f} {net_pt.mean():6.3f} "
              f"{path_net:8.2f} {np.median(cos) if cos else float('nan'):5.2f} {np.median(longest):5.2f} {near:5d}")
        totals["its"] += its
        totals["full"] += int(np.sum(rec["full"]))
        totals["factor"] += rec["factor"]
    n = max(totals["its"], 1)
    print(f"all: {totals['its']} iterations, {totals['full'] / n:.2f} of the steps full, "
          f"{totals['factor'] / n:.2f} factorisations per iteration")
    if ccx is not None:
        _compare_flow(scene, r, ccx, a.ccx)
    if a.plot is not None:
        _plot(Path(a.plot), scene, solves)
        print(f"wrote {a.plot}")


def _ccx_centroids(path: str):
    """(strains, centroids (k, n_parts, 2), hold strain) of a checked CalculiX specimen result."""
    import json

    from bench_fixture import _load_ccx                  # the same checks as the fixture benchmark's --ccx

    ref = _load_ccx(path)
    if ref["pairing"] is None:
        _refuse(f"--ccx {path}: no parts' centroids (an older result, or a run without its frd)")
    with open(path, encoding="utf-8") as f:
        c = json.load(f)["centroids"]
    return np.asarray(c["strain"], dtype=float), np.asarray(c["xy_mm"], dtype=float), ref["hold"]


def _steps(strains, positions, grid, tol=2.5e-3):
    """The non-affine move of the points between successive strains of ``grid``, each matched to
    the nearest of ``strains`` (within ``tol``, else None): [(ε_a, ε_b, u (n, 2))]."""
    strains = np.asarray(strains, dtype=float)
    at = [int(np.argmin(np.abs(strains - g))) for g in grid]
    if any(abs(strains[i] - g) > tol for i, g in zip(at, grid)) or len(set(at)) < len(at):
        return None
    out = []
    for i, j in zip(at[:-1], at[1:]):
        ea, eb = strains[i], strains[j]
        affine = positions[i] * np.array([1.0, (1.0 + eb) / (1.0 + ea)])
        out.append((ea, eb, positions[j] - affine))
    return out


def _compare_flow(scene, r, ccx, path) -> None:
    from granular_cli.sim.simulate import build_system

    layout = build_system(scene)[0].layout
    pts = np.r_[layout.centre_nodes(), layout.hard_points()]           # one point per part
    e_c, xy_c, hold = ccx
    if xy_c.shape[1] != len(pts):
        _refuse(f"--ccx {path}: {xy_c.shape[1]} parts, the specimen has {len(pts)}")
    frames = [(e, x[pts]) for e, x, _ in r.frames if e <= hold - 1e-9 and e >= e_c.min() - 2.5e-3]
    grid = [e for e, _ in frames]
    ours = _steps(grid, np.array([x for _, x in frames]), grid)
    theirs = _steps(e_c, xy_c, grid)
    if not ours or theirs is None:
        _refuse(f"--ccx {path}: its centroids do not cover the built-in's increments after its hold at {hold:g}")
    print(f"non-affine flow of the {len(pts)} parts' centres per increment (mm), built-in against CalculiX "
          f"({path}):")
    print(f"{'ε from':>7} {'to':>7} {'built-in':>9} {'cos':>5} {'CalculiX':>9} {'cos':>5}")
    for k, ((ea, eb, u), (_, _, v)) in enumerate(zip(ours, theirs)):
        cu = cv = ""
        if k:
            cu = f"{_cos(ours[k - 1][2], u):5.2f}"
            cv = f"{_cos(theirs[k - 1][2], v):5.2f}"
        print(f"{ea:7.3f} {eb:7.3f} {_rms(u):9.3f} {cu:>5} {_rms(v):9.3f} {cv:>5}")
    for name, steps in (("built-in", ours), ("CalculiX", theirs)):
        net = sum(u for _, _, u in steps)
        print(f"  {name}: path {sum(_rms(u) for _, _, u in steps):.2f} mm against a net {_rms(net):.2f} mm "
              f"from ε = {steps[0][0]:.3f} to {steps[-1][1]:.3f}")


def _rms(u) -> float:
    return float(np.sqrt(np.mean(np.sum(u * u, axis=1))))


def _cos(u, v) -> float:
    return float(u.ravel() @ v.ravel() / max(np.linalg.norm(u) * np.linalg.norm(v), 1e-300))


def _refuse(text: str) -> None:
    """One line on stderr and exit code 2, as the CLI does for bad input."""
    print(f"iterations.py: {text}", file=sys.stderr)
    raise SystemExit(2)


def _check_plot_path(path: Path) -> None:
    """Refuse a --plot the run could not write, before the run."""
    if path.suffix.lower() not in (".png", ".svg"):
        _refuse(f"--plot {path}: the figure must be a .png or .svg file")
    from granular_cli.errors import OutputError
    from granular_cli.files import check_writable

    if not path.parent.resolve().is_dir():
        _refuse(f"--plot {path}: cannot write there (the folder must exist and be writable)")
    try:
        check_writable(path, force=True)          # the project's check: a directory, a folder that takes no files
    except OutputError as exc:
        _refuse(f"--plot {path}: {exc}")


def _plot(path: Path, scene, solves) -> None:
    """Per solve, the parts' centres' move from Newton's start to the solution (×5)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from granular_cli.sim.simulate import build_system

    layout = build_system(scene)[0].layout
    groups = ((layout.centre_nodes(), "tab:blue", "soft parts' centre nodes"),
              (layout.hard_points(), "tab:red", "hard discs"))
    shown = [k for k, rec in enumerate(solves) if len(rec["x"]) > 1]
    cols = min(len(shown), 5)
    rows = -(-len(shown) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols, 3.4 * rows), squeeze=False)
    for ax in axes.ravel()[len(shown):]:
        ax.set_axis_off()
    for ax, k in zip(axes.ravel(), shown):
        X0, X1 = (np.asarray(solves[k]["x"][i]).reshape(-1, 2) for i in (0, -1))
        for pts, colour, label in groups:
            d = X1[pts] - X0[pts]
            ax.quiver(X0[pts, 0], X0[pts, 1], d[:, 0], d[:, 1], color=colour, angles="xy", scale_units="xy",
                      scale=0.2, width=0.006, label=label)
        rms = float(np.sqrt(np.mean(np.sum((X1 - X0)[: layout.n_geometric] ** 2, axis=1))))
        ax.set_title(f"to ε = {solves[k]['strain']:.3f}: {len(solves[k]['x']) - 1} its, rms {rms:.2f} mm", fontsize=9)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=7)
    axes.ravel()[0].legend(fontsize=7, loc="lower left")
    fig.suptitle("Newton's start (the affine predictor) to the solution, per increment: parts' centres, arrows ×5",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)


if __name__ == "__main__":
    main()
