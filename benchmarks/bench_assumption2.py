"""Assumption 2 (issue 10): time to certify and to check per Segway design, boxes and time of
branch and bound against the number of states, and 1 worker against 2 (prints tables).

Run from the repository root:  python benchmarks/bench_assumption2.py [--quick]

Targets (issue 10): certify < 60 s and check < 10 s per Segway design on 2 cores. The
growth study uses chains of n = 2..5 integrators (planning model equal to the system,
U = R) with the error ellipsoid of the repair LMI, where the condition holds with a
margin, and branch and bound alone (no SOS). Ratios (1 worker, 2 workers, a local Dask
cluster of 2 workers) for certify's branch and bound and for the checker's leaves are
measured in one run, on the n = 4 chain with a binding box budget (``--only workers``).
"""

from __future__ import annotations

import argparse
import logging
import time
from pathlib import Path

from mrverify.certify.assumption2.bnb import Budget, branch_and_bound
from mrverify.certify.assumption2.claims import assumption_2_claim
from mrverify.certify.assumption2.condition import derive_condition
from mrverify.certify.assumption2.repair import repair_error_set, repaired_toml
from mrverify.check.claims.assumption_2 import check
from mrverify.design import load_design, load_design_bytes

ROOT = Path(__file__).resolve().parents[1]
SEGWAY = ["example1.toml", "example2.toml", "published-code/example1.toml", "published-code/example2.toml"]


def chain(n: int) -> str:
    """A design file of the chain of n integrators x_i' = x_{i+1}, x_n' = w."""
    states = [f"x{i}" for i in range(n)]
    f = [f'"{states[i + 1]}"' for i in range(n - 1)] + ['"0"']
    g = ", ".join('["0"]' for _ in range(n - 1)) + ', ["1"]'
    A = [[1.0 if j == i + 1 else 0.0 for j in range(n)] for i in range(n)]
    B = [[0.0] for _ in range(n - 1)] + [[1.0]]
    ones = ", ".join(["1.0"] * n)
    return f"""name = "chain{n}"
[system]
states = {states!r}
inputs = ["w"]
f = [{", ".join(f)}]
g = [{g}]
[planning_model]
A = {A!r}
B = {B!r}
[timing]
planner_period = 0.1
low_level_period = 0.001
[sets]
X_c = "unbounded"
X_d = "unbounded"
U = "unbounded"
V = {{ lower = [-1.0], upper = [1.0] }}
[sets.S_e]
ellipsoid = {{ semi_axes = [{", ".join(["0.5"] * n)}] }}
[sets.S_e_outer]
kind = "box"
[planner]
horizon = 5
Q = [{ones}]
R = [1.0]
Q_F = [{ones}]
goal = [{", ".join(["0.0"] * n)}]
[planner.K]
gain = [[{", ".join(["-1.0"] * n)}]]
convention = "plus"
[low_level]
c1 = 0.01
c2 = 1.0
Q_v = [{ones}]
alpha_e = 1.0
[simulation]
initial_state = [{", ".join(["0.0"] * n)}]
duration = 1.0
[verification]
domain = {{ lower = [{", ".join(["-1.0"] * n)}], upper = [{", ".join(["1.0"] * n)}] }}
"""


def segway_table() -> None:
    print("| design | variables | assumption_2 | certify (s) | check (s) |")
    print("|---|---|---|---|---|")
    for rel in SEGWAY:
        design = load_design(ROOT / "examples" / "segway" / rel)
        t0 = time.perf_counter()
        claim = assumption_2_claim(design)
        t1 = time.perf_counter()
        ok, _ = check(claim, design)
        t2 = time.perf_counter()
        assert ok
        print(f"| {rel} | {len(claim['evidence']['condition']['variables'])} | {claim['status']} | "
              f"{t1 - t0:.2f} | {t2 - t1:.2f} |")


