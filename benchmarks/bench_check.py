"""Time of the independent checker (``mrverify check``) per certificate, and its growth.

Prints tables; no asserts on time. Run from the repository root:

    python benchmarks/bench_check.py [--quick] [--phases] [--cli] [--runs R]

00. ``--cli``: the target table: per shipped certificate, its size and the wall time of
   the whole process ``mrverify check CERT`` (median of ``--runs``, default 3; target
   under 2 s), with the user+sys CPU seconds of the median run (on a loaded machine the
   wall time is the CPU time plus waiting), then the in-process phases of one run (import
   of the checker, reading + schema, loading the design, the data checks, each claim over
   0.05 s). The ratios of the phases are within one run.
0. ``--phases``: only a table of the phases per shipped certificate (bytes, seconds to
   read and parse, seconds of schema validation, seconds of the whole in-process
   check, exit code), each the minimum of a few runs in one process
   (``time.perf_counter``); the import of the checker is printed once on top.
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


def _best(fn, runs: int):
    best, out = float("inf"), None
    for _ in range(runs):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def phases(runs: int) -> None:
    """Per shipped certificate: parse, schema and whole-check seconds (minimum of ``runs``)."""
    import json

    t0 = time.perf_counter()
    import mrverify.format as fmt
    from mrverify.check import check_certificate

    print(f"import mrverify.check: {time.perf_counter() - t0:.2f} s\n")
    parse = getattr(fmt, "parse_certificate_bytes", None)
    rows = [("certificate", "bytes", "parse [s]", "schema [s]", "check [s]", "exit")]
    for cert in sorted((ROOT / "certificates").glob("*.json")):
        if cert.name == "schema.json":
            continue
        raw = cert.read_bytes()
        if parse is not None:
            t_parse, doc = _best(lambda: parse(raw, str(cert)), runs)  # noqa: B023
        else:                                                     # the reader before the limits
            t_parse, doc = _best(lambda: json.loads(raw.decode("utf-8")), runs)  # noqa: B023
        t_schema, _ = _best(lambda: fmt.validate(doc, str(cert)), runs)  # noqa: B023
        t_check, report = _best(lambda: check_certificate(cert), runs)  # noqa: B023
        rows.append((cert.stem, str(len(raw)), f"{t_parse:.3f}", f"{t_schema:.3f}",
                     f"{t_check:.3f}", str(report.exit_code)))
    print("| " + " | ".join(rows[0]) + " |")
    print("|" + "---|" * len(rows[0]))
    for r in rows[1:]:
        print("| " + " | ".join(r) + " |")
    print(f"\ntotal check [s]: {sum(float(r[4]) for r in rows[1:]):.2f}")


def _cli_seconds(cert: Path, runs: int) -> tuple[float, float, int]:
    """Median wall seconds of ``mrverify check CERT`` as its own process, the CPU seconds
    (user + sys) of that run, and its exit code."""
    import os
    import subprocess
    import sys

    exe = Path(sys.executable).with_name("mrverify")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "mrverify.cli"]
    samples = []
    for _ in range(runs):
        before = os.times()
        t0 = time.perf_counter()
        proc = subprocess.run(cmd + ["check", str(cert)], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, cwd=ROOT, check=False)
        wall = time.perf_counter() - t0
        after = os.times()
        cpu = (after.children_user - before.children_user) + (after.children_system
                                                              - before.children_system)
        samples.append((wall, cpu, proc.returncode))
    samples.sort()
    return samples[len(samples) // 2]


_PHASE_SCRIPT = r"""
import json, sys, time
t0 = time.perf_counter()
import mrverify.check.verify as V
import mrverify.design as D
out = {"import": time.perf_counter() - t0}
def timed(mod, name, key):
    f = getattr(mod, name)
    def g(*a, **k):
        t = time.perf_counter()
        try:
            return f(*a, **k)
        finally:
            out[key] = out.get(key, 0.0) + time.perf_counter() - t
    setattr(mod, name, g)
timed(V, "read_certificate", "read+schema")
timed(D, "load_design_bytes", "design")
for name in ("parse_data", "derive", "compare", "enclose", "contains"):
    timed(V, name, "data")
t = time.perf_counter()
report = V.check_certificate(sys.argv[1])
out["check"] = time.perf_counter() - t
out["claims"] = {c.id: c.verdict.seconds for c in report.results}
print(json.dumps(out))
"""


def cli_table(runs: int) -> None:
    """The target table: whole-process wall time per certificate, and in-process phases."""
    import json
    import subprocess
    import sys

    print(f"whole process `mrverify check CERT`, median of {runs}; phases in-process, one run\n")
    print("| certificate | KB | wall [s] | cpu [s] | exit | import | read+schema | design | data "
          "| claims over 0.05 s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    worst = 0.0
    for cert in sorted((ROOT / "certificates").glob("*.json")):
        if cert.name == "schema.json":
            continue
        wall, cpu, code = _cli_seconds(cert, runs)
        worst = max(worst, wall)
        ph = json.loads(subprocess.run([sys.executable, "-c", _PHASE_SCRIPT, str(cert)], cwd=ROOT,
                                       capture_output=True, text=True, check=True).stdout)
        slow = ", ".join(f"{k} {v:.2f}" for k, v in sorted(ph["claims"].items(),
                                                          key=lambda kv: -kv[1]) if v > 0.05)
        print(f"| {cert.stem} | {cert.stat().st_size // 1024} | {wall:.2f} | {cpu:.2f} | {code} "
              f"| {ph['import']:.2f} | {ph.get('read+schema', 0):.2f} | {ph.get('design', 0):.2f} "
              f"| {ph.get('data', 0):.2f} | {slow or '-'} |")
    print(f"\nslowest wall: {worst:.2f} s (target: under 2 s)")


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
    parser.add_argument("--phases", action="store_true",
                        help="only the parse/schema/check table of the shipped certificates")
    parser.add_argument("--cli", action="store_true",
                        help="only the whole-process wall time table (the 2 s target) with phases")
    parser.add_argument("--runs", type=int, default=None, help="runs per measurement (default 3)")
    args = parser.parse_args()
    logging.getLogger("mrverify").setLevel(logging.ERROR)
    runs = args.runs or (1 if args.quick else 3)
    if args.cli:
        cli_table(runs)
        return
    if args.phases:
        phases(runs)
        return
    emitted(runs)
    growth([2, 4] if args.quick else [2, 3, 4, 6, 8],
           [5, 20] if args.quick else [5, 10, 20, 40], runs)


if __name__ == "__main__":
    main()
