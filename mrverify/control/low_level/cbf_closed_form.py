"""Exact solution of the one-input CLF-CBF QP (d = 1), and its fallback.

With one input the QP

    min_{u, gamma}  u^2 + c1 gamma^2
    s.t.            a_V u - gamma <= b_V            (CLF, soft)
                    a_i u <= b_i,  i = 1..m         (CBF rows and U, hard)

is solved in closed form. The hard rows give an interval ``[lo, hi]`` (a row
with ``a_i = 0`` is satisfied or not regardless of u). For fixed u the best
slack is ``gamma = max(0, a_V u - b_V)``, so the cost is the convex, C^1,
piecewise-quadratic function ``J(u) = u^2 + c1 max(0, a_V u - b_V)^2``. Its
unconstrained minimiser is

    u0 = c1 a_V min(b_V, 0) / (1 + c1 a_V^2)

(u0 = 0 when b_V >= 0: u = 0 meets the CLF row with gamma = 0; otherwise u0
is the stationary point of ``u^2 + c1 (a_V u - b_V)^2`` and lies where the
CLF row is active). A strictly convex function of one variable is minimised
over an interval by clipping its unconstrained minimiser: ``u* = clip(u0, lo,
hi)``, ``gamma* = max(0, a_V u* - b_V)``.

When the interval is empty the QP is infeasible. The fallback is the
least-violation input: the smallest common relaxation
``t* = min_{u in U} max_i (a_i u - b_i)`` of the CBF rows (U is never
relaxed: it is a physical limit), then the QP above with the CBF rows relaxed
to ``a_i u <= b_i + t*`` (the tie-break among least-violation inputs is the
CLF preference u0).
"""

from __future__ import annotations

import math

__all__ = ["interval", "least_violation", "solve_1d"]

INF = math.inf


def interval(rows: list[tuple[float, float]], lo: float = -INF, hi: float = INF,
             relax: float = 0.0) -> tuple[float, float, bool]:
    """The set ``{u in [lo, hi] : a u <= b + relax for (a, b) in rows}``.

    Returns
    -------
    lo, hi : float
    feasible : bool
        False when the set is empty (then ``lo > hi`` or a row with ``a = 0``
        has ``b + relax < 0``).

    Examples
    --------
    >>> interval([(1.0, 2.0), (-1.0, 1.0)])
    (-1.0, 2.0, True)
    >>> interval([(0.0, -1.0)])[2]
    False
    """
    ok = True
    for a, b in rows:
        b = b + relax
        if a > 0.0:
            hi = min(hi, b / a)
        elif a < 0.0:
            lo = max(lo, b / a)
        elif b < 0.0:
            ok = False
    return lo, hi, ok and lo <= hi


def solve_1d(a_V: float, b_V: float, c1: float, lo: float, hi: float) -> tuple[float, float]:
    """``argmin u^2 + c1 max(0, a_V u - b_V)^2`` over ``[lo, hi]`` and its slack.

    Examples
    --------
    >>> solve_1d(1.0, -2.0, 1.0, -10.0, 10.0)   # (u - 0)^2 + (u + 2)^2 -> u = -1
    (-1.0, 1.0)
    >>> solve_1d(1.0, 5.0, 1.0, 1.0, 2.0)       # CLF met with gamma = 0; clipped to lo
    (1.0, 0.0)
    """
    u0 = c1 * a_V * min(b_V, 0.0) / (1.0 + c1 * a_V * a_V)
    u = min(max(u0, lo), hi)
    return u, max(0.0, a_V * u - b_V)


def least_violation(rows: list[tuple[float, float]], lo: float, hi: float) -> tuple[float, float]:
    """``t* = min_{u in [lo, hi]} max_i (a_i u - b_i)`` (a 1-D LP, exactly) and a minimiser.

    The objective is convex piecewise linear; its minimum is attained at an
    end of ``[lo, hi]``, where two lines of opposite slope cross, or where a
    sloped line meets the floor set by the rows with ``a = 0``.

    Examples
    --------
    >>> least_violation([(1.0, -1.0), (-1.0, -1.0)], -INF, INF)  # u <= -1 and u >= 1
    (1.0, 0.0)
    """
    floor = max((-b for a, b in rows if a == 0.0), default=-INF)
    sloped = [(a, b) for a, b in rows if a != 0.0]
    cands = [c for c in (lo, hi) if math.isfinite(c)]
    for i, (ai, bi) in enumerate(sloped):
        if math.isfinite(floor):
            cands.append((bi + floor) / ai)
        for aj, bj in sloped[i + 1:]:
            if (ai > 0.0) != (aj > 0.0):
                cands.append((bi - bj) / (ai - aj))
    best, arg = INF, min(max(0.0, lo), hi)
    for c in cands:
        c = min(max(c, lo), hi)
        val = max([a * c - b for a, b in sloped] + [floor])
        if val < best:
            best, arg = val, c
    return (floor, arg) if best == INF else (best, arg)