def growth_table(ns, budget: Budget) -> dict:
    print("\n| n | variables | status | boxes | leaves | seconds | check (s) |")
    print("|---|---|---|---|---|---|---|")
    conds = {}
    for n in ns:
        design = _chain_design(n)
        cond = derive_condition(design)
        conds[n] = (design, cond)
        t0 = time.perf_counter()
        res = branch_and_bound(cond, budget)
        t1 = time.perf_counter()
        leaves = sum(v for k, v in res.counts.items() if k != "split")
        processed = res.counts["split"] + leaves - res.counts["open"]
        status = "failed" if res.witness else ("proved" if res.counts["open"] == 0 else "inconclusive")
        claim = _claim_of(cond, res, status)
        t2 = time.perf_counter()
        ok, _ = check(claim, design)
        t3 = time.perf_counter()
        print(f"| {n} | {cond.dim} | {status} | {processed} | {leaves} | {t1 - t0:.2f} | "
              f"{t3 - t2:.2f}{'' if ok else ' REJECTED'} |")
    return conds


def _claim_of(cond, res, status):
    from mrverify.certify.assumption2.claims import _condition_json

    return {"id": "assumption_2", "status": status, "remaining": None if status == "proved" else "open",
            "evidence": {"condition": _condition_json(cond), "tree": list(res.nodes), "witness": None}}


def _chain_design(n: int):
    text = chain(n)
    base = load_design_bytes(text.encode(), f"chain{n}.toml")
    return load_design_bytes(repaired_toml(text, repair_error_set(base, lam=0.2)).encode(), f"chain{n}r.toml")


def _timed(design, cond, budget: Budget, kw: dict) -> tuple:
    t0 = time.perf_counter()
    res = branch_and_bound(cond, budget, **kw)
    t1 = time.perf_counter()
    status = "proved" if res.counts["open"] == 0 and res.witness is None else "inconclusive"
    claim = _claim_of(cond, res, status)
    t2 = time.perf_counter()
    verdict = check(claim, design, **kw)
    return t1 - t0, time.perf_counter() - t2, res.nodes, verdict


def workers_table(design, budget: Budget) -> dict:
    """Certify's branch and bound and the checker's leaves: 1 worker, 2 workers, Dask local:2.

    Every run but the last starts its own pool or cluster, so its ratio includes the
    start-up; the last uses a cluster started beforehand (the steady state). The
    tree must be the same in every run (the box budget binds, not the time) and so must
    the checker's verdict.
    """
    import contextlib
    import importlib.util

    cond = derive_condition(design)
    runs = [("1 worker", {"workers": 1}), ("2 workers", {"workers": 2})]
    stack = contextlib.ExitStack()
    if importlib.util.find_spec("distributed") is not None:
        from distributed import LocalCluster

        runs.append(("Dask local:2 (started per run)", {"dask": "local:2"}))
        running = stack.enter_context(LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                                   dashboard_address=":0"))
        runs.append(("Dask, a running cluster of 2", {"dask": running.scheduler_address}))
    out = {}
    with stack:
        for label, kw in runs:
            out[label] = _timed(design, cond, budget, kw)
    b_bnb, b_chk, b_nodes, b_verdict = out["1 worker"]
    leaves = sum(1 for node in b_nodes if "leaf" in node)
    print(f"\n{cond.dim} variables, {leaves} leaves, verdict: {b_verdict[1][:60]}")
    print("\n| run | certify B&B (s) | ratio | check (s) | ratio | same tree | same verdict |")
    print("|---|---|---|---|---|---|---|")
    for label, (t_b, t_c, nodes, verdict) in out.items():
        print(f"| {label} | {t_b:.2f} | {t_b / b_bnb:.2f} | {t_c:.2f} | {t_c / b_chk:.2f} | "
              f"{nodes == b_nodes} | {verdict == b_verdict} |")
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="n = 2..3 and a small budget")
    parser.add_argument("--only", choices=["segway", "growth", "workers"], help="one table only")
    parser.add_argument("--workers-n", type=int, default=4, help="chain length of the workers table (4)")
    parser.add_argument("--workers-boxes", type=int, default=40_000, help="its box budget (40000)")
    args = parser.parse_args()
    logging.basicConfig(level=logging.WARNING)
    logging.getLogger("distributed").setLevel(logging.WARNING)
    if args.only in (None, "segway"):
        segway_table()
    if args.only in (None, "growth"):
        ns = (2, 3) if args.quick else (2, 3, 4, 5)
        growth_table(ns, Budget(boxes=20_000 if args.quick else 100_000, seconds=60 if args.quick else 300))
    if args.only in (None, "workers"):
        n, boxes = (3, 5_000) if args.quick else (args.workers_n, args.workers_boxes)
        workers_table(_chain_design(n), Budget(boxes=boxes, seconds=3600))


if __name__ == "__main__":
    main()
