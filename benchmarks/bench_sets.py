"""Benchmarks of the tube and terminal-set computations (prints tables; no asserts on time).

Run from the repository root:  python benchmarks/bench_sets.py [--quick]
"""

from __future__ import annotations

import argparse
import logging
import time
from pathlib import Path

import numpy as np

from mrverify.sets import Ellipsoid, Polytope
from mrverify.tube.discretise import discretise
from mrverify.tube.invariant import maximal_rpi
from mrverify.tube.tube import outer_bound_ratios, tube_polytopes, tube_support

REF = Path(__file__).resolve().parents[1].parent / "shared" / "reference" / "published-code"
A_CT = np.array([[0.0, 1.0, 0.0, 0.0],
                 [0.0, (11.5 + 68.4) / (-23.7), 9.8 / (-23.7), 0.0],
                 [0.0, 0.0, 0.0, 1.0],
                 [0.0, (-58.8 - 234.5) / (-23.7), -208.3 / (-23.7), 0.0]])
B_CT = np.array([[0.0], [12.8 / 23.7], [0.0], [-47.9 / 23.7]])
# the published gains (K.txt, "minus" convention), so that this script runs without the data
K_PUB = {0.5: np.array([0.0, -7.3989, -10.435, -3.7039]),
         0.1: np.array([0.0, -10.49, -14.888, -5.3223])}
HW_PUB = np.array([0.2, 0.1, 0.01, 0.1])
SEMI_PAPER = np.array([0.2, 0.1, 0.05, 0.01])
STATES = ["p_x", "v_x", "theta", "omega"]


def segway(period):
    Ab, Bb = discretise(A_CT, B_CT, period)
    K = -K_PUB[period][None, :]
    return Ab + Bb @ K, K


def median_time(fn, runs):
    ts = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))


def box(hw):
    hw = np.asarray(hw, float)
    return Polytope.from_box(lower=-hw, upper=hw)


