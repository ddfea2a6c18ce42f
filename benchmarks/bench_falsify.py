"""Simulation throughput for falsification (issue 9's performance items), ratios in one run.

1. One trial, Example 1 (paper parameters) proposed strategy: the marginal
   rate ``(40 s - 10 s) / (wall(40 s) - wall(10 s))`` so start-up cancels,
   with and without writing the trajectory CSV, for the low-level flow in
   Python (``engine="python"``) and compiled (``engine="numba"``,
   :mod:`mrverify.loop.compiled`); and the compiled kernel's start-up in a new
   process, compiling into an empty cache and then loading from it.
2. Campaigns on Example 2 (published-code parameters), proposed strategy:
   simulated seconds per wall second, serial unbatched (``loop.hybrid``, one
   trial after the other) against batched (``loop.batch``) in one process, each
   with the low-level flow in Python and compiled (numba), and campaigns
   (``falsify.campaign``, random trials: decoding and the property monitors
   included) in Python on 1 process, numba on 1 and on ``--workers``
   processes, each with its start-up (imports, sets, planners per worker) and
   marginal (the difference between 3N and N trials, so start-up cancels);
   the load average before and after each of ``--repeats`` runs, and per row the
   simulated seconds per CPU second (this process and the pool's workers), which
   other users of the cores disturb less than the wall rate.
3. Cost per trial-second as the planner rate and the horizon grow (batched).

The machine's cores may be shared: every figure is a ratio measured in the
same run, and absolute rates vary with load.

Run: ``python benchmarks/bench_falsify.py [--trials 128] [--workers 2] [--batch 32]
[--repeats 3]``.
"""

from __future__ import annotations

import argparse
import logging
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from mrverify.control.registry import build_controller
from mrverify.design import load_design
from mrverify.falsify.campaign import run_campaign
from mrverify.falsify.evaluate import Evaluator, Setup, default_attacked
from mrverify.loop import compiled
from mrverify.loop.batch import simulate_batch
from mrverify.loop.hybrid import simulate

SEGWAY = Path(__file__).resolve().parents[1] / "examples" / "segway"
EX1 = SEGWAY / "example1.toml"
EX2 = SEGWAY / "published-code" / "example2.toml"


def _wall(fn) -> float:
    tic = time.perf_counter()
    fn()
    return time.perf_counter() - tic


_STARTUP = """
import sys, time
from mrverify.control.low_level.cbf_qp import CbfQp
from mrverify.design import load_design
design = load_design(sys.argv[1])
low = CbfQp.from_design(design)
tic = time.perf_counter()
from mrverify.loop import compiled
compiled.kernel(design, low)
print(time.perf_counter() - tic)
"""


def kernel_startup() -> tuple[float, float]:
    """Seconds to get Example 1's kernel in a new process: compiling it, then from the cache."""
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "MRVERIFY_CACHE_DIR": cache}

        def once():
            out = subprocess.run([sys.executable, "-c", _STARTUP, str(EX1)], env=env, check=True,
                                 capture_output=True, text=True)
            return float(out.stdout.split()[-1])

        return once(), once()


def one_trial() -> None:
    design = load_design(EX1)
    planner, low, _ = build_controller(design, "proposed")

    def single(T, write, engine):
        planner.reset()
        tic = time.perf_counter()
        traj = simulate(design, planner, low, duration=T, engine=engine)
        if write:
            traj.to_csv(Path(tempfile.mkdtemp()) / "traj.csv", design)
        return time.perf_counter() - tic, traj

    print("1. one trial, Example 1 proposed, loop.hybrid (marginal rate, 40 s - 10 s)")
    for engine in ("python", "numba"):
        single(1.0, False, engine)               # warm-up (numba: loads or compiles the kernel)
        for write in (False, True):
            t10 = min(single(10.0, write, engine)[0] for _ in range(3))
            t40 = min(single(40.0, write, engine)[0] for _ in range(3))
            print(f"   engine {engine:6s} {'with' if write else 'without'} writing the CSV: "
                  f"10 s: {t10:.3f} s, 40 s: {t40:.3f} s, marginal {30.0 / (t40 - t10):.0f}x "
                  "real time")
        wall, traj = single(10.0, False, engine)
        print(f"   engine {engine:6s} 10 s run: planner calls {traj.plan_call_time.sum():.3f} s of "
              f"{wall:.3f} s ({len(traj.plan_t)} solves, {type(planner._qp).__name__})")
    compile_s, hit_s = kernel_startup()
    print(f"   numba kernel start-up in a new process: compile {compile_s:.2f} s (empty cache), "
          f"cache hit {hit_s:.2f} s (numba's import included)")


def _starts(design, count, seed=0):
    rng = np.random.default_rng(seed)
    x0 = np.tile(design.initial_state, (count, 1))
    x0[:, 0] = rng.uniform(-3.0, 3.0, count)
    return x0


