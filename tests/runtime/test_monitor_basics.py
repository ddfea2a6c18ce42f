"""The monitor's table is immutable and built from the certificate's exact data with directed
rounding; malformed plans are refused."""

from __future__ import annotations

import dataclasses
import math
from fractions import Fraction

import numpy as np
import pytest

from mrverify.runtime.data import monitor_table, planner_data, round_down, round_up
from mrverify.runtime.monitor import check_plan

from ._shipped import FLOOR_CERT


@pytest.fixture(scope="module")
def table():
    return monitor_table(FLOOR_CERT)


def test_table_and_rows_are_immutable(table):
    with pytest.raises(dataclasses.FrozenInstanceError):
        table.rows = ()
    with pytest.raises(dataclasses.FrozenInstanceError):
        table.rows[0].rhs = 2.0


def test_rounding_is_directed():
    for r in (Fraction(1, 10), Fraction(-1, 3), Fraction(2, 7) * 10**-300, Fraction(3, 2)):
        lo, hi = round_down(r), round_up(r)
        assert Fraction(lo) <= r <= Fraction(hi)
        assert lo == hi if Fraction(lo) == r else math.nextafter(lo, math.inf) == hi


def test_rows_are_the_certified_ones_rounded_down(table):
    """Every rhs is the largest double <= b - s_k(c), in the table's order (k, kind, index)."""
    N = table.horizon
    assert [(r.k, r.kind, r.index) for r in table.rows] == (
        [(k, kind, i) for k in range(N + 1) for kind, m in (("state", 3), ("input", 2))
         for i in range(m)] + [(N, "terminal", i) for i in range(5)])
    for r in table.rows:
        assert Fraction(r.rhs) <= r.rhs_exact < Fraction(math.nextafter(r.rhs, math.inf))
    # k = 1 state row 0: x <= 1 - s_1 with s_1 = 100000000001/1000000000000 (the tube claim)
    row = next(r for r in table.rows if (r.k, r.kind, r.index) == (1, "state", 0))
    assert row.rhs_exact == 1 - Fraction(100000000001, 10**12)
    (lo, hi), = table.A_K[0]
    (c_lo, c_hi), = table.A_K_exact[0]
    assert Fraction(lo) <= c_lo and c_hi <= Fraction(hi) and lo < hi


def test_planner_rhs_lie_below_the_monitors(table):
    p = planner_data(FLOOR_CERT)
    rhs = {(r.k, r.kind, r.index): r.rhs for r in table.rows}
    for k in range(table.horizon + 1):
        for i in range(3):
            assert p.sets.state_rhs[k, i] < rhs[(k, "state", i)]
    assert np.all(p.sets.terminal_rhs < [rhs[(table.horizon, "terminal", i)] for i in range(5)])


@pytest.mark.parametrize(("x", "v", "match"), [
    ([0.5], [[0.0]] * 5, "plan of shape"),
    ([0.5, 0.1], [[0.0]] * 6, "plan of shape"),
    ([0.5], [[float("nan")]] + [[0.0]] * 5, "not finite"),
    ([float("inf")], [[0.0]] * 6, "not finite"),
])
def test_malformed_plans_are_refused(table, x, v, match):
    d = check_plan(table, x, v)
    assert not d.accepted and d.row is None and match in d.reason


def test_a_state_outside_X_is_refused_at_k0(table):
    d = check_plan(table, [1.0 + 1e-15], [[0.0]] * 6)
    assert not d.accepted and (d.row.k, d.row.kind, d.row.index) == (0, "state", 0)
