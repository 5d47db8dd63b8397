"""Built-in simulator: the paper's full specimen (111 parts) in its fixture — goal < 10 s on one core.

Run:  python benchmarks/bench_fixture.py [--strain -0.2] [--rings 4] [--d-strain 0.02] [--mu 0.1] [--seed 0]
      [--max-iterations 200] [--force-tol 1e-6] [--penalty 100] [--penalty-hard 1000] [--smoothing 1]
      [--perturbation 0] [--hard-particles deformable] [--friction-passes 1] [--contact-samples 2] [--hold 0.01] [--walls] [--json out.json] [--ccx ccx.json ...]

The specimen is ``make_specimen(make_design(), (5, 3))`` (66 hard discs, 27 soft full discs,
12 halves, 6 segments), the scene ``scene_from_specimen`` with its defaults unless told
(frictionless walls, plate to ε = plate displacement / H0).  Prints the wall time of one run
(time.perf_counter, single process), dof, Newton iterations, the share per effect, and
per increment σ_eng (plate force per mm / W0), the dimer fraction, the minimal hard–hard
gap and the interior pattern match; then whether the < 10 s goal was met.  With ``--ccx``
(a ``ccx_reference.py --specimen`` result): the RMS difference of σ_eng over the strains
both reached after CalculiX's hold, σ_eng at fixed strains, the hard discs' dimer fraction
in both (CalculiX's scored on its parts' centroids by the simulator's observable) and the
wall-time ratio.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from granular_cli import one_blas_thread

one_blas_thread()                                   # one core; before numpy loads its BLAS

import numpy as np  # noqa: E402

from granular_cli.documents import SceneResolution  # noqa: E402
from granular_cli.errors import InputError  # noqa: E402
from pydantic import ValidationError  # noqa: E402
from granular_cli.fabrication import make_specimen  # noqa: E402
from granular_cli.geometry.design import make_design  # noqa: E402
from granular_cli.materials import shipped_material  # noqa: E402
from granular_cli.sim import (FIXTURE_D_STRAIN, FIXTURE_MAX_ITERATIONS, FIXTURE_RINGS,  # noqa: E402
                              scene_from_specimen, simulate)

GOAL_S = 10.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--strain", type=float, default=-0.2)
    ap.add_argument("--rings", type=int, default=FIXTURE_RINGS)
    ap.add_argument("--d-strain", type=float, default=FIXTURE_D_STRAIN)
    ap.add_argument("--max-iterations", type=int, default=FIXTURE_MAX_ITERATIONS)
    ap.add_argument("--force-tol", type=float, default=None, help="Newton's force tolerance, units of G0·h "
                    "(default: the scene's)")
    ap.add_argument("--penalty", type=float, default=None, help="soft contact stiffness, units of G0 per node")
    ap.add_argument("--penalty-hard", type=float, default=None, help="hard–hard contact stiffness, units of G0")
    ap.add_argument("--smoothing", type=float, default=None, help="contact onset width, units of h/penalty")
    ap.add_argument("--mu", type=float, default=0.0, help="particle and wall friction")
    ap.add_argument("--friction-passes", type=int, default=None, help="re-solves of each increment with its "
                    "friction lagged from its own end (SceneResolution.friction_passes; default the scene's, 0)")
    ap.add_argument("--contact-samples", type=int, default=None, help="arc points per soft boundary segment "
                    "against the rigid hard discs (SceneResolution.contact_samples; default the scene's, 0)")
    ap.add_argument("--hold", type=float, default=None, help="holding step |ε|: every part's centre held at its "
                    "affine position to it, as the deck does (default: the scene's, FIXTURE_HOLD_STRAIN; 0: none)")
    ap.add_argument("--perturbation", type=float, default=None, help="seeded jitter, mm (default: the scene's 1e-3)")
    ap.add_argument("--seed", type=int, default=0, help="the jitter's seed")
    ap.add_argument("--hard-particles", choices=("auto", "deformable"), default="auto",
                    help="deformable: mesh the hard discs (effect deformable-hard) instead of rigid VeroWhite")
    ap.add_argument("--walls", action="store_true", help="also print, per increment, the normal force on each "
                    "wall (N/mm of thickness) and how many boundary nodes and hard discs touch it (keeps a frame "
                    "per increment)")
    ap.add_argument("--json", default=None, help="also write the result's to_dict() here")
    ap.add_argument("--ccx", action="append", default=[], help="a CalculiX result (ccx_reference.py --specimen "
                    "-o R.json): print the RMS difference of σ_eng and the wall-time ratio; repeat it to compare "
                    "one run with several (e.g. CalculiX's mesh levels)")
    a = ap.parse_args()
    refs = [_load_ccx(path) for path in a.ccx]           # a bad reference fails before the run, not after
    spec = make_specimen(make_design(), (5, 3))
    try:
        scene = _scene(spec, a)
    except ValidationError as exc:                   # a bad option the document refuses: its field and words
        e = exc.errors()[0]
        _refuse(f"{'.'.join(str(v) for v in e['loc'])} = {e.get('input')!r}: {e['msg']}")
    except (InputError, ValueError) as exc:          # a bad option: one line, exit 2 (the scene's own words)
        _refuse(str(exc).splitlines()[0])
    if a.perturbation is not None:
        scene = scene.model_copy(update={"perturbation_mm": a.perturbation})
    if a.walls:
        scene = scene.model_copy(update={"snapshot_every": 1})
    t = time.perf_counter()
    r = simulate(scene)
    wall = time.perf_counter() - t
    print(f"full specimen {spec.width_mm:.2f} x {spec.height_mm:.2f} mm, {len(spec.parts)} parts, "
          f"{r.n_dof} dof, rings {a.rings}, Δε {a.d_strain:g}, to ε = {a.strain:g}")
    print(f"wall time {wall:.1f} s, {int(r.iterations.sum())} Newton iterations, "
          f"{int((~r.converged).sum())} increments not converged")
    print("time shares: " + ", ".join(f"{k} {100 * v:.0f} %" for k, v in r.time_shares().items()))
    print(f"{'ε':>7} {'σ_eng MPa':>10} {'dimer':>6} {'paired':>6} {'min gap mm':>10} {'match s':>7} {'its':>4} conv")
    for k in range(len(r.strain)):
        s = r.pattern_match[k] if r.pattern_match is not None else float("nan")
        print(f"{r.strain[k]:7.3f} {r.stress_MPa[k]:10.4f} {r.order_parameter[k]:6.2f} {r.paired_fraction[k]:6.2f} "
              f"{r.min_hard_gap_mm[k]:10.4f} {s:7.2f} {int(r.iterations[k]):4d} {'yes' if r.converged[k] else 'NO'}")
    print(f"first hard–hard touch: {r.first_touch_strain()}; transformed ({r.criterion}): {r.transformed}")
    if a.walls:
        _wall_forces(scene, r)
    if a.strain <= -0.2 + 1e-9:
        print(f"goal < {GOAL_S:g} s to ε = −0.2: {'met' if wall < GOAL_S else 'NOT met'} ({wall:.1f} s)")
    else:
        print(f"(the < {GOAL_S:g} s goal is for the path to ε = −0.2; this run stops at {a.strain:g})")
    if a.json:
        out = r.to_dict()
        out["bench_wall_s"] = wall
        with open(a.json, "w", encoding="utf-8") as f:
            json.dump(out, f, indent=1)
    for ref in refs:
        _against_ccx(ref, r, wall)


def _wall_forces(scene, r) -> None:
    """Per kept frame: each wall's normal force (``Walls.normal_forces``) and its touching
    points — the tenth session's check that the floppy start carries no load at all."""
    from granular_cli.sim.simulate import build_system
    from granular_cli.sim.walls import WALLS, Walls

    system, _ = build_system(scene)
    walls = next(p for p in system.pieces if isinstance(p, Walls))
    names = [w[0] for w in WALLS]
    print(f"{'ε':>7} " + " ".join(f"{n + ' N/mm':>12} {'touch':>5}" for n in names))
    for eps, x, F in r.frames[1:]:
        f = walls.normal_forces(x, F)
        print(f"{eps:7.3f} " + " ".join(f"{f[w].sum():12.4f} {int((f[w] > 0).sum()):5d}" for w in range(4)))


