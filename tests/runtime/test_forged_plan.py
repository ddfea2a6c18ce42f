"""A forged plan, one row violated by 1e-9, is refused naming that row; its twin inside the row
is accepted; on the trial where it is proposed the certified fallback keeps Properties 1-4."""

from __future__ import annotations

import dataclasses
from fractions import Fraction

import numpy as np
import pytest

from mrverify.loop.properties import monitor_properties
from mrverify.runtime import REFUSED, check_plan, load_certified, monitor_counts

from ._shipped import FLOOR_CERT, FLOOR_DESIGN

EPS = Fraction(1, 10**9)


@pytest.fixture(scope="module")
def runtime():
    return load_certified(FLOOR_CERT, FLOOR_DESIGN)


def exact_rows(table, x, v):
    """Every row's exact value with A_K, B_K at their exact interval midpoints: [(row, value)]."""
    A = [[(lo + hi) / 2 for lo, hi in r] for r in table.A_K_exact]
    B = [[(lo + hi) / 2 for lo, hi in r] for r in table.B_K_exact]
    K = table.K_exact
    xs = [[Fraction(xi) for xi in x]]
    for k in range(table.horizon):
        xk, vk = xs[-1], [Fraction(vi) for vi in v[k]]
        xs.append([sum(A[i][j] * xk[j] for j in range(table.n))
                   + sum(B[i][j] * vk[j] for j in range(table.d)) for i in range(table.n)])
    out = []
    for row in table.rows:
        if row.kind == "input":
            vec = [Fraction(v[row.k][i]) + sum(K[i][j] * xs[row.k][j] for j in range(table.n))
                   for i in range(table.d)]
        else:
            vec = xs[row.k]
        out.append((row, sum(c * y for c, y in zip(row.coeffs_exact, vec, strict=True))))
    return out


def accepted_plan(runtime):
    """The reset state and optimal plan of the second planner call of a real run."""
    traj = runtime.simulate()
    x = traj.x_plus[1].copy()
    sol = runtime.planner.solve(x)
    assert sol.ok and check_plan(runtime.table, x, sol.v).accepted
    return x, sol.v.copy()


def forge(table, x, v, index: int, offset: Fraction) -> np.ndarray:
    """``v`` with v_0 moved so that input row ``index`` at k = 0 has exact value rhs + offset."""
    row = next(r for r in table.rows if r.k == 0 and r.kind == "input" and r.index == index)
    (a,) = row.coeffs_exact                 # d = 1: a (v_0 + K x_0)
    Kx = sum(kij * Fraction(xj) for kij, xj in zip(table.K_exact[0], x, strict=True))
    target = (row.rhs_exact + offset) / a - Kx
    w = v.copy()
    w[0, 0] = float(target)
    return w


@pytest.mark.parametrize("index", [0, 1])
def test_forged_plan_is_refused_naming_the_row_and_its_twin_accepted(runtime, index):
    table = runtime.table
    x, v = accepted_plan(runtime)
    bad = forge(table, x, v, index, EPS)
    values = exact_rows(table, x, bad)
    over = [(r, val - r.rhs_exact) for r, val in values if val > r.rhs_exact]
    assert len(over) == 1                                   # exactly one row, by 1e-9
    row, excess = over[0]
    assert (row.k, row.kind, row.index) == (0, "input", index)
    assert abs(excess - EPS) < Fraction(1, 10**15)
    assert min(r.rhs_exact - val for r, val in values if r is not row) > Fraction(1, 10**3)
    d = check_plan(table, x, bad)
    assert not d.accepted and d.row is row
    assert d.rhs == row.rhs and d.upper > d.rhs and abs(d.upper - d.rhs - 1e-9) < 1e-12
    good = forge(table, x, v, index, -EPS)
    assert all(val <= r.rhs_exact for r, val in exact_rows(table, x, good))
    assert check_plan(table, x, good).accepted
    assert np.count_nonzero(good != bad) == 1               # the same plan but for v_0


