"""What `mrverify sets` costs as the number of states grows (the loader's state cap).

    python benchmarks/bench_states.py [N ...]      (default 4 8 12)

The family: x_dot = A x + e_n w with A tridiagonal (-2 on the diagonal, 1 beside it),
stable and coupled, K = 0, a box S_e_bar of semi-axes 0.1, |x_i| <= 5, |v| <= 5, N = 10.
A_K = e^{AT} is dense, so the terminal set's iteration does real work. Prints the wall
and CPU time of one `mrverify sets` run per n, the terminal set's status, iterations and
facets. The loader's cap (mrverify/design/limits.py) is lifted for the measurement only.
"""

from __future__ import annotations

import json
import resource
import sys
import tempfile
import time
from pathlib import Path

import mrverify.design.limits as limits
from mrverify.cli import main as cli


def _list(v) -> str:
    return "[" + ", ".join(_list(x) if isinstance(x, list) else repr(x) for x in v) + "]"


def design_text(n: int) -> str:
    A = [[-2.0 if j == i else (1.0 if abs(j - i) == 1 else 0.0) for j in range(n)] for i in range(n)]
    f = [" + ".join(f"{a}*x{j}" for j, a in enumerate(A[i]) if a) for i in range(n)]
    g = [["0"]] * (n - 1) + [["1"]]
    q = lambda v: "[" + ", ".join(f'"{x}"' for x in v) + "]"  # noqa: E731
    return f"""name = "tridiagonal{n}"
[system]
states = {q([f"x{i}" for i in range(n)])}
inputs = ["w"]
f = {q(f)}
g = [{", ".join(q(r) for r in g)}]
[planning_model]
A = {_list(A)}
B = {_list([[0.0]] * (n - 1) + [[1.0]])}
[timing]
planner_period = 0.5
low_level_period = 0.001
[sets]
X_c = {{ lower = {_list([-10.0] * n)}, upper = {_list([10.0] * n)} }}
X_d = {{ lower = {_list([-5.0] * n)}, upper = {_list([5.0] * n)} }}
U = "unbounded"
V = {{ lower = [-5.0], upper = [5.0] }}
[sets.S_e]
ellipsoid = {{ semi_axes = {_list([0.1] * n)} }}
[sets.S_e_outer]
kind = "box"
[planner]
horizon = 10
Q = {_list([1.0] * n)}
R = [1.0]
Q_F = {_list([1.0] * n)}
goal = {_list([0.0] * n)}
[planner.K]
gain = [{_list([0.0] * n)}]
convention = "plus"
[low_level]
c1 = 0.01
c2 = 10.0
Q_v = {_list([1.0] * n)}
[simulation]
initial_state = {_list([0.0] * n)}
duration = 1.0
[verification]
domain = {{ lower = {_list([-10.0] * n)}, upper = {_list([10.0] * n)} }}
"""


def main(argv: list[str]) -> None:
    sizes = [int(a) for a in argv] or [4, 8, 12]
    limits.LIMITS["states"] = max(sizes)
    print("| n | wall [s] | CPU [s] | X_F | iterations | facets | max RSS [MB] |\n|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for n in sizes:
            path, out = Path(tmp) / f"d{n}.toml", Path(tmp) / f"d{n}.json"
            path.write_text(design_text(n))
            t0, c0 = time.perf_counter(), time.process_time()
            code = cli(["-q", "sets", str(path), "-o", str(out)])
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            data = json.loads(out.read_text()) if code == 0 else {}
            facets = len(data["X_F"]["A"]) if data.get("X_F") else "-"
            rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
            print(f"| {n} | {wall:.1f} | {cpu:.1f} | {data.get('X_F_status', f'exit {code}')} | "
                  f"{data.get('X_F_iterations', '-')} | {facets} | {rss:.0f} |", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
