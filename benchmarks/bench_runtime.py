"""The certified runtime's costs (prints two tables, measured in one run).

Run from the repository root:  python benchmarks/bench_runtime.py [--repeat R]

1. The plan monitor's cost per plan against the planner solve it guards, on the plans of a
   closed-loop run (the reset states of the design's scenario, the planner's optimal plans),
   for shipped certificates with a terminal set. The runtime itself runs only certificates
   whose theorem_1 is proved (today: scalar-floor); for the others the benchmark builds the
   same planner and monitor from the certificate's data directly, to show how the monitor's
   cost grows with n, N and the number of rows.
2. The certified runtime's real-time factor (simulated seconds per wall second) against the
   controller built from the design file, on scalar-floor, best of R runs each.
"""

from __future__ import annotations

import argparse
import logging
import statistics
import time
from pathlib import Path

from mrverify.control.registry import build_controller
from mrverify.design import load_design
from mrverify.loop.hybrid import simulate
from mrverify.runtime import CertifiedPlanner, check_plan, load_certified, monitor_table
from mrverify.runtime.data import certificate_data, planner_data
from mrverify.studies import run_one

ROOT = Path(__file__).resolve().parents[1]
CERTS = ["scalar-floor", "double-integrator", "segway-example1", "acc", "cart-pole"]


def monitor_row(name: str) -> tuple:
    cd = certificate_data(ROOT / "certificates" / f"{name}.json")
    design = load_design(ROOT / cd.cert["design"]["path"])
    table = monitor_table(cd)
    planner = CertifiedPlanner(table, planner_data(cd), Q=design.Q, R=design.R, Q_F=design.Q_F,
                               goal=design.goal, convention=design.cost_convention)
    traj, _ = run_one(design, "proposed")
    solves, checks, accepted = [], [], 0
    for x in traj.x_plus:
        tic = time.perf_counter()
        sol = planner.solve(x)
        solves.append(time.perf_counter() - tic)
        if not sol.ok:
            continue
        tic = time.perf_counter()
        d = check_plan(table, x, sol.v)
        checks.append(time.perf_counter() - tic)
        accepted += d.accepted
    ms, mc = statistics.median(solves), statistics.median(checks) if checks else float("nan")
    return (name, table.n, table.horizon, len(table.rows), len(checks), accepted,
            planner.solver, ms * 1e6, mc * 1e6, mc / ms)


def rtf(run, duration: float, repeat: int) -> float:
    best = min(_timed(run) for _ in range(repeat))
    return duration / best


def _timed(run) -> float:
    tic = time.perf_counter()
    run()
    return time.perf_counter() - tic


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    logging.basicConfig(level=logging.WARNING)
    print("plan monitor per plan vs the planner's solve (median over the run's plans)")
    head = ("certificate", "n", "N", "rows", "plans", "accepted", "solver", "solve us",
            "monitor us", "monitor/solve")
    print("  ".join(f"{h:>12}" for h in head))
    for name in CERTS:
        row = monitor_row(name)
        print("  ".join(f"{c:>12.4g}" if isinstance(c, float) else f"{c!s:>12}" for c in row))
    cert = ROOT / "certificates" / "scalar-floor.json"
    tic = time.perf_counter()
    rt = load_certified(cert)
    build_certified = time.perf_counter() - tic
    design = rt.design
    tic = time.perf_counter()
    planner, low, _ = build_controller(design, "proposed")
    build_today = time.perf_counter() - tic
    print(f"\nbuild on {design.name}: certified runtime {build_certified:.2f} s (the checker "
          f"included), today's controller {build_today:.2f} s")

    def today(engine: str):
        planner.reset()
        return simulate(design, planner, low, engine=engine)

    for engine in ("python", "auto"):
        rt.simulate(engine=engine)          # warm (a compiled kernel is built on first use)
        today(engine)
        certified = rtf(lambda e=engine: rt.simulate(engine=e), design.duration, args.repeat)
        todays = rtf(lambda e=engine: today(e), design.duration, args.repeat)
        print(f"real-time factor on {design.name} ({design.duration:g} s simulated, best of "
              f"{args.repeat}, engine {engine}): certified runtime {certified:.1f}x, today's "
              f"controller {todays:.1f}x, ratio {certified / todays:.2f}")

if __name__ == "__main__":
    main()
