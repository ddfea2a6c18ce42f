"""The plan monitor: a plan is applied only if the certified constraints are proved for it.

Given the measured (reset) state ``x`` and the plan's inputs ``v_0..v_N`` (doubles), the monitor
proves, in interval arithmetic of doubles with outward rounding, that the exact nominal roll-out
``x_bar_0 = x``, ``x_bar_{k+1} = A_K x_bar_k + B_K v_k`` satisfies every tightened row of the
table (:func:`mrverify.runtime.data.monitor_table`) for every ``A_K``, ``B_K`` in their
certified intervals; otherwise it names the first row it cannot prove. The arithmetic is fixed
bit for bit (``mrverify/runtime/MONITOR.md``): after every operation in round-to-nearest the
lower end moves one ulp down and the upper one up (:func:`math.nextafter`), so an exported
implementation reaches the same decision on every plan.

Soundness: every interval contains the exact value of its operation on any points of its
operands (rounding to nearest is within one ulp, and the ends are then moved one ulp outward),
so ``hi <= rhs`` (with ``rhs`` rounded down from the exact right-hand side) proves the row.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from mrverify.runtime.data import Interval, MonitorTable, Row

__all__ = ["Decision", "add", "check_plan", "dot", "mul", "rollout"]

_INF = math.inf
_next = math.nextafter


def add(a: Interval, b: Interval) -> Interval:
    """``[down1(a_lo + b_lo), up1(a_hi + b_hi)]``."""
    return (_next(a[0] + b[0], -_INF), _next(a[1] + b[1], _INF))


def mul(a: Interval, b: Interval) -> Interval:
    """``[down1(min p), up1(max p)]`` of the four products (a_lo b_lo, a_lo b_hi, a_hi b_lo, a_hi b_hi)."""
    p0, p1, p2, p3 = a[0] * b[0], a[0] * b[1], a[1] * b[0], a[1] * b[1]
    return (_next(min(p0, p1, p2, p3), -_INF), _next(max(p0, p1, p2, p3), _INF))


def dot(row: tuple[Interval, ...], vec: list[Interval] | tuple[Interval, ...]) -> Interval:
    """``sum_j row_j vec_j`` accumulated left to right from ``[0, 0]``: ``s = add(s, mul(row_j,
    vec_j))``, with :func:`add` and :func:`mul` written out (the same operations in the same
    order, so the same doubles)."""
    nxt, inf = _next, _INF
    lo = hi = 0.0
    for (a, b), (c, d) in zip(row, vec, strict=True):
        p0, p1, p2, p3 = a * c, a * d, b * c, b * d
        lo = nxt(lo + nxt(min(p0, p1, p2, p3), -inf), -inf)
        hi = nxt(hi + nxt(max(p0, p1, p2, p3), inf), inf)
    return (lo, hi)


@dataclass(frozen=True)
class Decision:
    """The monitor's decision on one plan.

    Attributes
    ----------
    accepted : bool
    row : Row or None
        The first row not proved (None when accepted, or when the plan was malformed).
    upper : float or None
        The interval upper bound of that row's value.
    rhs : float or None
        That row's right-hand side.
    reason : str
        Empty when accepted; else what failed, e.g. ``"k=2 state row 0: 0.84 > 0.83"``.
    """

    accepted: bool
    row: Row | None = None
    upper: float | None = None
    rhs: float | None = None
    reason: str = ""


_ACCEPT = Decision(True)


def rollout(table: MonitorTable, x: Any, v: Any) -> list[list[Interval]]:
    """The interval roll-out ``x_bar_0..x_bar_N`` (lists of n intervals)."""
    xs = [[(float(xi), float(xi)) for xi in x]]
    for k in range(table.horizon):
        xk, vk = xs[-1], [(float(vi), float(vi)) for vi in v[k]]
        xs.append([add(dot(table.A_K[i], xk), dot(table.B_K[i], vk)) for i in range(table.n)])
    return xs


def check_plan(table: MonitorTable, x: Any, v: Any) -> Decision:
    """Accept the plan ``v`` (shape (N + 1, d)) from the reset state ``x`` (shape (n,)), or not.

    Examples
    --------
    >>> from pathlib import Path
    >>> import mrverify
    >>> from mrverify.runtime.data import monitor_table
    >>> t = monitor_table(Path(mrverify.__file__).parents[1] / "certificates" / "scalar-floor.json")
    >>> check_plan(t, [0.5], [[0.0]] * 6).accepted
    True
    >>> d = check_plan(t, [0.5], [[2.0]] + [[0.0]] * 5)
    >>> d.accepted, d.row.label
    (False, 'k=0 input row 0')
    """
    xa = np.asarray(x, dtype=float)
    va = np.asarray(v, dtype=float)
    if xa.shape != (table.n,) or va.shape != (table.inputs, table.d):
        return Decision(False, reason=f"plan of shape {va.shape} from a state of shape {xa.shape}; "
                                      f"expected ({table.inputs}, {table.d}) and ({table.n},)")
    if not (np.isfinite(xa).all() and np.isfinite(va).all()):
        return Decision(False, reason="a plan or state entry is not finite")
    xl, vl = xa.tolist(), va.tolist()
    xs = rollout(table, xl, vl)
    us: dict[int, list[Interval]] = {}
    for row in table.rows:
        k = row.k
        if row.kind == "input":
            u = us.get(k)
            if u is None:
                u = us[k] = [add((vl[k][i], vl[k][i]), dot(table.K[i], xs[k])) for i in range(table.d)]
            hi = dot(row.coeffs, u)[1]
        else:
            hi = dot(row.coeffs, xs[k])[1]
        if not hi <= row.rhs:
            return Decision(False, row, hi, row.rhs, f"{row.label}: {hi!r} > {row.rhs!r}")
    return _ACCEPT
