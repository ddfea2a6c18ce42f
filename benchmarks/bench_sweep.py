"""A sweep of 10 planner periods on one Segway design: 2 workers against 1, in one run.

    python benchmarks/bench_sweep.py [--design FILE] [--periods T1,T2,...]

Prints the wall time of ``mrverify.sweep.sweep`` with workers = 1 and 2 on the same
periods, their ratio (the issue's target is at least 1.7x on 2 idle cores), the
machine's load average before and after, and checks that both runs give the same rows.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from mrverify.design import load_design
from mrverify.sweep import sweep

ROOT = Path(__file__).resolve().parents[1]
PERIODS = "0.05,0.1,0.15,0.2,0.25,0.3,0.4,0.5,0.75,1"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--design", default=str(ROOT / "examples" / "segway" / "example1.toml"))
    p.add_argument("--periods", default=PERIODS)
    args = p.parse_args()
    design = load_design(args.design)
    periods = args.periods.split(",")
    print(f"design {design.name}, {len(periods)} planner periods, load average {os.getloadavg()[0]:.1f}")
    times, results = {}, {}
    for workers in (1, 2):
        t0 = time.perf_counter()
        results[workers] = sweep(design, periods, workers=workers)
        times[workers] = time.perf_counter() - t0
        print(f"workers = {workers}: {times[workers]:.1f} s wall", flush=True)
    assert [r.claims for r in results[1].rows] == [r.claims for r in results[2].rows], "rows differ"
    print(f"ratio (1 worker / 2 workers): {times[1] / times[2]:.2f}x; load average now "
          f"{os.getloadavg()[0]:.1f}; rows identical")
    print(f"slowest planner period with theorem_1 proved: {results[1].slowest_proved()}")


if __name__ == "__main__":
    main()