def bench_support(runs):
    print("\n## E_N by support functions (Segway, n = 4, N = 10, 9 directions ±e_i, K)")
    A_K, K = segway(0.5)
    W = box(HW_PUB)
    C = np.vstack([np.eye(4), -np.eye(4), K])
    tube_support(A_K, W, C, 10)
    t = median_time(lambda: tube_support(A_K, W, C, 10), runs)
    ts = median_time(lambda: tube_support(A_K, W, C, 10, sound=True), max(5, runs // 20))
    E = Ellipsoid(np.diag(1.0 / SEMI_PAPER**2))
    te = median_time(lambda: tube_support(A_K, E, C, 10), runs)
    print(f"| path | median time |\n|---|---|\n| float, polytope W | {t * 1e3:.3f} ms |"
          f"\n| certified (sound=True) | {ts * 1e3:.3f} ms |\n| float, ellipsoid W | "
          f"{te * 1e3:.3f} ms |\n(median of {runs} runs)")


def bench_polytopes(Nmax, budget):
    print(f"\n## E_k as polytopes, N up to {Nmax}")
    rot = 0.9 * np.array([[np.cos(0.4), -np.sin(0.4)], [np.sin(0.4), np.cos(0.4)]])
    cases = [("2-D rotation 0.9", rot, box([0.1, 0.05]), None, Nmax),
             ("2-D rotation 0.9, max_vertices=24", rot, box([0.1, 0.05]), 24, Nmax),
             ("Segway T=0.5 (4-D), max_vertices=300", segway(0.5)[0], box(HW_PUB), 300, Nmax),
             ("Segway T=0.5 (4-D), no cap (N <= 10: ~9000 vertices at N = 10)", segway(0.5)[0],
              box(HW_PUB), None, min(Nmax, 10))]
    print("(vertex count -1: the template outer bound was not vertex-enumerated: cdd failed)")
    for name, A, W, cap, nmax in cases:
        print(f"\n### {name}\n| N | vertices E_N | facets E_N | exact | time |\n|---|---|---|---|---|")
        for N in (1, 2, 3, 5, 10, 20, 30, 50):
            if N > nmax:
                break
            t0 = time.perf_counter()
            tube = tube_polytopes(A, W, N, max_vertices=cap)
            dt = time.perf_counter() - t0
            print(f"| {N} | {tube.n_vertices[N]} | {tube.n_facets[N]} | {tube.exact[N]} | "
                  f"{dt:.3f} s |")
            if dt > budget:
                print(f"(stopped: {dt:.1f} s > budget {budget} s)")
                break


def bench_terminal():
    print("\n## Terminal sets (maximal RPI inside X ∩ {Kx ∈ V}) for the Segway")
    print("W: published code = its error box; paper = box outer bound of S_e unless stated")
    print("| design | status | bounded | iterations | rows | time | reason |\n|---|---|---|---|---|---|---|")
    for period in (0.5, 0.1):
        A_K, K = segway(period)
        designs = []
        xc = REF / f"parameter_dt_mpc_{period}" / "MPC_X_cntr.txt"
        if xc.is_file():
            XC = np.loadtxt(xc)
            designs.append((f"published code T={period}", box(HW_PUB),
                            Polytope(np.vstack([XC[:, :4], K, -K]), np.r_[XC[:, 4], 25.0, 25.0])))
        Wp = box(SEMI_PAPER)
        if period == 0.5:
            designs.append(("paper Example 1 (X_d = R^n, |v|<=20)", Wp,
                            Polytope(np.vstack([K, -K]), [20.0, 20.0])))
        else:
            designs.append(("paper Example 2 (|theta|<=0.78, |v|<=20)", Wp,
                            Polytope(np.vstack([K, -K, [[0, 0, 1, 0]], [[0, 0, -1, 0]]]),
                                     [20.0, 20.0, 0.78, 0.78])))
        if period == 0.1:
            E = Ellipsoid(np.diag(1.0 / SEMI_PAPER**2))
            for f in (16, 32, 64, 128):
                designs.append((f"paper Example 2, {f}-facet outer bound of S_e",
                                E.outer_polytope(facets=f), designs[-1][2]))
        for name, W, X in designs:
            t0 = time.perf_counter()
            r = maximal_rpi(A_K, W, X, state_names=STATES)
            dt = time.perf_counter() - t0
            rows = r.set.n_facets if r.set is not None else "-"
            print(f"| {name} | {r.status} | {r.bounded} | {r.iterations} | {rows} | {dt:.2f} s | "
                  f"{r.reason[:160]}{'...' if len(r.reason) > 160 else ''} |")


def bench_dimension(runs):
    print("\n## Growth with the state dimension (random stable A_K, rho = 0.8, box W, N = 10)")
    print("| n | support float | support certified | polytopes N=3 (cap 500) vertices | time |")
    print("|---|---|---|---|---|")
    rng = np.random.default_rng(0)
    for n in range(2, 11):
        M = rng.standard_normal((n, n))
        A = M * (0.8 / np.max(np.abs(np.linalg.eigvals(M))))
        W = box(np.full(n, 0.1))
        C = np.vstack([np.eye(n), -np.eye(n)])
        tf = median_time(lambda A=A, W=W, C=C: tube_support(A, W, C, 10), runs)
        tc = median_time(lambda A=A, W=W, C=C: tube_support(A, W, C, 10, sound=True), 3)
        if n <= 6:
            t0 = time.perf_counter()
            tube = tube_polytopes(A, W, 3, max_vertices=500)
            poly = f"{tube.n_vertices[3]} | {time.perf_counter() - t0:.2f} s"
        else:
            poly = "skipped (2^n-vertex W) | -"
        print(f"| {n} | {tf * 1e3:.3f} ms | {tc * 1e3:.2f} ms | {poly} |")


def bench_ratio():
    print("\n## Tightening from polytopic outer bounds of the paper's ellipsoidal S_e (T = 0.5)")
    print("ratio = h(E_k of the outer polytope) / h(E_k of the ellipsoid); >= 1 means sound")
    A_K, K = segway(0.5)
    E = Ellipsoid(np.diag(1.0 / SEMI_PAPER**2))
    C = np.vstack([np.eye(4), K])
    names = STATES + ["K"]
    ratios = outer_bound_ratios(A_K, E, C, 10, facets=(None, 16, 32, 64))
    for f, r in ratios.items():
        label = "box" if f is None else f"{f} facets"
        print(f"\n### {label}\n| k | " + " | ".join(names) + " |\n|---|" + "---|" * len(names))
        for k in (1, 2, 5, 10):
            print(f"| {k} | " + " | ".join(f"{v:.3f}" for v in r[k]) + " |")


def main():
    logging.getLogger("mrverify").setLevel(logging.ERROR)   # cdd recovery notes are not results
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="fewer runs, N up to 10")
    args = ap.parse_args()
    runs = 50 if args.quick else 500
    bench_support(runs)
    bench_ratio()
    bench_terminal()
    bench_dimension(20 if args.quick else 100)
    bench_polytopes(10 if args.quick else 50, 20.0 if args.quick else 60.0)


if __name__ == "__main__":
    main()
