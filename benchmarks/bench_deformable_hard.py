"""Effect deformable-hard: meshed hard discs against rigid ones, and what they cost.

Run:  python benchmarks/bench_deformable_hard.py [--mu 0] [--rings 8] [--moduli 25,100,250,2000]
      [--ccx VEROWHITE.json] [--ccx-hard E100.json ... [--plot FILE]] [--johnson]

1. The paper's unit cell (DM60 with VeroWhite, χ = 0.4, θ = 30°) to ε = −0.2 with rigid hard
   discs and with them meshed (``hard_particles = "deformable"``): wall time
   (time.perf_counter, one run each after a warm-up), Newton iterations, dof, σ_eng at fixed
   strains, first hard–hard touch, and the RMS difference of σ_eng between the two over
   ε ∈ [0, −0.2] (relative to the rigid run's RMS); with ``--ccx`` (a ``ccx_reference.py``
   result of the same μ, whose hard discs are deformable VeroWhite) the RMS difference of both.
2. The same cell with hard discs of VeroWhite's record at other moduli (``--moduli``, MPa; a
   ratio below 100 to DM60's 2.485 MPa meshes them by itself): σ_eng, time, iterations, and
   σ_eng(−0.2) against meshed VeroWhite — the hard discs' compliance alone, at the same
   discretisation (what ``RIGID_RATIO`` neglects).
3. ``--ccx-hard`` (repeatable): a ``ccx_reference.py --hard-modulus E`` result (its hard discs
   VeroWhite's record at E MPa, same μ): the built-in cell at that E (meshed below 100:1) against
   it — σ_eng at the marks for both and the RMS difference over ε ∈ [0, −0.2].
4. ``--johnson``: one meshed hard disc (R = 6 mm, ν = 0.4) between two rigid plates, against
   Johnson's plane-stress line contact, at E = 25 and 100 MPa and 8 and 12 rings: the plate
   force's error at δ/2R = 0.5 … 4 %.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

from granular_cli import one_blas_thread

one_blas_thread()

import numpy as np  # noqa: E402

from granular_cli.documents import DiscDoc, Scene, SceneLoading, SceneResolution  # noqa: E402
from granular_cli.errors import OutputError  # noqa: E402
from granular_cli.figures import save_figure  # noqa: E402
from granular_cli.files import check_writable  # noqa: E402
from granular_cli.geometry.design import make_design  # noqa: E402
from granular_cli.materials import shipped_material  # noqa: E402
from granular_cli.sim import scene_from_design, simulate  # noqa: E402
from granular_cli.sim.accuracy import line_contact_force, relative_rms  # noqa: E402
from granular_cli.sim.scene import scene_material  # noqa: E402

SOFT, VERO = shipped_material("DM60"), shipped_material("VeroWhite")
SOFT_E0 = 2.485            # DM60's small-strain Young's modulus, MPa (the ratios' denominator)
MARKS = (-0.05, -0.1, -0.15, -0.2)


def _hard(E: float):
    return VERO.model_copy(update={"name": f"VeroWhite-E{E:g}", "E_MPa": E})


def _cell(hard, mu: float, rings: int, mode: str = "auto"):
    return scene_from_design(make_design(), SOFT, hard, strain=-0.2, mu=mu, resolution=SceneResolution(rings=rings),
                             hard_particles=mode)


def _timed(scene):
    simulate(scene)                                   # warm-up (compiled kernels, caches)
    t = time.perf_counter()
    r = simulate(scene)
    return time.perf_counter() - t, r


def _at(r, e):
    return float(np.interp(e, r.strain[::-1], r.stress_MPa[::-1]))


def _line(label, dt, r):
    return (f"{label:<28} {dt:6.2f} s {int(r.iterations.sum()):5d} its {r.n_dof:5d} dof  σ_eng "
            + " ".join(f"{_at(r, e):8.4f}" for e in MARKS) + f"  touch {r.first_touch_strain()}  "
            f"converged {bool(r.converged.all())}")


def johnson() -> None:
    R = 6.0
    print(f"\none meshed hard disc (R = {R:g} mm, ν = 0.4) between rigid plates: plate force / Johnson's − 1")
    for E in (25.0, 100.0):
        for rings in (8, 12):
            sc = Scene(geometry="fixture", a1=(4 * R, 0.0), a2=(0.0, 2 * R),
                       discs=(DiscDoc(kind="S", x=2 * R, y=R, radius=R),), thickness_mm=1.0,
                       soft_material=scene_material(SOFT), hard_material=scene_material(_hard(E)),
                       loading=SceneLoading(theta_deg=90.0, path=(-0.04,), d_strain=0.005),
                       resolution=SceneResolution(rings=rings, max_iterations=200), snapshot_every=1)
            r = simulate(sc)
            out = [f"{-100 * eps:.1f} %: {100 * (f / line_contact_force(-eps * 2 * R, R, E) - 1):+.0f} %"
                   for eps, f in zip(r.strain, -r.stress_MPa * 4 * R)]
            print(f"  E = {E:g} MPa, {rings} rings: " + ", ".join(out))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mu", type=float, default=0.0)
    ap.add_argument("--rings", type=int, default=8)
    ap.add_argument("--moduli", default="248,100,50,25", help="hard moduli to run, MPa (comma-separated)")
    ap.add_argument("--ccx", default=None, help="a ccx_reference.py unit-cell result of the same μ")
    ap.add_argument("--ccx-hard", action="append", default=[], metavar="JSON",
                    help="a ccx_reference.py --hard-modulus E result of the same μ (repeatable)")
    ap.add_argument("--plot", default=None, metavar="FILE",
                    help="with --ccx-hard: σ_eng(ε) of each modulus, built-in against CalculiX (.png, .svg or .pdf)")
    ap.add_argument("--johnson", action="store_true")
    a = ap.parse_args()
    refs = [_reference(ap, "--ccx-hard", path, a.mu) for path in a.ccx_hard]
    vero_ref = None if a.ccx is None else _reference(ap, "--ccx", a.ccx, a.mu, modulus=False)
    try:
        moduli = [float(v) for v in a.moduli.split(",")]
    except ValueError:
        moduli = []
    if not moduli or not all(math.isfinite(E) and E > 0 for E in moduli):
        ap.error(f"--moduli {a.moduli!r}: valid is a comma-separated list of moduli > 0, MPa")
    if a.plot is not None:
        if not refs:
            ap.error("--plot needs at least one --ccx-hard result")
        if Path(a.plot).suffix.lower() not in (".png", ".svg", ".pdf"):
            ap.error(f"--plot {a.plot}: valid is a .png, .svg or .pdf file name")
        try:
            check_writable(Path(a.plot), force=True)
        except OutputError as exc:
            ap.error(f"--plot: {exc}")
    curves, runs = [], {}

    def run_at(E):
        """The cell with VeroWhite's record at E MPa, run once per modulus (--moduli and
        --ccx-hard may name the same one)."""
        if E not in runs:
            runs[E] = _timed(_cell(_hard(E), a.mu, a.rings))
        return runs[E]

    print(f"paper unit cell to ε = −0.2, μ = {a.mu:g}, {a.rings} rings; σ_eng MPa at ε = "
          + ", ".join(f"{e:g}" for e in MARKS))
    t_rigid, rigid = _timed(_cell(VERO, a.mu, a.rings))
    t_mesh, meshed = _timed(_cell(VERO, a.mu, a.rings, "deformable"))
    print(_line("VeroWhite rigid", t_rigid, rigid))
    print(_line("VeroWhite meshed", t_mesh, meshed))
    print(f"  meshed against rigid: RMS difference {100 * relative_rms(meshed.strain, meshed.stress_MPa, rigid.strain, rigid.stress_MPa):.1f} %, "
          f"time {t_mesh / t_rigid:.1f}x")
    if vero_ref is not None:
        for name, r in (("rigid", rigid), ("meshed", meshed)):
            err = relative_rms(r.strain, r.stress_MPa, vero_ref["strain"], vero_ref["stress_MPa"])
            print(f"  {name} against CalculiX {vero_ref.get('mesh_mm')} mm (μ = {vero_ref.get('mu')}): "
                  f"RMS {100 * err:.1f} %")
    for E in moduli:
        dt, r = run_at(E)
        print(_line(f"E_hard = {E:g} MPa ({E / SOFT_E0:.0f}:1) {'meshed' if r.layout.hard_bodies else 'rigid'}", dt, r))
        if r.layout.hard_bodies:              # the hard discs' compliance alone: against meshed VeroWhite
            print(f"  σ_eng(−0.2) against meshed VeroWhite (same discretisation): "
                  f"{100 * (r.stress_MPa[-1] / meshed.stress_MPa[-1] - 1):+.1f} %")
    for path, ref in zip(a.ccx_hard, refs):
        E = ref["hard_E_MPa"]
        dt, r = run_at(E)
        err = relative_rms(r.strain, r.stress_MPa, ref["strain"], ref["stress_MPa"])
        print(_line(f"E_hard = {E:g} MPa {'meshed' if r.layout.hard_bodies else 'rigid'}", dt, r))
        print(f"{'  CalculiX ' + str(ref.get('mesh_mm')) + ' mm':<28} {ref['wall_s']:6.2f} s {'':20}σ_eng "
              + " ".join(f"{float(np.interp(e, ref['strain'][::-1], ref['stress_MPa'][::-1])):8.4f}" for e in MARKS)
              + f"  converged {ref.get('converged')}")
        print(f"  against CalculiX ({path}): RMS {100 * err:.1f} %")
        curves.append((E, r, ref, err))
    if a.plot is not None:
        save_figure(_comparison_figure(curves, a.mu, a.rings), a.plot, force=True)
        print(f"plot -> {a.plot}")
    if a.johnson:
        johnson()


def _comparison_figure(curves, mu: float, rings: int):
    """σ_eng(ε) per hard modulus: the built-in (solid) against CalculiX (dashed), one colour each."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for k, (E, r, ref, err) in enumerate(sorted(curves, key=lambda c: -c[0])):
        colour = f"C{k}"
        ax.plot(-r.strain, -r.stress_MPa, color=colour, lw=1.8,
                label=f"E_hard = {E:g} MPa ({E / SOFT_E0:.0f}:1): built-in, RMS {100 * err:.1f} %")
        ax.plot(-ref["strain"], -ref["stress_MPa"], color=colour, lw=1.2, ls="--",
                label=f"E_hard = {E:g} MPa: CalculiX {ref.get('mesh_mm')} mm")
    ax.set_xlabel("compression −ε along θ")
    ax.set_ylabel("−σ_eng, MPa")
    ax.set_xlim(0.0, 0.2)
    ax.set_ylim(bottom=0.0)
    ax.set_title(f"paper's unit cell, DM60 with meshed hard discs, μ = {mu:g}, {rings} rings", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    return fig


def _reference(ap, option: str, path: str, mu: float, modulus: bool = True) -> dict:
    """A ``ccx_reference.py`` unit-cell result (``modulus``: one run with ``--hard-modulus``;
    strain and stress as float arrays), or argparse's one-line error naming ``option`` (exit 2)
    before anything runs."""
    try:
        with open(path, encoding="utf-8") as f:
            ref = json.load(f)
        E, ref_mu = float(ref["hard_E_MPa"]) if modulus else 1.0, float(ref.get("mu", mu))
        strain = np.asarray(ref["strain"], dtype=float)
        stress = np.asarray(ref["stress_MPa"], dtype=float)
        wall = float(ref.get("wall_s", float("nan")))
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        ap.error(f"{option} {path}: not a ccx_reference.py{' --hard-modulus' if modulus else ''} result ({exc})")
    if not (strain.ndim == 1 and strain.shape == stress.shape and len(strain) > 1
            and np.all(np.isfinite(strain)) and np.all(np.isfinite(stress))):
        ap.error(f"{option} {path}: needs finite strain and stress_MPa arrays of equal length")
    if not (math.isfinite(E) and E > 0):
        ap.error(f"{option} {path}: hard_E_MPa = {E:g}; valid is a finite modulus > 0")
    if not np.any((strain < 0) & (strain >= -0.2)):
        ap.error(f"{option} {path}: no increment in ε ∈ [-0.2, 0) to compare over")
    if ref_mu != mu:
        ap.error(f"{option} {path}: its μ = {ref_mu:g} is not --mu {mu:g}")
    return {**ref, **({"hard_E_MPa": E} if modulus else {}), "strain": strain, "stress_MPa": stress, "wall_s": wall}


if __name__ == "__main__":
    main()
