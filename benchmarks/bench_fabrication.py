"""Benchmark: specimen layout + STL print set + DXF fixture, paper specimen and growing crystals.

Run:  python benchmarks/bench_fabrication.py [--max-cells 70] [--repeat 3]

70 × 70 is the largest square crystal whose print set fits ``stl.MAX_TRIANGLES`` at the default
chord error (100 × 100 is refused with one line naming a coarser one).

Times are compute only (everything ``granular export stl|dxf`` produces, as
bytes/text in memory; no disk I/O): the specimen (layout, trimming, document),
every STL file (distinct shapes, all build plates, the assembled specimen) and
the DXF text.  The cost exponent is the slope of log(time) against
log(number of parts) over the growing crystals.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from granular_cli.fabrication import dxf_text, make_specimen, print_set
from granular_cli.geometry.design import make_design


def run(design, cells):
    t0 = time.perf_counter()
    s = make_specimen(design, cells)
    t1 = time.perf_counter()
    ps = print_set(s)
    nbytes = sum(len(data) for _, data in ps.files())
    t2 = time.perf_counter()
    text = dxf_text(s)
    t3 = time.perf_counter()
    return {"cells": cells, "parts": len(s.parts), "specimen_s": t1 - t0, "stl_s": t2 - t1,
            "dxf_s": t3 - t2, "total_s": t3 - t0, "stl_MB": nbytes / 1e6, "dxf_MB": len(text) / 1e6,
            "plates": len(ps.plates)}


def best(design, cells, repeat):
    runs = [run(design, cells) for _ in range(repeat)]
    return min(runs, key=lambda r: r["total_s"])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-cells", type=int, default=70)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    design = make_design()
    run(design, (5, 3))  # warm-up: imports of trimesh, ezdxf
    paper = best(design, (5, 3), args.repeat)
    print("paper specimen (P8'->P7', chi 0.4, R 6 mm, 5x3 periods):")
    print(f"  {paper['parts']} parts  specimen {paper['specimen_s'] * 1e3:.1f} ms  STL {paper['stl_s'] * 1e3:.1f} ms"
          f"  DXF {paper['dxf_s'] * 1e3:.1f} ms  total {paper['total_s'] * 1e3:.1f} ms")
    sizes = [n for n in (10, 20, 40, 70, 100) if n <= args.max_cells]
    print(f"{'cells':>9} {'parts':>7} {'specimen s':>11} {'STL s':>7} {'DXF s':>7} {'total s':>8} {'STL MB':>7} {'plates':>6}")
    rows = []
    for n in sizes:
        r = best(design, (n, n), 1 if n >= 70 else args.repeat)
        rows.append(r)
        print(f"{n:>4}x{n:<4} {r['parts']:>7} {r['specimen_s']:>11.3f} {r['stl_s']:>7.3f} {r['dxf_s']:>7.3f}"
              f" {r['total_s']:>8.3f} {r['stl_MB']:>7.1f} {r['plates']:>6}")
    if len(rows) >= 2:
        x = np.log([r["parts"] for r in rows])
        for key in ("specimen_s", "stl_s", "dxf_s", "total_s"):
            slope = np.polyfit(x, np.log([r[key] for r in rows]), 1)[0]
            print(f"cost exponent ({key[:-2]}): {slope:.2f}")


if __name__ == "__main__":
    main()
