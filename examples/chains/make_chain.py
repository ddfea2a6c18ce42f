"""Write a chain design of n states: the integrator chain or the coupled stable chain.

* ``integrator``: x_i' = x_{i+1}, x_n' = u (n integrators in a row);
* ``coupled``: x_i' = -x_i + x_{i+1}, x_n' = -x_n + u (a stable chain).

One input on the last state, the planner's gain by discrete LQR (the loader
computes it), S_e an ellipsoid with semi-axes 1e-4, X_d and V bounded boxes.
``integrator-8.toml`` and ``coupled-8.toml`` next to this file are
``python make_chain.py integrator 8`` and ``python make_chain.py coupled 8``.

Examples
--------
>>> text = chain_toml("coupled", 2)
>>> 'f = ["-x1 + x2", "-x2"]' in text
True
"""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["chain_toml"]


def _vec(v) -> str:
    return "[" + ", ".join(str(x) for x in v) + "]"


def chain_toml(kind: str, n: int) -> str:
    """The design text of the ``kind`` chain (``"integrator"`` or ``"coupled"``) of ``n`` states."""
    if kind not in ("integrator", "coupled"):
        raise ValueError(f"kind must be 'integrator' or 'coupled', got {kind!r}")
    if n < 2:
        raise ValueError(f"n must be at least 2, got {n}")
    states = [f"x{i + 1}" for i in range(n)]
    coupled = kind == "coupled"
    f = [("-" + s + " + " if coupled else "") + nxt for s, nxt in zip(states[:-1], states[1:], strict=True)]
    f.append(f"-{states[-1]}" if coupled else "0")
    A = [[(-1.0 if (coupled and j == i) else 0.0) + (1.0 if j == i + 1 else 0.0)
          for j in range(n)] for i in range(n)]
    g = [["0"]] * (n - 1) + [["1"]]
    B = [[0.0]] * (n - 1) + [[1.0]]
    ones = [1.0] * n
    what = ("x_i' = -x_i + x_{i+1}" if coupled else "x_i' = x_{i+1}")
    lines = [
        f"# {'An' if kind == 'integrator' else 'A'} {kind} chain of {n} states ({what}, the input on the last state), written by",
        "# examples/chains/make_chain.py; the planner's gain is the discrete LQR the loader computes.",
        f'name = "{kind}-{n}"',
        f'description = "{kind} chain of {n} states, planner at 5 Hz, LQR tube gain"',
        "",
        "[system]",
        f"states = {_vec(chr(34) + s + chr(34) for s in states)}",
        'inputs = ["u"]',
        f"f = {_vec(chr(34) + e + chr(34) for e in f)}",
        f"g = {_vec(_vec(chr(34) + e + chr(34) for e in row) for row in g)}",
        "",
        "[planning_model]",
        f"A = {_vec(_vec(row) for row in A)}",
        f"B = {_vec(_vec(row) for row in B)}",
        "",
        "[timing]",
        "planner_period = 0.2",
        "low_level_period = 0.001",
        "",
        "[sets]",
        f"X_c = {{ lower = {_vec([-6.0] * n)}, upper = {_vec([6.0] * n)} }}",
        f"X_d = {{ lower = {_vec([-5.0] * n)}, upper = {_vec([5.0] * n)} }}",
        'U = "unbounded"',
        "V = { lower = [-10.0], upper = [10.0] }",
        "",
        "[sets.S_e]",
        f"ellipsoid = {{ semi_axes = {_vec([1e-4] * n)} }}",
        "",
        "[sets.S_e_outer]",
        'kind = "box"',
        "",
        "[planner]",
        "horizon = 10",
        f"Q = {_vec(ones)}",
        "R = [1.0]",
        f"Q_F = {_vec([10.0] * n)}",
        f"goal = {_vec([0.0] * n)}",
        "",
        "[planner.K]",
        f"lqr = {{ Q = {_vec(ones)}, R = [1.0] }}",
        "",
        "[low_level]",
        "c1 = 0.01",
        "c2 = 10.0",
        f"Q_v = {_vec([10.0] * n)}",
        "alpha_x = 10.0",
        "alpha_e = 10.0",
        "",
        "[simulation]",
        f"initial_state = {_vec([0.5] + [0.0] * (n - 1))}",
        "duration = 5.0",
        "",
        "[verification]",
        f"domain = {{ lower = {_vec([-6.0] * n)}, upper = {_vec([6.0] * n)} }}",
    ]
    return "\n".join(lines) + "\n"


def main() -> None:
    """``python make_chain.py KIND N [-o FILE]``: write the design (default: KIND-N.toml here)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("kind", choices=("integrator", "coupled"))
    ap.add_argument("n", type=int)
    ap.add_argument("-o", "--output", type=Path, default=None)
    a = ap.parse_args()
    out = a.output or Path(__file__).with_name(f"{a.kind}-{a.n}.toml")
    out.write_text(chain_toml(a.kind, a.n))


if __name__ == "__main__":
    main()
