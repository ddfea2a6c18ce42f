"""Cost of writing a trajectory file against the closed loop that produced it.

Published-code Example 1, the proposed strategy (tube MPC + CLF-CBF QP), runs
of 10 s and 40 s in one process. For each: the loop's wall time, then the time
to write the trajectory as CSV (``Trajectory.save("*.csv")``, columns formatted
in bulk) and as ``.npz``; every time is the best of ``--repeats``; and, for comparison, the row
by row ``numpy.savetxt(fmt="%.17g")`` the CSV writer used before. The issue's
target: the CSV costs less than a fifth of the loop.

Run: ``python benchmarks/bench_trajectory_output.py [--repeats 3] [--durations 10,40]``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from mrverify.control.registry import build_controller
from mrverify.design import load_design
from mrverify.loop.hybrid import simulate
from mrverify.loop.trajectory import read_table

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "segway" / "published-code" / "example1.toml"


def _best(fn, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        tic = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - tic)
    return best


def _savetxt(traj, design, path: Path) -> None:
    columns, table = traj.table(design)
    np.savetxt(path, table, delimiter=",", fmt="%.17g", header=",".join(columns), comments="")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--durations", default="10,40", help="seconds, comma-separated")
    args = parser.parse_args()
    design = load_design(EXAMPLE)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        for duration in (float(s) for s in args.durations.split(",")):
            loop = np.inf
            for _ in range(args.repeats):
                planner, low, _ = build_controller(design, "proposed")
                traj = simulate(design, planner, low, duration=duration)
                loop = min(loop, traj.wall_time)
            csv = _best(lambda tr=traj: tr.save(out / "t.csv", design), args.repeats)
            npz = _best(lambda tr=traj: tr.save(out / "t.npz", design), args.repeats)
            old = _best(lambda tr=traj: _savetxt(tr, design, out / "old.csv"), args.repeats)
            same = all(np.array_equal(read_table(out / f)[1], traj.table(design)[1])
                       for f in ("t.csv", "t.npz"))
            rows.append((duration, len(traj.t), loop, csv, npz, old, same,
                         (out / "t.csv").stat().st_size, (out / "t.npz").stat().st_size))
    print(f"published-code Example 1, proposed strategy; best of {args.repeats} runs and writes\n")
    print("| run | samples | loop [s] | CSV [s] | CSV / loop | npz [s] | npz / loop "
          "| savetxt (before) [s] | savetxt / loop | CSV, npz size [MB] | read back equal |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for d, m, loop, csv, npz, old, same, s_csv, s_npz in rows:
        print(f"| {d:g} s | {m} | {loop:.2f} | {csv:.3f} | {csv / loop:.3f} | {npz:.4f} | "
              f"{npz / loop:.4f} | {old:.3f} | {old / loop:.3f} | {s_csv / 1e6:.1f}, "
              f"{s_npz / 1e6:.1f} | {same} |")
    if len(rows) >= 2:
        (d0, _, l0, c0, n0, o0, *_), (d1, _, l1, c1, n1, o1, *_) = rows[0], rows[-1]
        print(f"\nmarginal cost {d0:g} s -> {d1:g} s: loop {l1 - l0:.2f} s, CSV {c1 - c0:.3f} s, "
              f"npz {n1 - n0:.4f} s, savetxt {o1 - o0:.3f} s")


if __name__ == "__main__":
    main()
