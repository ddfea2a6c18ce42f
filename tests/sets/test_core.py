"""The one soundness core (mrverify.sets.core): one behaviour on every edge case."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from mrverify.errors import SetError
from mrverify.sets.core import (
    add_down,
    add_up,
    float_down,
    float_up,
    is_pd_exact,
    max_dot,
    mul_up,
    solve_exact,
    sub_down,
    sub_up,
    to_fraction,
    to_fractions,
)

INF, NAN = math.inf, math.nan
MAX = float(np.finfo(float).max)
SUB = 5e-324            # smallest subnormal
TINY = float(np.finfo(float).tiny)
F = Fraction

DIRECTED = {"add_up": add_up, "add_down": add_down, "sub_up": sub_up, "sub_down": sub_down}


def exact(op: str, a: float, b: float) -> Fraction:
    return F(a) + F(b) if op.startswith("add") else F(a) - F(b)


# (op, a, b, expected float): infinities are extended reals, overflow rounds as IEEE directed
# rounding does, subnormals are ordinary floats
@pytest.mark.parametrize("op,a,b,want", [
    ("add_up", 0.1, 0.2, float_up(F(0.1) + F(0.2))),
    ("add_down", 0.1, 0.2, float_down(F(0.1) + F(0.2))),
    ("add_up", 1.0, INF, INF),
    ("add_down", -INF, 5.0, -INF),
    ("sub_down", 1.0, INF, -INF),
    ("sub_up", 1.0, -INF, INF),
    ("add_up", INF, INF, INF),
    ("add_up", MAX, MAX, INF),            # above the range: +inf is the smallest float >= it
    ("add_up", -MAX, -MAX, -MAX),         # below the range: -max is the smallest float >= it
    ("add_down", MAX, MAX, MAX),
    ("add_down", -MAX, -MAX, -INF),
    ("add_up", SUB, SUB, 2 * SUB),        # exact in subnormals
    ("sub_down", SUB, SUB, 0.0),
    ("add_up", TINY, -SUB, TINY - SUB),
    ("add_up", 1.0, SUB, float(np.nextafter(1.0, 2.0))),
    ("add_down", 1.0, SUB, 1.0),
    ("sub_down", 1.0, SUB, float(np.nextafter(1.0, 0.0))),
    ("sub_up", 1.0, SUB, 1.0),
])
def test_directed_sums_on_edge_cases(op, a, b, want):
    got = DIRECTED[op](np.array([a]), np.array([b]))[0]
    assert got == want
    if math.isfinite(a) and math.isfinite(b) and math.isfinite(got):
        q = exact(op, a, b)
        assert (F(got) >= q) if op.endswith("up") else (F(got) <= q)


@pytest.mark.parametrize("op", sorted(DIRECTED))
@pytest.mark.parametrize("a,b,match", [
    (NAN, 1.0, "NaN input"),
    (1.0, NAN, "NaN input"),
])
def test_nan_input_raises_never_returns_nan(op, a, b, match):
    with pytest.raises(SetError, match=f"{op}: {match}"):
        DIRECTED[op](np.array([a]), np.array([b]))


@pytest.mark.parametrize("op,a,b", [
    ("add_up", INF, -INF), ("add_down", -INF, INF), ("sub_up", INF, INF), ("sub_down", -INF, -INF),
])
def test_opposite_infinities_raise(op, a, b):
    with pytest.raises(SetError, match="undefined sum of opposite infinities"):
        DIRECTED[op](np.array([1.0, a]), np.array([1.0, b]))


def test_directed_sums_are_tight_and_vectorised():
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=200) * 10.0 ** rng.integers(-300, 300, 200), rng.normal(size=200)
    up, down = add_up(a, b), add_down(a, b)
    for x, y, u, d in zip(a, b, up, down, strict=True):
        q = F(x) + F(y)
        assert F(d) <= q <= F(u)
        assert u == d or np.nextafter(d, INF) == u  # adjacent floats: correctly rounded


@pytest.mark.parametrize("x,up,down", [
    (F(1, 3), float_up(F(1, 3)), float_down(F(1, 3))),
    (F(1, 2), 0.5, 0.5),
    (F(10) ** 400, INF, MAX),
    (-F(10) ** 400, -MAX, -INF),
    (F(SUB) / 2, SUB, 0.0),
])
def test_float_up_down(x, up, down):
    assert float_up(x) == up and float_down(x) == down
    assert F(down) <= x if math.isfinite(down) else True
    assert F(up) >= x if math.isfinite(up) else True


@pytest.mark.parametrize("r,x,want", [
    (0.0, [INF, -INF, 3.0], [0.0, 0.0, 0.0]),
    (2.0, [INF, -INF, 0.1], [INF, -INF, float_up(2 * F(0.1))]),
    (0.1, [3.0], [float_up(F(0.1) * 3)]),
])
def test_mul_up(r, x, want):
    assert mul_up(r, np.array(x)).tolist() == want


@pytest.mark.parametrize("r,x", [(-1.0, [1.0]), (NAN, [1.0]), (1.0, [NAN])])
def test_mul_up_rejects(r, x):
    with pytest.raises(SetError, match="mul_up"):
        mul_up(r, np.array(x))


@pytest.mark.parametrize("bad", [INF, -INF, NAN])
def test_conversion_to_rationals_rejects_non_finite(bad):
    with pytest.raises(SetError, match="expected a finite number"):
        to_fraction(bad)
    with pytest.raises(SetError, match="expected finite entries"):
        to_fractions([[1.0, bad]])


@pytest.mark.parametrize("A,V", [
    ([[1.0, NAN]], [[1.0, 1.0]]),
    ([[1.0, 1.0]], [[INF, 1.0]]),
])
def test_max_dot_rejects_non_finite(A, V):
    with pytest.raises(SetError, match="max_dot: expected finite arrays"):
        max_dot(np.array(A), np.array(V))


# zero pivots: one rule -- a zero column is a free variable set to 0; None only if inconsistent
@pytest.mark.parametrize("M,rhs,want", [
    ([[2, 0], [0, 0]], [1, 0], [F(1, 2), F(0)]),           # zero column: free, 0
    ([[0, 1], [0, 2]], [3, 6], [F(0), F(3)]),              # zero first column
    ([[0, 0], [0, 0]], [0, 0], [F(0), F(0)]),              # all zero, consistent
    ([[0, 0], [0, 0]], [1, 0], None),                      # all zero, inconsistent
    ([[0, 1], [1, 0]], [2, 3], [F(3), F(2)]),              # zero pivot in place: row swap
    ([[1, 1], [1, 1]], [1, 2], None),                      # rank deficient, inconsistent
    ([[1, 2, 3]], [6], [F(6), F(0), F(0)]),                # wide: free variables 0
    ([[1], [2], [3]], [1, 2, 3], [F(1)]),                  # tall, consistent
    ([[1], [2], [3]], [1, 2, 4], None),                    # tall, inconsistent
])
def test_solve_exact_zero_pivots(M, rhs, want):
    Mq = [[F(v) for v in row] for row in M]
    sol = solve_exact(Mq, [F(v) for v in rhs])
    assert sol == want
    if sol is not None:
        assert [sum(a * y for a, y in zip(row, sol, strict=True)) for row in Mq] == \
            [F(v) for v in rhs]


@pytest.mark.parametrize("M,want", [
    ([[1, 0], [0, F(1, 10**30)]], True),
    ([[0, 0], [0, 1]], False),      # zero pivot: singular, not positive definite
    ([[1, 1], [1, 1]], False),      # zero pivot after elimination
    ([[1, 2], [2, 1]], False),      # negative pivot
])
def test_is_pd_exact_zero_pivots(M, want):
    assert is_pd_exact([[F(v) for v in row] for row in M]) is want
