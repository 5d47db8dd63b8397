"""Start-up time of the command line: `granular --help` should answer in well under 0.5 s.

Run:  python benchmarks/bench_cli_startup.py [runs]
Prints the median, min and max wall time of whole-process runs (time.perf_counter).
"""

import argparse
import statistics
import subprocess
import time


def main(runs: int = 15) -> None:
    for args in (["--help"], ["packings", "--json"], ["theta", "P8p-P7p", "--chi", "0.4", "--json"]):
        times = []
        for _ in range(runs):
            t = time.perf_counter()
            subprocess.run(["granular", *args], check=True, capture_output=True)
            times.append(time.perf_counter() - t)
        print(f"granular {' '.join(args):40s} median {statistics.median(times):.3f} s "
              f"(min {min(times):.3f}, max {max(times):.3f}, {runs} runs)")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="?", type=int, default=15, help="whole-process runs per command (default 15)")
    a = ap.parse_args()
    if a.runs < 1:
        ap.error(f"runs {a.runs}: must be at least 1")
    main(a.runs)
