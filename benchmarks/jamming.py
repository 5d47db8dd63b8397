"""Is the paper's specimen jammed in its fixture, and how fragile is it?  (fabrication.jamming)

Run:  python benchmarks/jamming.py [--cells 5x3] [--draws 40] [--seed 0]

Prints the rigid, frictionless specimen's contacts and degrees of freedom, whether the top
plate can descend without deforming a part (a linear programme), which contacts are critical
(their loss alone unjams it), and the share of seeded draws in which losing k random
part–part contacts makes it a mechanism.  Then the built-in simulator's contact slack per
soft–hard contact — how far a rigid hard disc can approach a soft disc's centre, without
deforming it, once it has rolled off a boundary node: the sinking between two contact
points, r − √(r² − s²/4) for points s apart, plus the sagitta R(1 − cos(π/n)) of the
polygon of n points (SceneResolution.contact_samples adds points on the arc; the polygon
of the boundary nodes alone lies inside the disc).
"""

from __future__ import annotations

import argparse
import collections
import math
import time

from granular_cli.fabrication import make_specimen
from granular_cli.fabrication.jamming import fragility, rigid_jamming
from granular_cli.geometry.design import make_design


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", default="5x3")
    ap.add_argument("--draws", type=int, default=40)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    try:
        m1, m2 = (int(v) for v in a.cells.lower().split("x"))
    except ValueError:
        ap.error(f"--cells {a.cells!r}: valid is NxM with N, M ≥ 1 (the paper's 5x3)")
    if m1 < 1 or m2 < 1:
        ap.error(f"--cells {a.cells!r}: valid is NxM with N, M ≥ 1 (the paper's 5x3)")
    if a.draws < 1:
        ap.error(f"--draws {a.draws}: valid is an integer ≥ 1")
    design = make_design()
    spec = make_specimen(design, (m1, m2))
    t = time.perf_counter()
    j = rigid_jamming(spec)
    crit = j.critical()
    print(f"specimen {design.pair}, χ = {design.chi:g}, {m1}x{m2} periods: {j.n_parts} parts, {j.n_dof} dof "
          f"(2 per part, 1 per trimmed piece's spin), {j.n_part_contacts} part–part and {j.n_wall_contacts} "
          f"wall contacts ({dict(collections.Counter(k for k in j.kinds if k != 'part'))})")
    print(f"jammed under the plate: {j.jammed}; critical contacts: {len(crit)} "
          f"({dict(collections.Counter(j.kinds[k] for k in crit))})")
    for lost in (1, 2, 3, 5, 10):
        f = fragility(j, lost, a.draws, a.seed)
        print(f"  {lost:2d} random part–part contacts lost: a mechanism in {f * a.draws:.0f}/{a.draws} draws")
    print(f"({time.perf_counter() - t:.1f} s)")
    R, r = design.radius_mm, design.small_radius_mm
    print(f"contact slack of the built-in's soft discs (R = {R:g} mm) against a rigid hard disc (r = {r:g} mm):")
    print("  rings  samples  points  spacing mm  sinking mm  sagitta mm  slack mm  × 12 in series, mm")
    for rings in (3, 4, 5, 6, 8):
        for samples in (0, 1, 2):
            n = 6 * rings * (samples + 1)
            s = 2 * math.pi * R / n
            sink = r - math.sqrt(r * r - s * s / 4)
            sag = R * (1 - math.cos(math.pi / n))
            print(f"  {rings:5d}  {samples:7d}  {n:6d}  {s:10.3f}  {sink:10.4f}  {sag:10.4f}  {sink + sag:8.4f}  "
                  f"{12 * (sink + sag):8.2f}")


if __name__ == "__main__":
    main()
