"""Time of ``certify`` and ``check`` per example design, and their growth with the state
dimension and the horizon (prints tables; no asserts on time).

Run from the repository root:  python benchmarks/bench_certify.py [--quick]

Targets (issue 8): certify < 60 s per Segway design without Assumption 2's methods,
check < 10 s. The growth study uses random stable systems (x_dot = A x + B w, A with
eigenvalues in [-2, -0.5], K = 0, box constraints), n = 2..10, and the horizon N.
"""

from __future__ import annotations

import argparse
import importlib.util
import logging
import tempfile
import time
from pathlib import Path

import numpy as np

from mrverify.certify import certify
from mrverify.check.verify import check_certificate
from mrverify.design import load_design
from mrverify.errors import BadInput
from mrverify.format import write_certificate

ROOT = Path(__file__).resolve().parents[1]


def _example_designs() -> tuple[str, ...]:
    """The example designs of ``tools/regenerate.py`` (a maintainers' script, not in the package)."""
    spec = importlib.util.spec_from_file_location("regenerate", ROOT / "tools" / "regenerate.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.DESIGNS


DESIGNS = _example_designs()


def _timed(design_path: Path, tmp: Path, *, assumption2: bool) -> tuple[float, float, str]:
    design = load_design(design_path)
    t0 = time.perf_counter()
    cert = certify(design, assumption2=assumption2)
    t1 = time.perf_counter()
    out = tmp / f"{design.name}.json"
    write_certificate(out, cert)
    t2 = time.perf_counter()
    report = check_certificate(out, design_path)
    t3 = time.perf_counter()
    status = {c["id"]: c["status"] for c in cert["claims"]}["theorem_1"]
    return t1 - t0, t3 - t2, f"{status} (check exit {report.exit_code})"


def random_design(n: int, N: int, seed: int) -> str:
    """TOML text of a random stable linear design with n states (decimal literals)."""
    rng = np.random.default_rng(seed)
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    A = Q @ np.diag(rng.uniform(-2.0, -0.5, n)) @ Q.T
    B = rng.standard_normal((n, 1))
    states = [f"x{i}" for i in range(n)]

    def vec(v):
        return "[" + ", ".join(f"{x:.3f}" for x in v) + "]"

    def mat(M):
        return "[" + ", ".join(vec(r) for r in M) + "]"

    A = np.round(A, 3)
    B = np.round(B, 3)
    f = [" + ".join(f"({A[i, j]:.3f})*{states[j]}" for j in range(n)) for i in range(n)]
    ones = np.ones(n)
    return f'''name = "random-n{n}-N{N}"
[system]
states = {states!r}
inputs = ["w"]
f = {[e for e in f]!r}
g = {[[f"{B[i, 0]:.3f}"] for i in range(n)]!r}
[planning_model]
A = {mat(A)}
B = {mat(B)}
[timing]
planner_period = 0.5
low_level_period = 0.001
[sets]
X_c = "unbounded"
X_d = {{ lower = {vec(-5 * ones)}, upper = {vec(5 * ones)} }}
U = "unbounded"
V = {{ lower = [-10.0], upper = [10.0] }}
[sets.S_e]
ellipsoid = {{ semi_axes = {vec(0.05 * ones)} }}
[sets.S_e_outer]
kind = "box"
[planner]
horizon = {N}
Q = {vec(ones)}
R = [1.0]
Q_F = {vec(ones)}
goal = {vec(0 * ones)}
[planner.K]
gain = [{vec(0 * ones)}]
convention = "plus"
[low_level]
c1 = 0.01
c2 = 10.0
Q_v = {vec(ones)}
[simulation]
initial_state = {vec(0.5 * ones)}
duration = 5.0
[verification]
domain = {{ lower = {vec(-5 * ones)}, upper = {vec(5 * ones)} }}
'''


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="fewer sizes")
    p.add_argument("--growth-only", action="store_true", help="skip the example designs")
    args = p.parse_args()
    logging.getLogger("mrverify").setLevel(logging.WARNING)
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        print("## certify and check per example design (seconds; certify without the "
              "Assumption 2 methods, then with them)\n")
        print("| design | certify | certify + A2 | check | theorem_1 |")
        print("|---|---|---|---|---|")
        for rel in () if args.growth_only else DESIGNS if not args.quick else DESIGNS[:1] + DESIGNS[4:5]:
            c0, k0, st = _timed(ROOT / rel, tmp, assumption2=False)
            c1, _, st1 = _timed(ROOT / rel, tmp, assumption2=True)
            print(f"| `{rel}` | {c0:.2f} | {c1:.2f} | {k0:.2f} | {st1} |")
        print("\n## growth with the state dimension (N = 10) and the horizon (n = 4), "
              "random stable systems, without the Assumption 2 methods\n")
        print("| n | N | certify | check | theorem_1 |")
        print("|---|---|---|---|---|")
        sizes = [(n, 10) for n in ((2, 4, 6) if args.quick else range(2, 11))]
        sizes += [(4, N) for N in ((5, 20) if args.quick else (5, 20, 40))]
        for n, N in sizes:
            path = tmp / f"random-{n}-{N}.toml"
            path.write_text(random_design(n, N, seed=n * 100 + N))
            try:
                c0, k0, st = _timed(path, tmp, assumption2=False)
            except BadInput as exc:          # e.g. the loader's limit on the number of states
                print(f"| {n} | {N} | - | - | refused: {exc} |")
                continue
            print(f"| {n} | {N} | {c0:.2f} | {k0:.2f} | {st} |")


if __name__ == "__main__":
    main()
