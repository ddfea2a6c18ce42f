"""Per-solve wall time of the planners: tube MPC, linear and nonlinear MPC baselines.

Run from the repository root::

    python benchmarks/bench_planners.py [--solves 30] [--starts 200]

The first table compares the two solvers of the same QP in one run: the sparse
QP on Clarabel and the condensed QP on DAQP (``solver="daqp"``, warm-started
from the previous working set, and cold), along the nominal closed loop and
from ``--starts`` seeded random initial states (what a falsification campaign
asks; infeasible ones included), with the ratio Clarabel / DAQP of the median
``plan`` wall time.

Every planner is built once and then asked to plan along its own nominal
closed loop from the design's initial state (the linear ones on their
planning model, the nonlinear one on its RK4 model), so that the states are
the ones a simulation would see. "wall" is the whole ``plan`` call, "solver"
the solver's own time. The tube MPC is also timed with its cvxpy form built
once and with a cvxpy problem rebuilt at every solve (as the published code did).

Sets: ``mrverify.tube.sets_for_design.compute_sets``.
"""

from __future__ import annotations

import argparse
import logging
import time
from pathlib import Path

import numpy as np

from mrverify.control.planner._qp_mpc import build_cvxpy_problem, solve_cvxpy
from mrverify.control.planner.baselines import LinearMpc, NonlinearMpc, casadi_installed
from mrverify.control.planner.mpc_sets import MpcSets, resample_tightening
from mrverify.control.planner.qp_dense import DenseMpcQp
from mrverify.control.planner.tube_mpc import TubeMpc
from mrverify.design import load_design

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "segway"


def design_sets(design) -> tuple[MpcSets, str]:
    from mrverify.tube.sets_for_design import compute_sets

    return MpcSets.coerce(compute_sets(design)), "compute_sets"


def linear_loop(mpc, x0: np.ndarray, solves: int) -> list:
    s = mpc.sets
    A_bar = s.A_K - s.B_K @ s.K
    x, out = x0.copy(), []
    for k in range(solves):
        r = mpc.plan(x, k * mpc.period)
        out.append(r)
        x = A_bar @ x + s.B_K @ r.v
    return out


def nonlinear_loop(mpc, x0: np.ndarray, solves: int) -> list:
    x, out = x0.copy(), []
    for k in range(solves):
        r = mpc.plan(x, k * mpc.period)
        out.append(r)
        x = np.asarray(mpc.step(x, r.v)).ravel()
    return out


def cvxpy_rebuilt_loop(mpc: TubeMpc, x0: np.ndarray, solves: int) -> list:
    s = mpc.sets
    A_bar = s.A_K - s.B_K @ s.K
    x, out = x0.copy(), []
    for _ in range(solves):
        start = time.perf_counter()
        problem, p, X, V = build_cvxpy_problem(s, mpc.weights)
        p.value = x
        sol = solve_cvxpy(problem, X, V)
        wall = time.perf_counter() - start
        out.append((sol.ok, wall, sol.solve_time))
        x = A_bar @ x + s.B_K @ (sol.v[0] + s.K @ sol.x[0])
    return out


def row(table, planner, example, rate, N, build, results) -> None:
    if results and not isinstance(results[0], tuple):
        results = [(r.ok, r.wall_time, r.solve_time) for r in results]
    ok = sum(1 for r in results if r[0])
    wall = np.array([r[1] for r in results]) * 1e3
    solver = np.array([r[2] for r in results]) * 1e3
    table.append((planner, example, f"{rate:g}", str(N), f"{build * 1e3:.1f}",
                  f"{np.median(wall):.2f}", f"{wall.max():.2f}", f"{np.nanmedian(solver):.2f}",
                  f"{ok}/{len(results)}"))


def timed(build):
    start = time.perf_counter()
    obj = build()
    return obj, time.perf_counter() - start


