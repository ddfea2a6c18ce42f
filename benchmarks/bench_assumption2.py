"""Assumption 2 (issue 10): time to certify and to check per Segway design, boxes and time of
branch and bound against the number of states, and 1 worker against 2 (prints tables).

Run from the repository root:  python benchmarks/bench_assumption2.py [--quick]

Targets (issue 10): certify < 60 s and check < 10 s per Segway design on 2 cores. The
growth study uses chains of n = 2..5 integrators (planning model equal to the system,
U = R) with the error ellipsoid of the repair LMI, where the condition holds with a
margin, and branch and bound alone (no SOS). Ratios (1 worker, 2 workers, a local Dask
cluster of 2 workers) are measured in one run.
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
        text = chain(n)
        base = load_design_bytes(text.encode(), f"chain{n}.toml")
        design = load_design_bytes(repaired_toml(text, repair_error_set(base, lam=0.2)).encode(), f"chain{n}r.toml")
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


def workers_table(cond, budget: Budget) -> None:
    import importlib.util

    times = {}
    runs = [("1 worker", {"workers": 1}), ("2 workers", {"workers": 2})]
    if importlib.util.find_spec("distributed") is not None:
        runs.append(("Dask local:2", {"dask": "local:2"}))
    for label, kw in runs:
        t0 = time.perf_counter()
        res = branch_and_bound(cond, budget, **kw)
        times[label] = (time.perf_counter() - t0, res.nodes)
    base_t, base_nodes = times["1 worker"]
    print("\n| run | seconds | ratio to 1 worker | same tree |")
    print("|---|---|---|---|")
    for label, (t, nodes) in times.items():
        print(f"| {label} | {t:.2f} | {t / base_t:.2f} | {nodes == base_nodes} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="n = 2..3 and a small budget")
    args = parser.parse_args()
    logging.basicConfig(level=logging.WARNING)
    logging.getLogger("distributed").setLevel(logging.WARNING)
    segway_table()
    ns = (2, 3) if args.quick else (2, 3, 4, 5)
    budget = Budget(boxes=20_000 if args.quick else 100_000, seconds=60 if args.quick else 300)
    conds = growth_table(ns, budget)
    workers_table(conds[max(ns)][1], budget)


if __name__ == "__main__":
    main()
