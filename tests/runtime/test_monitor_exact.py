"""The plan monitor against an exact reference (Fractions) on random small data.

Soundness: the monitor never accepts a plan the exact reference refuses; when it refuses, the
row it names comes no later than the first row the exact reference refuses.

Completeness away from the boundary, with the bound derived here. Write u = 2^-53 and
eta = 2^-1074. One operation of the monitor on endpoints whose exact result is z returns
fl(z) moved one ulp outward: |fl(z) - z| <= u |z| + eta and one ulp of a double y is at most
2u |y| + eta, so the end moves from z by at most 2^-51 |z| + 3 eta (with room for the (1 + 2u)
factor). For point coefficients a_j and intervals whose ends lie within e_j of exact values x_j
and in [-m_j, m_j], dot(a, X) computes L products and L sums whose exact results are at most
S = sum |a_j| m_j in magnitude, so its upper end exceeds sum a_j x_j by at most

    e = sum |a_j| e_j + 2 L (2^-51 S + 3 eta),      with magnitude bound m = S + e,

and an add of two such results adds 2^-51 (m_1 + m_2) + 3 eta to e_1 + e_2. Propagating (e, m)
through the roll-out, the applied inputs and each row gives delta_row; a plan whose every row
has exact slack rhs - value > 2 delta_row (the 2 covers the float evaluation of the bound) is
accepted.
"""

from __future__ import annotations

import math
from fractions import Fraction

from hypothesis import given, settings
from hypothesis import strategies as st

from mrverify.runtime.data import MonitorTable, Row
from mrverify.runtime.monitor import check_plan

U51, ETA = 2.0**-51, 2.0**-1074
OFFSETS = (-1.0, -1e-6, -1e-9, -1e-12, -1e-15, 0.0, 1e-15, 1e-12, 1e-9, 1e-6, 1.0)

small = st.floats(-2.0, 2.0, allow_nan=False, allow_infinity=False)


def _dot_bound(coeffs, es, ms):
    S = sum(abs(a) * m for a, m in zip(coeffs, ms, strict=True))
    e = sum(abs(a) * x for a, x in zip(coeffs, es, strict=True)) + 2 * len(coeffs) * (U51 * S + 3 * ETA)
    return e, S + e


def _add_bound(p, q):
    e = p[0] + q[0] + U51 * (p[1] + q[1]) + 3 * ETA
    return e, p[1] + q[1] + e


def bounds(A, B, K, rows, x, v, N):
    """delta_row per row (point data, as in the module docstring)."""
    n, d = len(A), len(K)
    X = [([0.0] * n, [abs(xi) for xi in x])]
    for k in range(N):
        es, ms = X[-1]
        ve, vm = [0.0] * d, [abs(vi) for vi in v[k]]
        out = [_add_bound(_dot_bound(A[i], es, ms), _dot_bound(B[i], ve, vm)) for i in range(n)]
        X.append(([o[0] for o in out], [o[1] for o in out]))
    deltas = []
    for k, kind, coeffs in rows:
        es, ms = X[k]
        if kind == "input":
            out = [_add_bound((0.0, abs(v[k][i])), _dot_bound(K[i], es, ms)) for i in range(d)]
            es, ms = [o[0] for o in out], [o[1] for o in out]
        deltas.append(_dot_bound(coeffs, es, ms)[0])
    return deltas


def exact_values(A, B, K, rows, x, v, N):
    F = Fraction
    n, d = len(A), len(K)
    xs = [[F(xi) for xi in x]]
    for k in range(N):
        xs.append([sum(F(A[i][j]) * xs[k][j] for j in range(n))
                   + sum(F(B[i][j]) * F(v[k][j]) for j in range(d)) for i in range(n)])
    out = []
    for k, kind, coeffs in rows:
        vec = xs[k]
        if kind == "input":
            vec = [F(v[k][i]) + sum(F(K[i][j]) * xs[k][j] for j in range(n)) for i in range(d)]
        out.append(sum(F(c) * y for c, y in zip(coeffs, vec, strict=True)))
    return out


@st.composite
def problems(draw):
    n, d, N = draw(st.integers(1, 3)), draw(st.integers(1, 2)), draw(st.integers(1, 4))
    mat = lambda r, c: [[draw(small) for _ in range(c)] for _ in range(r)]  # noqa: E731
    A, B, K = mat(n, n), mat(n, d), mat(d, n)
    m_x, m_v, m_f = draw(st.integers(1, 3)), draw(st.integers(1, 2)), draw(st.integers(0, 2))
    X, V, XF = mat(m_x, n), mat(m_v, d), mat(m_f, n)
    rows = []
    for k in range(N + 1):
        rows += [(k, "state", c) for c in X] + [(k, "input", c) for c in V]
    rows += [(N, "terminal", c) for c in XF]
    x = [draw(small) for _ in range(n)]
    v = [[draw(small) for _ in range(d)] for _ in range(N + 1)]
    values = exact_values(A, B, K, rows, x, v, N)
    rhs = []
    for val in values:
        off = draw(st.sampled_from(OFFSETS)) * (1.0 + abs(float(val)))
        r = float(val + Fraction(off))
        rhs.append(math.nextafter(r, draw(st.sampled_from((-math.inf, math.inf)))) if draw(
            st.booleans()) else r)
    return A, B, K, rows, x, v, N, values, rhs