def _loading_branch(strain, stress):
    """The points up to the first reversal of the strain (the loading branch), as arrays."""
    e, s = np.asarray(strain, float), np.asarray(stress, float)
    turn = np.flatnonzero(np.diff(e) > 0)                # ε grows again: unloading starts
    end = turn[0] + 1 if len(turn) else len(e)
    return e[:end], s[:end]


def _scene(spec, a):
    """The benchmark's scene: ``scene_from_specimen`` with the options given, its defaults otherwise."""
    return scene_from_specimen(spec, shipped_material("DM60"), shipped_material("VeroWhite"), strain=a.strain,
                               d_strain=a.d_strain, mu=a.mu, mu_wall=a.mu, seed=a.seed, hard_particles=a.hard_particles,
                               **({} if a.hold is None else {"hold_strain": a.hold}),
                               resolution=SceneResolution(rings=a.rings, max_iterations=a.max_iterations,
                                                          **{k: v for k, v in (("force_tol", a.force_tol),
                                                                                ("penalty", a.penalty),
                                                                                ("penalty_hard", a.penalty_hard),
                                                                                ("smoothing", a.smoothing),
                                                                                ("friction_passes", a.friction_passes),
                                                                                ("contact_samples", a.contact_samples))
                                                             if v is not None}))