def _inject(runtime, monkeypatch, offset: Fraction, index: int = 0):
    """Run a trial in which the second QP answer is the forged plan; returns (traj, first plan)."""
    planner, qp = runtime.planner, runtime.planner._qp
    real, calls, first = qp.solve, [], []

    def solve(x, *args, **kwargs):
        sol = real(x, *args, **kwargs)
        calls.append(1)
        if len(calls) == 1:
            first.append(sol.v.copy())
        if len(calls) == 2:
            sol = dataclasses.replace(sol, v=forge(planner.table, x, sol.v, index, offset))
        return sol

    monkeypatch.setattr(qp, "solve", solve)
    return runtime.simulate(engine="python"), first[0]


def test_refused_plan_is_never_applied_and_the_fallback_keeps_properties(runtime, monkeypatch):
    traj, first = _inject(runtime, monkeypatch, EPS)
    counts = monitor_counts(traj)
    assert counts.refused == 1 and counts.checked == len(traj.plan_t) == 10
    assert runtime.planner.refused == 1
    assert traj.plan_status[1] == REFUSED and not traj.plan_ok[1]
    assert "k=0 input row 0" in traj.plan_note[1]
    events = traj.events_of("planner_fallback")
    assert len(events) == 1 and "k=0 input row 0" in events[0].message and events[0].t == 0.5
    refusal = runtime.planner.refusals[0]
    assert (refusal.t, refusal.decision.row.k, refusal.decision.row.kind,
            refusal.decision.row.index) == (0.5, 0, "input", 0)
    # the certified shifted plan: v_bar_1 of the first plan with the tube feedback on x^+(0.5)
    K = runtime.planner.K
    expected = first[1] + K @ traj.x_plus[1]
    np.testing.assert_array_equal(traj.v_plan[1], expected)
    forged_u = forge(runtime.table, traj.x_plus[1], first, 0, EPS)[0] + K @ traj.x_plus[1]
    assert not np.allclose(traj.v_plan[1], forged_u)
    props = monitor_properties(traj, runtime.design)
    for name in ("property_1", "property_2", "property_3", "property_4"):
        assert props[name].worst_margin >= 0, (name, props[name].summary())


def test_the_twin_inside_the_row_is_applied(runtime, monkeypatch):
    traj, _ = _inject(runtime, monkeypatch, -EPS)
    assert monitor_counts(traj).refused == 0 and all(traj.plan_ok)
    x = traj.x_plus[1]
    twin = forge(runtime.table, x, runtime.planner.solve(x).v, 0, -EPS)
    np.testing.assert_allclose(traj.v_plan[1], twin[0] + runtime.planner.K @ x, rtol=0, atol=1e-15)


def test_a_refused_first_plan_falls_back_to_the_certificates_initial_plan(runtime, monkeypatch):
    """Refused at t = 0, before any accepted plan: the fallback applies v_0 of the certificate's
    verified initial plan (mpc_initial_feasibility) with the tube feedback, not v = 0."""
    import json

    cert = json.loads(FLOOR_CERT.read_text())
    inputs = next(c for c in cert["claims"] if c["id"] == "mpc_initial_feasibility")["evidence"]["inputs"]
    planner, qp = runtime.planner, runtime.planner._qp
    real, calls = qp.solve, []

    def solve(x, *args, **kwargs):
        sol = real(x, *args, **kwargs)
        calls.append(1)
        if len(calls) == 1:
            sol = dataclasses.replace(sol, v=forge(planner.table, x, sol.v, 1, EPS))
        return sol

    monkeypatch.setattr(qp, "solve", solve)
    traj = runtime.simulate(engine="python")
    assert traj.plan_status[0] == REFUSED and "k=0 input row 1" in traj.plan_note[0]
    x0 = traj.x_plus[0]
    expected = float(Fraction(inputs[0][0])) + planner.K @ x0
    np.testing.assert_array_equal(traj.v_plan[0], expected)
    props = monitor_properties(traj, runtime.design)
    assert all(props[f"property_{i}"].worst_margin >= 0 for i in range(1, 5))
