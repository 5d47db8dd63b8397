"""Arc samples on the unit cell: σ_eng(−0.2) and RMS against CalculiX per mesh, with and without.

Run:  python benchmarks/bench_samples.py --ccx-mu0 ccx_uc_0.json --ccx-mu01 ccx_uc_0.1.json
      [--rings 4,6,8,12,16] [--samples 0,2]

The paper's unit cell (P8'->P7', χ = 0.4, θ = 30°, 1×1) to ε = −0.2 at μ = 0 and 0.1, for every
mesh (rings) and ``SceneResolution.contact_samples`` given; each run's wall time
(time.perf_counter, one process, one BLAS thread), Newton iterations, σ_eng(−0.2) and the RMS
difference to the CalculiX result of its μ (``accuracy.relative_rms`` over 0 … −0.2).  The CalculiX
results are ``python benchmarks/ccx_reference.py --mesh 0.6 --mu M -o R.json``.
"""

from __future__ import annotations

import argparse
import json
import time

from granular_cli import one_blas_thread

one_blas_thread()                                   # one core; before numpy loads its BLAS

import numpy as np  # noqa: E402

from granular_cli.documents import MAX_CONTACT_SAMPLES, SceneResolution  # noqa: E402
from granular_cli.geometry.design import make_design  # noqa: E402
from granular_cli.materials import shipped_material  # noqa: E402
from granular_cli.sim import scene_from_design, simulate  # noqa: E402
from granular_cli.sim.accuracy import relative_rms  # noqa: E402


def _ints(ap, name: str, text: str, lo: int, hi: int) -> list[int]:
    try:
        values = [int(v) for v in text.split(",")]
    except ValueError:
        ap.error(f"{name} {text!r}: valid is a comma-separated list of integers {lo}–{hi}")
    if not values or any(not lo <= v <= hi for v in values):
        ap.error(f"{name} {text!r}: valid is a comma-separated list of integers {lo}–{hi}")
    return values


def _reference(ap, path: str):
    try:
        d = json.loads(open(path, encoding="utf-8").read())
        return np.asarray(d["strain"], dtype=float), np.asarray(d["stress_MPa"], dtype=float)
    except (OSError, ValueError, KeyError, TypeError) as exc:
        ap.error(f"CalculiX result {path}: {exc}; valid: a ccx_reference.py result (strain, stress_MPa)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ccx-mu0", required=True, help="CalculiX unit-cell result at μ = 0")
    ap.add_argument("--ccx-mu01", required=True, help="CalculiX unit-cell result at μ = 0.1")
    ap.add_argument("--rings", default="4,6,8,12,16")
    ap.add_argument("--samples", default="0,2")
    a = ap.parse_args()
    rings = _ints(ap, "--rings", a.rings, 2, 40)
    samples = _ints(ap, "--samples", a.samples, 0, MAX_CONTACT_SAMPLES)
    refs = {0.0: _reference(ap, a.ccx_mu0), 0.1: _reference(ap, a.ccx_mu01)}
    soft, hard = shipped_material("DM60"), shipped_material("VeroWhite")
    print(f"{'μ':>4} {'rings':>5} {'samples':>7} {'wall s':>7} {'its':>5} {'σ(-0.2) MPa':>12} {'CalculiX':>9} {'RMS':>6}")
    for mu, (e_ref, s_ref) in refs.items():
        for r in rings:
            for k in samples:
                sc = scene_from_design(make_design(), soft, hard, strain=-0.2, mu=mu,
                                       resolution=SceneResolution(rings=r, contact_samples=k))
                t = time.perf_counter()
                res = simulate(sc)
                wall = time.perf_counter() - t
                err = relative_rms(res.strain, res.stress_MPa, e_ref, s_ref)
                print(f"{mu:4.1f} {r:5d} {k:7d} {wall:7.2f} {int(res.iterations.sum()):5d} "
                      f"{res.stress_MPa[-1]:12.4f} {s_ref[-1]:9.4f} {100 * err:5.1f} %")


if __name__ == "__main__":
    main()