def _refuse(message: str) -> None:
    """One line on stderr and exit code 2, as the CLI does for bad input."""
    print(message, file=sys.stderr)
    raise SystemExit(2)


def _load_ccx(path: str) -> dict:
    """A ``ccx_reference.py --specimen`` result, checked: the full model, strain and stress,
    its wall time, and increments past its hold."""
    try:
        with open(path, encoding="utf-8") as f:
            ref = json.load(f)
        e, s = _loading_branch(ref["strain"], ref["stress_MPa"])
        wall = float(ref["wall_s"])
    except (OSError, ValueError, KeyError, TypeError) as exc:
        _refuse(f"--ccx {path}: not a readable CalculiX result ({exc})")
    if ref.get("model") != "full":
        _refuse(f"--ccx {path}: model {ref.get('model')!r}, not the full specimen (ccx_reference.py --specimen)")
    hold = float(ref.get("hold_strain", 0.0))
    keep = e <= hold - 1e-9
    if not keep.any():
        _refuse(f"--ccx {path}: no increment past its hold at ε = {hold:g}")
    return {"strain": e[keep], "stress": s[keep], "hold": hold, "wall_s": wall, "mesh_mm": ref.get("mesh_mm"),
            "mu": ref.get("mu"), "converged": ref.get("converged"), "pairing": _ccx_pairing(ref, path)}


