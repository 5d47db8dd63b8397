"""Whole-process time of `granular simulate` on the paper's specimen (μ = 0.1, to ε = −0.2), per seed.

Run:  python benchmarks/bench_specimen_cli.py [--level fine|defaults|r5] [--seeds 0-7] [--runs 3]

The user's figure: the command as typed, start-up, imports, the numba cache's loading and the
writing of its report included (time.perf_counter around each subprocess).  The scenes are made
once in a temporary folder by the command line itself (`granular design`, `granular specimen
--cells 5x3`, `granular scene SPECIMEN --mu 0.1 --strain -0.2 --seed N` with the level's options).
Prints each seed's median, min and max over the runs (one warm-up run first: a machine's first
run compiles the kernels), the iterations of the seed's path, and the median over the seeds
against the < 10 s goal.  Quote medians: a shared machine drifts by several per cent.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

LEVELS = {
    "defaults": [],                                      # 4 rings, Δε 0.02
    "r5": ["--rings", "5", "--d-strain", "0.01"],        # 5 rings, Δε 0.01, no friction pass
    "fine": ["--fine"],                                  # 5 rings, Δε 0.01, one friction pass
}


def _granular(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["granular", *args], check=True, capture_output=True, text=True)


def _seeds(text: str) -> list[int]:
    """'0-7' or '0,2,5' -> the seeds; ValueError naming the value otherwise."""
    try:
        if "-" in text:
            lo, hi = (int(v) for v in text.split("-", 1))
            seeds = list(range(lo, hi + 1))
        else:
            seeds = [int(v) for v in text.split(",")]
    except ValueError:
        seeds = []
    if not seeds or min(seeds) < 0:
        raise ValueError(f"--seeds {text!r}: give seeds ≥ 0 as a range like 0-7 or a list like 0,2,5")
    return seeds


def _refuse(message: str) -> None:
    """One line on stderr and exit code 2, as the CLI does for bad input."""
    print(message, file=sys.stderr)
    raise SystemExit(2)


def main(level: str, seeds: list[int], runs: int) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        _granular("design", "-o", str(d / "design.json"))
        _granular("specimen", str(d / "design.json"), "--cells", "5x3", "-o", str(d / "specimen.json"))
        medians = []
        print(f"granular simulate, the paper's specimen, μ = 0.1, to ε = −0.2, level {level} "
              f"({' '.join(LEVELS[level]) or 'the defaults'}); whole process, {runs} runs per seed after a warm-up")
        for seed in seeds:
            scene = d / f"scene-{seed}.json"
            _granular("scene", str(d / "specimen.json"), "--mu", "0.1", "--strain", "-0.2", "--seed", str(seed),
                      *LEVELS[level], "-o", str(scene))
            report = json.loads(_granular("simulate", str(scene), "--json").stdout)      # the warm-up
            times = []
            for _ in range(runs):
                t = time.perf_counter()
                _granular("simulate", str(scene))
                times.append(time.perf_counter() - t)
            medians.append(statistics.median(times))
            print(f"  seed {seed}: median {medians[-1]:.2f} s (min {min(times):.2f}, max {max(times):.2f}), "
                  f"{sum(report['iterations'])} Newton iterations", flush=True)
        m = statistics.median(medians)
        under = sum(t < 10.0 for t in medians)
        print(f"median over the seeds {m:.2f} s; under the 10 s goal on {under} seed{'' if under == 1 else 's'} "
              f"of {len(medians)}")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--level", default="fine", help=f"the scene's level: {', '.join(sorted(LEVELS))} (default fine)")
    ap.add_argument("--seeds", default="0-7", help="seeds, e.g. 0-7 or 0,2,5 (default 0-7)")
    ap.add_argument("--runs", default="3", help="timed runs per seed (default 3)")
    a = ap.parse_args()
    if a.level not in LEVELS:
        _refuse(f"--level {a.level!r}: valid: {', '.join(sorted(LEVELS))}")
    try:
        seeds = _seeds(a.seeds)
    except ValueError as exc:
        _refuse(str(exc))
    if not a.runs.isdigit() or int(a.runs) < 1:
        _refuse(f"--runs {a.runs!r}: give a whole number of runs ≥ 1")
    try:
        main(a.level, seeds, int(a.runs))
    except subprocess.CalledProcessError as exc:
        sys.exit(f"granular {' '.join(exc.cmd[1:])} failed: {(exc.stderr or '').strip().splitlines()[-1:]}")