def _cpu() -> float:
    """CPU seconds of this process and its waited-for children (a campaign's pool workers)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def campaigns(trials: int, workers: int, batch: int, repeats: int = 1) -> None:
    design = load_design(EX2)
    T = design.duration
    x0 = _starts(design, trials)
    planner, low, _ = build_controller(design, "proposed")
    lanes = Evaluator(Setup(str(EX2), "proposed", T, batch, 1e-6, default_attacked("proposed")))
    compiled.kernel(design, low)                    # compile (or load) outside the timings

    spent: list[float] = []
    heads: list[float] = []

    def timed(fn):                      # wall seconds; the CPU seconds go to ``spent``
        c0 = _cpu()
        wall = _wall(fn)
        spent.append(_cpu() - c0)
        return wall

    def serial(engine):
        return timed(lambda: [(planner.reset(), simulate(design, planner, low, duration=T, x0=x,
                                                         engine=engine)) for x in x0])

    def batched(engine):
        return timed(lambda: [simulate_batch(design, lanes.planners, low, x0[s:s + batch],
                                             duration=T, vector_min=1, engine=engine)
                              for s in range(0, trials, batch)])

    def campaign(count, engine, procs):
        return timed(lambda: run_campaign(str(EX2), controller="proposed", trials=count, seed=0,
                                          workers=procs, batch=batch, optimiser="none",
                                          duration=T, engine=engine))

    print(f"2. Example 2 proposed, trials of {T:g} s, planner QP {type(planner._qp).__name__} "
          f"(ratios to serial unbatched python in the same run)")
    for rep in range(repeats):
        load = os.getloadavg()
        spent.clear()
        rows = [(f"serial unbatched (loop.hybrid) python, {trials} trials", trials,
                 serial("python")),
                (f"serial unbatched (loop.hybrid) numba, {trials} trials", trials, serial("numba")),
                (f"batched python, 1 process, batch {batch}, {trials} trials", trials,
                 batched("python")),
                (f"batched numba, 1 process, batch {batch}, {trials} trials", trials,
                 batched("numba"))]
        for engine, procs in (("python", 1), ("numba", 1), ("numba", workers)):
            # untimed: what the first campaign of a kind builds and later ones reuse in this
            # process (the evaluator, which forked workers inherit, and sympy's caches) would
            # otherwise be start-up in the N-trial run only and inflate the marginal rate
            run_campaign(str(EX2), controller="proposed", trials=batch, seed=1, workers=1,
                         batch=batch, optimiser="none", duration=T, engine=engine)
            small, large = campaign(trials, engine, procs), campaign(3 * trials, engine, procs)
            rows += [(f"campaign {engine}, {procs} worker(s), {trials} trials, with start-up",
                      trials, small),
                     (f"campaign {engine}, {procs} worker(s), marginal ({3 * trials} - {trials})",
                      2 * trials, large - small)]
            spent[-1] -= spent[-2]                  # the marginal CPU seconds
        print(f"   run {rep + 1}/{repeats}, load average {load[0]:.2f} before, "
              f"{os.getloadavg()[0]:.2f} after ({os.cpu_count()} cores)")
        base = trials * T / rows[0][2]
        for (name, sims, wall), cpu in zip(rows, spent, strict=True):
            rate = sims * T / wall
            print(f"   {name:60s} {wall:7.2f} s {rate:7.0f} sim-s/s {rate / base:6.2f}x "
                  f"{sims * T / cpu:6.0f} sim-s/CPU-s")
        head = rows[-1][1] * T / rows[-1][2]
        heads.append(head)
        print(f"   => campaign numba on {workers} workers, batched (marginal): {head:.0f} sim-s/s, "
              f"{head / base:.1f}x serial unbatched python ({base:.0f} sim-s/s); issue 9's target "
              f"is 1000 sim-s/s")
    if repeats > 1:
        heads.sort()
        print(f"   => over {repeats} runs, campaign numba on {workers} workers (marginal): median "
              f"{heads[len(heads) // 2]:.0f} sim-s/s, min {heads[0]:.0f}, max {heads[-1]:.0f}")
    for engine in ("python", "numba"):
        planner.reset()
        traj = simulate(design, planner, low, duration=T, x0=x0[0], engine=engine)
        print(f"   one trial ({engine}): planner calls {traj.plan_call_time.sum():.3f} s of "
              f"{traj.wall_time:.3f} s ({len(traj.plan_t)} planner solves per {T:g} s)")


def scaling(batch: int) -> None:
    design = load_design(EX2)
    T = 1.0
    x0 = _starts(design, batch, seed=1)
    print(f"3. cost per trial-second, batched ({batch} trials of {T:g} s)")
    for rate in (10.0, 20.0):
        for N in (10, 20, 40):
            built = [build_controller(design, "proposed", rate_hz=rate, horizon=N)
                     for _ in range(batch)]
            wall = _wall(lambda b=built: simulate_batch(design, [p for p, _, _ in b], b[0][1], x0,
                                                        duration=T, vector_min=1))
            print(f"   planner {rate:4.0f} Hz, N = {N:3d}: {1e3 * wall / (batch * T):6.2f} ms "
                  f"per trial-second")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--trials", type=int, default=128)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--batch", type=int, default=32)
    p.add_argument("--only", choices=("1", "2", "3"), help="run one section")
    p.add_argument("--repeats", type=int, default=1, help="runs of section 2 (load varies)")
    args = p.parse_args()
    logging.getLogger("mrverify").setLevel(logging.ERROR)
    if args.only == "1":
        return one_trial()
    if args.only == "2":
        return campaigns(args.trials, args.workers, args.batch, args.repeats)
    one_trial()
    campaigns(args.trials, args.workers, args.batch, args.repeats)
    scaling(args.batch // 2)


if __name__ == "__main__":
    main()