def _ccx_pairing(ref: dict, path: str = "the reference"):
    """(strains, dimer fractions) of CalculiX's hard discs over its frd increments, scored by the
    simulator's own observable (``observables.order_parameter``: one partner within 2 % of
    touching) on their deformed centroids; None when the reference has no centroids (older
    files)."""
    from granular_cli.sim.fixture_space import FixtureSpace
    from granular_cli.sim.observables import order_parameter

    c = ref.get("centroids")
    if not c or not c.get("xy_mm") or "cavity_mm" not in ref or "hard_radius_mm" not in ref:
        return None                                  # an older reference, or a run without frd data
    try:
        xy = np.asarray(c["xy_mm"], dtype=float)
        hard = np.array([k == "S" for k in c["kinds"]])
        strains = np.asarray(c["strain"], dtype=float)
        W0, H0 = (float(v) for v in ref["cavity_mm"])
        radii = np.full(int(hard.sum()), float(ref["hard_radius_mm"]))
    except (KeyError, TypeError, ValueError) as exc:
        _refuse(f"--ccx {path}: unreadable centroids ({exc})")
    if (xy.ndim != 3 or xy.shape[1:] != (len(hard), 2) or strains.ndim != 1 or len(strains) != len(xy)
            or not hard.any() or not (np.isfinite(xy).all() and np.isfinite(strains).all()
                                      and np.isfinite([W0, H0, radii[0]]).all() and min(W0, H0, radii[0]) > 0)):
        _refuse(f"--ccx {path}: centroids of shape {xy.shape} do not match {len(hard)} parts and "
                f"{len(strains)} strains")
    space = FixtureSpace(W0, H0)
    dimers = [order_parameter(xy[k][hard], radii, space, np.diag([1.0, 1.0 + strains[k]]))[0]
              for k in range(len(strains))]
    return strains, np.array(dimers)


def _against_ccx(ref: dict, r, wall: float) -> None:
    """σ_eng against CalculiX's over the CalculiX increments after its holding step (before it
    the held part centres carry load) that both runs reached, RMS difference / RMS of
    CalculiX's (sim.accuracy), and the ratio of the wall times (each its whole run)."""
    from granular_cli.decks.cell_result import stress_at
    from granular_cli.sim.accuracy import difference_shares, relative_rms

    e, s = ref["strain"], ref["stress"]
    ours_e, ours_s = _loading_branch(r.strain, r.stress_MPa)
    lo = float(max(ours_e.min(), e.min()))               # the strains both reached
    err = relative_rms(ours_e, ours_s, e, s, lo=lo)
    print(f"CalculiX {ref['mesh_mm']} mm, μ = {ref['mu']}: {ref['wall_s']:.0f} s, converged {ref['converged']}, "
          f"to ε = {e.min():.3f}; RMS difference of σ_eng over ε ∈ [{lo:.3f}, {ref['hold']:g}) {100 * err:.1f} %; "
          f"CalculiX / built-in wall time {ref['wall_s'] / wall:.1f}×")
    edges = [x for x in (0.0, -0.06, -0.12, -0.2) if x > lo + 1e-9] + [lo]
    shares = difference_shares(ours_e, ours_s, e, s, edges, lo=lo)
    print("  share of the squared difference: " + ", ".join(
        f"ε {a:g} … {b:.3g}: {100 * w:.0f} %" for a, b, w in zip(edges[:-1], edges[1:], shares)))
    for eps in (-0.03, -0.05, -0.1, -0.15, -0.2):         # both branches have decreasing strain
        if eps >= lo - 1e-9:
            print(f"  σ_eng at ε = {eps:g}: CalculiX {stress_at(e, s, eps):.4f}, "
                  f"built-in {stress_at(ours_e, ours_s, eps):.4f} MPa")
    if ref["pairing"] is not None:                       # the outcome: the hard discs' pairing
        pe, pd = ref["pairing"]
        ours_d = np.asarray(r.order_parameter, float)
        shown = set()
        for eps in (-0.08, -0.1, -0.125, -0.15, -0.16):   # fixed strains: CalculiX's last frd increment
            # may be the one it could not converge
            k = int(np.argmin(np.abs(pe - eps)))
            j = int(np.argmin(np.abs(np.asarray(r.strain) - pe[k])))
            if k not in shown and abs(pe[k] - eps) < 0.006 and abs(r.strain[j] - pe[k]) < 0.006:
                shown.add(k)
                print(f"  dimer fraction of the hard discs at ε = {pe[k]:.3f}: CalculiX {pd[k]:.2f}, "
                      f"built-in {ours_d[j]:.2f} (at {r.strain[j]:.3f}"
                      f"{'' if r.converged[j] else ', not converged'})")


if __name__ == "__main__":
    main()
