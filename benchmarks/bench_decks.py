"""Accuracy against time for the decks: deck writing and a coarse CalculiX unit cell.

    python benchmarks/bench_decks.py            # prints a table (needs ccx for the runs)
    pytest benchmarks/bench_decks.py            # with pytest-benchmark
"""

from __future__ import annotations

import shutil
import time

from granular_cli.decks import run_unit_cell, unit_cell_deck
from granular_cli.geometry.design import make_design


def bench_deck_writing(cells=(5, 5), mesh_mm=0.6):
    t = time.perf_counter()
    deck = unit_cell_deck(make_design(), cells=cells, mesh_mm=mesh_mm)
    return time.perf_counter() - t, deck.stats


def bench_ccx(mesh_mm=1.2, strain=-0.1):
    res = run_unit_cell(make_design(), mesh_mm=mesh_mm, strain=strain)
    return res.wall_s, res.at(strain), res.converged


def test_deck_writing(benchmark):
    benchmark(lambda: unit_cell_deck(make_design(), cells=(2, 2), mesh_mm=1.0))


if __name__ == "__main__":
    import argparse

    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args()     # --help, and no stray arguments
    dt, stats = bench_deck_writing()
    print(f"5x5 cell deck at 0.6 mm: {dt:.2f} s, {stats}")
    if shutil.which("ccx"):
        for h in (1.2, 1.0):
            wall, s, ok = bench_ccx(h)
            print(f"ccx 1x1 cell, mesh {h} mm, to -0.1: {wall:.1f} s, sigma = {s:.4f} MPa, converged {ok}")
