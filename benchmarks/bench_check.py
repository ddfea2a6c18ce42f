"""Time of the independent checker (``mrverify check``) per certificate, and its growth.

Prints tables; no asserts on time. Run from the repository root:

    python benchmarks/bench_check.py [--quick]

1. Every emitted certificate in ``certificates/`` (target: under 10 s each, without
   ``--simulate``), median of a few in-process runs; the first run of a process also pays
   the imports (sympy, flint), reported apart.
2. Growth with the state dimension: random stable systems n = 2..8 (seeded; 8 is the
   design-file limit of states), horizon 10,
   certified by ``mrverify.certify`` and then checked; and with the horizon N for n = 4.
"""

from __future__ import annotations

import argparse
import logging
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _check_seconds(cert: Path, runs: int) -> tuple[float, int]:
    from mrverify.check import check_certificate

    times, code = [], None
    for _ in range(runs):
        t0 = time.perf_counter()
        code = check_certificate(cert).exit_code
        times.append(time.perf_counter() - t0)
    return statistics.median(times), code


def emitted(runs: int) -> None:
    t0 = time.perf_counter()
    import mrverify.check  # noqa: F401  - the import cost, once

    print(f"import mrverify.check: {time.perf_counter() - t0:.2f} s\n")
    print("| certificate | check [s] (median) | exit |")
    print("|---|---|---|")
    for cert in sorted((ROOT / "certificates").glob("*.json")):
        if cert.name == "schema.json":
            continue
        sec, code = _check_seconds(cert, runs)
        print(f"| {cert.stem} | {sec:.3f} | {code} |")


def _fmt(x: float) -> str:
    return repr(round(float(x), 3))


def random_design(n: int, horizon: int, seed: int) -> str:
    """A TOML design: x_dot = A x + b w with A = -I + 0.3 R (rounded), K = 0, boxes."""
    rng = np.random.default_rng(seed)
    A = np.round(-np.eye(n) + 0.3 * rng.standard_normal((n, n)), 2)
    while np.max(np.linalg.eigvals(A).real) >= -0.1:
        A = np.round(A - 0.2 * np.eye(n), 2)
    states = [f"x{i}" for i in range(n)]
    f = [" + ".join(f"({_fmt(A[i, j])})*{states[j]}" for j in range(n)) for i in range(n)]
    vec = lambda v: "[" + ", ".join(_fmt(t) for t in v) + "]"  # noqa: E731
    return "\n".join([
        f'name = "random-n{n}-N{horizon}-s{seed}"',
        "[system]", f"states = {states!r}".replace("'", '"'), 'inputs = ["w"]',
        "f = [" + ", ".join(f'"{e}"' for e in f) + "]",
        "g = [" + ", ".join('["1"]' for _ in range(n)) + "]",
        "[planning_model]", f"linearize_at = {{ x = {vec(np.zeros(n))}, u = [0.0] }}",
        "[timing]", "planner_period = 0.5", "low_level_period = 0.01",
        "[sets]", 'X_c = "unbounded"',
        f"X_d = {{ lower = {vec(-5 * np.ones(n))}, upper = {vec(5 * np.ones(n))} }}",
        'U = "unbounded"', "V = { lower = [-10.0], upper = [10.0] }",
        "[sets.S_e]", f"ellipsoid = {{ semi_axes = {vec(0.05 * np.ones(n))} }}",
        "[sets.S_e_outer]", 'kind = "box"',
        "[planner]", f"horizon = {horizon}", f"Q = {vec(np.ones(n))}", "R = [1.0]",
        f"Q_F = {vec(np.ones(n))}", f"goal = {vec(np.zeros(n))}",
        "[planner.K]", f"gain = [{vec(np.zeros(n))}]", 'convention = "plus"',
        "[low_level]", "c1 = 0.01", "c2 = 10.0", f"Q_v = {vec(np.ones(n))}",
        "alpha_x = 1.0", "alpha_e = 1.0",
        "[simulation]", f"initial_state = {vec(0.1 * np.ones(n))}", "duration = 2.0",
        "[verification]",
        f"domain = {{ lower = {vec(-5 * np.ones(n))}, upper = {vec(5 * np.ones(n))} }}", ""])


def growth(dims: list[int], horizons: list[int], runs: int) -> None:
    from mrverify.certify import certify
    from mrverify.design import load_design
    from mrverify.format import write_certificate

    print("\n| n | N | certify [s] | check [s] (median) | check exit | theorem_1 |")
    print("|---|---|---|---|---|---|")
    cases = [(n, 10) for n in dims] + [(4, N) for N in horizons if N != 10]
    with tempfile.TemporaryDirectory() as tmp:
        for n, N in cases:
            path = Path(tmp) / f"random-n{n}-N{N}.toml"
            path.write_text(random_design(n, N, seed=n))
            design = load_design(path)
            t0 = time.perf_counter()
            cert = certify(design, design_path=str(path))
            t_cert = time.perf_counter() - t0
            cpath = path.with_suffix(".json")
            write_certificate(cpath, cert)
            sec, code = _check_seconds(cpath, runs)
            t1 = next(c for c in cert["claims"] if c["id"] == "theorem_1")["status"]
            print(f"| {n} | {N} | {t_cert:.2f} | {sec:.3f} | {code} | {t1} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer runs and sizes")
    args = parser.parse_args()
    logging.getLogger("mrverify").setLevel(logging.ERROR)
    runs = 1 if args.quick else 3
    emitted(runs)
    growth([2, 4] if args.quick else [2, 3, 4, 6, 8],
           [5, 20] if args.quick else [5, 10, 20, 40], runs)


if __name__ == "__main__":
    main()
