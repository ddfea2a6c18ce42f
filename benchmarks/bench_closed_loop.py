"""Wall time of the proposed closed loop (tube MPC + CLF-CBF QP) on Segway example 1.

Compares ``mrverify.loop.hybrid.simulate`` with the CLF-CBF QP in closed form
against the same loop written the straightforward way, as the authors'
published code did: every 1 ms a cvxpy problem is built and solved, the Lie
derivatives are evaluated with numpy-lambdified expressions and the state is
integrated with numpy arrays (RK4, 2 sub-steps, like the fast loop). The
straightforward loop runs ``--slow-seconds`` (default 1 s) and is extrapolated
linearly to the full duration; its inputs are checked against the fast loop's.

The planner is ``TubeMpc.from_design`` (the tube MPC on ``compute_sets``).

Run: ``python benchmarks/bench_closed_loop.py [--repeats 5] [--slow-seconds 1]``.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import cvxpy as cp
import numpy as np
import sympy

from mrverify.control.low_level.cbf_qp import CbfQp
from mrverify.control.low_level.lie import derive_rows
from mrverify.control.planner.tube_mpc import TubeMpc
from mrverify.design import load_design
from mrverify.design.symbolic import make_symbols
from mrverify.loop.hybrid import simulate
from mrverify.loop.integrate import PlanningFlow

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "segway" / "example1.toml"


def make_planner(design):
    """The proposed strategy's planner: the tube MPC on the design's sets."""
    planner = TubeMpc.from_design(design)
    planner.name = "TubeMpc.from_design"
    return planner


def straightforward(design, planner, seconds):
    """The loop as research code writes it: numpy everywhere, a new cvxpy problem per 1 ms."""
    rows = derive_rows(design)
    args = list(rows.x + rows.xbar + rows.v)
    lam = sympy.lambdify(args, [list(rows.clf_a), rows.clf_b, [list(a) for a in rows.hard_a],
                                list(rows.hard_b)], modules="numpy")
    x_syms = make_symbols(design.states)
    w_sym = sympy.Symbol("w_in", real=True)
    f_np = sympy.lambdify([x_syms, w_sym], list(design.f + design.g * sympy.Matrix([w_sym])), "numpy")
    dt = design.low_level_period
    flow = PlanningFlow(design.A, design.B, dt, 1)
    m = int(round(planner.period / dt))
    x = np.array(design.initial_state, dtype=float)
    xbar, v = x.copy(), np.zeros(design.d)
    us, times, solver = [], [], ""
    start = time.perf_counter()
    for i in range(int(round(seconds / dt))):
        if i % m == 0:
            res = planner.plan(x.copy(), i * dt)
            v, xbar = np.asarray(res.v, dtype=float), np.asarray(res.xbar, dtype=float)
        tic = time.perf_counter()
        a_V, b_V, A_h, b_h = lam(*x, *xbar, *v)
        u, gamma = cp.Variable(design.d), cp.Variable()
        cons = [np.array(a_V) @ u - gamma <= b_V, np.array(A_h) @ u <= np.array(b_h)]
        prob = cp.Problem(cp.Minimize(cp.sum_squares(u) + design.low_level.c1 * cp.square(gamma)), cons)
        prob.solve(solver=cp.CLARABEL)
        solver = prob.solver_stats.solver_name
        times.append(time.perf_counter() - tic)
        us.append(float(u.value[0]))
        w = float(u.value[0] + v[0])
        h = dt / 2
        for _ in range(2):
            k1 = np.array(f_np(x, w))
            k2 = np.array(f_np(x + h / 2 * k1, w))
            k3 = np.array(f_np(x + h / 2 * k2, w))
            k4 = np.array(f_np(x + h * k3, w))
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        xbar = flow.A_d @ xbar + flow.B_d @ v
    return time.perf_counter() - start, np.array(us), np.array(times), solver


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--slow-seconds", type=float, default=1.0)
    opts = parser.parse_args()
    design = load_design(EXAMPLE)
    tic = time.perf_counter()
    planner = make_planner(design)
    t_planner = time.perf_counter() - tic
    tic = time.perf_counter()
    qp = CbfQp.from_design(design)
    t_qp = time.perf_counter() - tic

    walls, cpus, qtimes, ptimes = [], [], [], []
    for r in range(opts.repeats + 1):              # run 0 includes compiling the integrator
        planner.reset()
        tic, cpu = time.perf_counter(), time.process_time()
        traj = simulate(design, planner, qp)
        wall = time.perf_counter() - tic
        if r == 0:
            first = wall
            continue
        walls.append(wall)
        cpus.append(time.process_time() - cpu)
        qtimes.append(traj.qp_solve_time)
        ptimes.append(traj.plan_call_time.sum())
    one = []
    for _ in range(opts.repeats):
        planner.reset()
        tic = time.perf_counter()
        simulate(design, planner, qp, substeps=1)
        one.append(time.perf_counter() - tic)
    q = np.concatenate(qtimes)
    T = design.duration
    fast = float(np.median(walls))

    planner.reset()
    slow_wall, slow_u, slow_q, solver = straightforward(design, planner, opts.slow_seconds)
    k = len(slow_u)
    slow_full = slow_wall * T / opts.slow_seconds
    du = float(np.abs(slow_u - traj.u[:k, 0]).max())

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"Closed loop, {design.name}, {T:g} s ({len(traj.t)} QPs, planner every "
          f"{design.planner_period:g} s), one process, {os.cpu_count()} CPUs visible, load average {load:.2f} at the end")
    print(f"planner: {planner.name}; build {t_planner:.2f} s; CbfQp.from_design {t_qp:.2f} s")
    print()
    print(f"| {'loop':<44} | {'wall [s]':>9} | {'x real time':>11} | {'QP median [us]':>14} | {'QP max [us]':>11} |")
    print(f"|{'-' * 46}|{'-' * 11}|{'-' * 13}|{'-' * 16}|{'-' * 13}|")
    print(f"| {f'mrverify simulate, median of {len(walls)} runs':<44} | {fast:9.3f} | {T / fast:11.1f} "
          f"| {np.median(q) * 1e6:14.2f} | {q.max() * 1e6:11.1f} |")
    print(f"| {'  best run':<44} | {min(walls):9.3f} | {T / min(walls):11.1f} | {'':14} | {'':11} |")
    print(f"| {'  CPU time of the process, median':<44} | {np.median(cpus):9.3f} | {T / np.median(cpus):11.1f} | {'':14} | {'':11} |")
    print(f"| {'  RK4 with 1 sub-step instead of 2, median':<44} | {np.median(one):9.3f} | {T / np.median(one):11.1f} | {'':14} | {'':11} |")
    print(f"| {'  first run (compiles the integrator)':<44} | {first:9.3f} | {T / first:11.1f} | {'':14} | {'':11} |")
    print(f"| {f'straightforward, cvxpy/{solver} per step, {opts.slow_seconds:g} s x {T / opts.slow_seconds:g}':<44} "
          f"| {slow_full:9.2f} | {T / slow_full:11.2f} | {np.median(slow_q) * 1e6:14.0f} | {slow_q.max() * 1e6:11.0f} |")
    print()
    print(f"speed-up over the straightforward loop: {slow_full / fast:.0f}x; "
          f"target 50x faster than real time: {'met' if T / fast >= 50 else 'NOT met'} ({T / fast:.0f}x)")
    print(f"time split (median run): low-level QP {np.median([t.sum() for t in qtimes]):.3f} s, planner "
          f"{np.median(ptimes):.3f} s, integration + logging {fast - np.median([t.sum() for t in qtimes]) - np.median(ptimes):.3f} s")
    print(f"per-QP time (all {len(q)} timed calls): median {np.median(q) * 1e6:.2f} us, "
          f"p99 {np.percentile(q, 99) * 1e6:.2f} us, max {q.max() * 1e6:.0f} us")
    print(f"check: max |u_straightforward - u_mrverify| over the first {opts.slow_seconds:g} s = {du:.2e}")


if __name__ == "__main__":
    main()