def state_box(sets: MpcSets, x0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bounding box of the state rows at k = 0 (2 max(|x0|, 1) along unbounded directions)."""
    from scipy.optimize import linprog

    lo, hi = -2 * np.maximum(np.abs(x0), 1.0), 2 * np.maximum(np.abs(x0), 1.0)
    G, h = sets.state_rows, sets.state_rhs[0]
    for i in range(sets.n if G.shape[0] else 0):
        for sign, out in ((1.0, hi), (-1.0, lo)):
            c = np.zeros(sets.n)
            c[i] = -sign
            r = linprog(c, A_ub=G, b_ub=h, bounds=[(None, None)] * sets.n)
            if r.status == 0:
                out[i] = -sign * r.fun
    return lo, hi


def random_starts(sets: MpcSets, x0: np.ndarray, count: int, seed: int = 0) -> np.ndarray:
    lo, hi = state_box(sets, np.asarray(x0, dtype=float))
    rng = np.random.default_rng(seed)
    radius = rng.uniform(0.02, 1.2, size=(count, 1))
    return (lo + hi) / 2 + radius * (hi - lo) / 2 * rng.uniform(-1, 1, size=(count, sets.n))


def starts_loop(mpc, starts: np.ndarray) -> list:
    out = []
    for x in starts:
        mpc.reset()  # cold, as a new trial
        out.append(mpc.plan(x, 0.0))
    return out


def compare_solvers(label: str, example: str, rate: float, build, x0: np.ndarray,
                    solves: int, starts: int) -> tuple:
    """One row: Clarabel vs DAQP (warm, cold) medians along the loop and from random starts."""
    clar, daqp_warm, daqp_cold = build("clarabel"), build("daqp"), build("daqp")
    inner = getattr(daqp_cold, "_mpc", daqp_cold)
    inner._qp.warm = False
    qp = getattr(daqp_warm, "_mpc", daqp_warm)._qp
    assert isinstance(qp, DenseMpcQp)
    med = {}
    for name, mpc in (("clarabel", clar), ("warm", daqp_warm), ("cold", daqp_cold)):
        res = linear_loop(mpc, x0, solves)
        med[name] = (np.median([r.wall_time for r in res]) * 1e3, sum(r.ok for r in res))
    xs = random_starts(clar.sets, x0, starts)
    rs = {name: starts_loop(mpc, xs) for name, mpc in (("clarabel", clar), ("daqp", daqp_warm))}
    feasible = np.array([r.ok for r in rs["clarabel"]])

    def median_ms(name, mask):
        times = [r.wall_time for r, m in zip(rs[name], mask, strict=True) if m]
        return np.median(times) * 1e3 if times else float("nan")

    feas = (median_ms("clarabel", feasible), median_ms("daqp", feasible))
    infeas = (median_ms("clarabel", ~feasible), median_ms("daqp", ~feasible))
    fb = sum(1 for r in rs["daqp"] if r.ok and r.note != "solver: daqp")
    nV, m = qp.size
    return (label, example, f"{rate:g}", str(clar.horizon), f"{nV}x{m}",
            f"{med['clarabel'][0]:.3f}", f"{med['warm'][0]:.3f}", f"{med['cold'][0]:.3f}",
            f"{med['clarabel'][0] / med['warm'][0]:.1f}x",
            f"{feas[0]:.3f}", f"{feas[1]:.3f}", f"{feas[0] / feas[1]:.1f}x",
            f"{infeas[0]:.3f}", f"{infeas[1]:.3f}", f"{int(feasible.sum())}/{starts}", str(fb))


def solver_table(args) -> None:
    pub2 = load_design(EXAMPLES / "published-code" / "example2.toml")
    ex1 = load_design(EXAMPLES / "example1.toml")
    ex2 = load_design(EXAMPLES / "example2.toml")
    rows = []
    for d, tag in ((ex1, "example1"), (ex2, "example2"), (pub2, "example2 published")):
        s, _ = design_sets(d)
        rows.append(compare_solvers("tube MPC", tag, 1 / d.planner_period,
                                    lambda solver, d=d, s=s: TubeMpc.from_design(d, s, solver=solver),
                                    np.asarray(d.initial_state, dtype=float), args.solves,
                                    args.starts))
    for d, tag, rate, N, tight in ((pub2, "example2 published", 10, 10, "design-time"),
                                   (pub2, "example2 published", 20, 20, "design-time"),
                                   (pub2, "example2 published", 100, 100, "design-time"),
                                   (ex1, "example1", 20, 100, False)):
        rows.append(compare_solvers(
            f"linear MPC ({tight or 'none'})", tag, rate,
            lambda solver, d=d, r=rate, n=N, t=tight: LinearMpc.from_design(
                d, rate_hz=r, horizon=n, tightening=t, solver=solver),
            np.asarray(d.initial_state, dtype=float), args.solves, args.starts))
    head = ("planner", "example", "Hz", "N", "DAQP size", "loop Clarabel ms", "DAQP warm ms",
            "DAQP cold ms", "ratio", "feasible starts Clarabel ms", "DAQP ms", "ratio",
            "infeasible starts Clarabel ms", "DAQP+Clarabel ms", "feasible", "declined")
    print_table(head, rows)
    print("note: medians of the whole plan() call; 'loop' = the nominal closed loop from the "
          "design's initial state, 'starts' = seeded random starts, each after reset(); "
          "'declined' = feasible starts where DAQP's answer was not used; an infeasible start "
          "costs DAQP's solve and then Clarabel's, whose status is reported)")
    print()


def print_table(head, table) -> None:
    widths = [max(len(str(r[i])) for r in [head, *table]) for i in range(len(head))]
    for r in [head, tuple("-" * w for w in widths), *table]:
        print("  ".join(str(c).ljust(w) for c, w in zip(r, widths, strict=True)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--solves", type=int, default=30, help="solves per planner (QP)")
    ap.add_argument("--nmpc-solves", type=int, default=10, help="solves per nonlinear MPC")
    ap.add_argument("--starts", type=int, default=200, help="random starts per planner (DAQP table)")
    ap.add_argument("--solvers-only", action="store_true", help="only the Clarabel vs DAQP table")
    args = ap.parse_args()
    logging.getLogger("mrverify").setLevel(logging.ERROR)  # fallbacks are counted in "ok"
    solver_table(args)
    if args.solvers_only:
        return
    ex1 = load_design(EXAMPLES / "example1.toml")
    ex2 = load_design(EXAMPLES / "example2.toml")
    table, notes = [], []
    sets = {}
    for d in (ex1, ex2):
        sets[d.name], source = design_sets(d)
        notes.append(f"{d.name}: tube sets from {source}")
        for backend in ("clarabel", "cvxpy"):
            mpc, tb = timed(lambda d=d, b=backend: TubeMpc.from_design(d, sets[d.name], backend=b,
                                                                      solver="clarabel"))
            label = "tube MPC, Clarabel direct" if backend == "clarabel" else "tube MPC, cvxpy built once"
            row(table, label, d.name[-8:], 1 / d.planner_period, d.horizon, tb,
                linear_loop(mpc, d.initial_state, args.solves))
        row(table, "tube MPC, cvxpy rebuilt per solve", d.name[-8:], 1 / d.planner_period,
            d.horizon, 0.0, cvxpy_rebuilt_loop(mpc, d.initial_state, args.solves))
    # Example 1: no state constraints, the paper's baselines without tightening
    for rate, N in ((20, 100), (100, 500)):
        mpc, tb = timed(lambda r=rate, n=N: LinearMpc.from_design(ex1, rate_hz=r, horizon=n,
                                                                  tightening=False,
                                                                  solver="clarabel"))
        row(table, "linear MPC, no tightening", "example1", rate, N, tb,
            linear_loop(mpc, ex1.initial_state, args.solves))
    # Example 2: 1 s windows, the 10 Hz tube applied at the same times
    for rate, N in ((10, 10), (20, 20), (100, 100)):
        base = MpcSets.untightened(ex2, period=1 / rate, horizon=N)
        s = resample_tightening(sets[ex2.name], design_period=ex2.planner_period, base=base,
                                period=1 / rate)
        mpc, tb = timed(lambda r=rate, n=N, s=s: LinearMpc.from_design(
            ex2, rate_hz=r, horizon=n, sets=s, tightening="design-time", solver="clarabel"))
        row(table, "linear MPC, design-time tightening", "example2", rate, N, tb,
            linear_loop(mpc, ex2.initial_state, args.solves))
    try:  # the tube rebuilt at the baseline's period (W added at every fine step)
        for rate, N in ((20, 20), (100, 100)):
            mpc, tb = timed(lambda r=rate, n=N: LinearMpc.from_design(ex2, rate_hz=r, horizon=n,
                                                                      tightening="rate",
                                                                      solver="clarabel"))
            row(table, "linear MPC, rate tightening", "example2", rate, N, tb,
                linear_loop(mpc, ex2.initial_state, args.solves))
        notes.append("rate tightening: build includes compute_sets at that period; "
                     "ok = 0 means the tightened problem is infeasible (fallback used)")
    except ImportError as exc:
        notes.append(f"rate tightening skipped: {exc}")
    if casadi_installed():
        for rate, N in ((20, 100), (100, 500)):
            mpc, tb = timed(lambda r=rate, n=N: NonlinearMpc.from_design(ex1, rate_hz=r, horizon=n))
            row(table, "nonlinear MPC (IPOPT)", "example1", rate, N, tb,
                nonlinear_loop(mpc, ex1.initial_state, args.nmpc_solves))
    else:
        notes.append("casadi not installed: nonlinear MPC skipped (pip install mrverify[nmpc])")
    head = ("planner", "example", "Hz", "N", "build ms", "median ms", "max ms", "solver ms", "ok")
    print_table(head, table)
    for note in notes:
        print("note:", note)


if __name__ == "__main__":
    main()