def table_of(A, B, K, rows, rhs, N):
    pt = lambda M: tuple(tuple((a, a) for a in r) for r in M)  # noqa: E731
    counts: dict[tuple[int, str], int] = {}
    table_rows = []
    for (k, kind, coeffs), r in zip(rows, rhs, strict=True):
        i = counts.get((k, kind), 0)
        counts[(k, kind)] = i + 1
        table_rows.append(Row(k, kind, i, tuple((c, c) for c in coeffs), r,
                              tuple(Fraction(c) for c in coeffs), Fraction(r)))
    ex = lambda M: tuple(tuple((Fraction(a), Fraction(a)) for a in r) for r in M)  # noqa: E731
    return MonitorTable(len(A), len(K), N, N + 1, pt(A), pt(B), pt(K), tuple(table_rows), "", "",
                        ex(A), ex(B), tuple(tuple(Fraction(a) for a in r) for r in K))


@settings(max_examples=400, derandomize=True, deadline=None)
@given(problems())
def test_monitor_is_sound_and_complete_away_from_the_boundary(problem):
    A, B, K, rows, x, v, N, values, rhs = problem
    table = table_of(A, B, K, rows, rhs, N)
    decision = check_plan(table, x, v)
    holds = [val <= Fraction(r) for val, r in zip(values, rhs, strict=True)]
    if decision.accepted:
        assert all(holds)                                   # soundness
    else:
        failed = table.rows.index(decision.row)
        if not all(holds):
            assert failed <= holds.index(False)
    deltas = bounds(A, B, K, rows, x, v, N)
    clear = [Fraction(r) - val > Fraction(2 * dl) for val, r, dl in zip(values, rhs, deltas,
                                                                     strict=True)]
    if all(clear):
        assert decision.accepted                            # completeness away from the boundary
    elif not decision.accepted:
        assert not clear[table.rows.index(decision.row)]


@settings(max_examples=150, derandomize=True, deadline=None)
@given(problems(), st.integers(1, 8), st.lists(st.sampled_from((0, 1, 2, 3)), min_size=9,
                                                  max_size=9))
def test_monitor_is_sound_for_every_model_in_the_intervals(problem, widen, picks):
    """With A_K, B_K widened to intervals, an accepted plan satisfies every row at any point of
    them (checked at points chosen among the ends and the midpoint)."""
    A, B, K, rows, x, v, N, _, rhs = problem
    table = table_of(A, B, K, rows, rhs, N)
    down = lambda a: a - widen * 1e-9 * (1 + abs(a))  # noqa: E731
    up = lambda a: a + widen * 1e-9 * (1 + abs(a))    # noqa: E731
    wide = lambda M: tuple(tuple((down(a), up(a)) for a in r) for r in M)  # noqa: E731
    table = MonitorTable(table.n, table.d, N, N + 1, wide(A), wide(B), table.K, table.rows, "", "",
                         table.A_K_exact, table.B_K_exact, table.K_exact)
    if not check_plan(table, x, v).accepted:
        return
    it = iter(picks * 10)
    pick = lambda lo, hi: (Fraction(lo), Fraction(hi), (Fraction(lo) + Fraction(hi)) / 2,  # noqa: E731
                           Fraction(lo) + (Fraction(hi) - Fraction(lo)) / 3)[next(it)]
    A2 = [[pick(lo, hi) for lo, hi in r] for r in table.A_K]
    B2 = [[pick(lo, hi) for lo, hi in r] for r in table.B_K]
    values = exact_values(A2, B2, K, rows, x, v, N)
    assert all(val <= Fraction(r) for val, r in zip(values, rhs, strict=True))


def _reference_dot(row, vec):
    from mrverify.runtime.monitor import add, mul

    s = (0.0, 0.0)
    for r, x in zip(row, vec, strict=True):
        s = add(s, mul(r, x))
    return s


@settings(max_examples=200, derandomize=True, deadline=None)
@given(st.lists(st.tuples(small, small, small, small), min_size=1, max_size=6))
def test_dot_is_the_composition_of_add_and_mul_bit_for_bit(terms):
    from mrverify.runtime.monitor import dot

    row = [(min(a, b), max(a, b)) for a, b, _, _ in terms]
    vec = [(min(c, d), max(c, d)) for _, _, c, d in terms]
    assert dot(row, vec) == _reference_dot(row, vec)
