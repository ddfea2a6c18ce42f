"""Tube MPC planner (eq. ftocp / eq. vPolicy) on the Segway examples.

Besides ``mrverify.tube.sets_for_design.compute_sets``, tightened sets come from
``box_tube_sets`` below: the tube of a box ``W`` with half-widths ``r``,
``h(E_k, c) = sum_{j<k} sum_i |((A_K^j)' c)_i| r_i``, no terminal set. The
fixture itself is checked against the published code's tightening files.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from mrverify.control.planner.mpc_sets import MpcSets
from mrverify.control.planner.tube_mpc import TubeMpc
from mrverify.design import load_design
from tests.data import published

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples" / "segway"


def box_half_widths(design) -> np.ndarray:
    """Half-widths of the box S_e_bar ("box" of the ellipsoid, or a given box)."""
    if design.S_e_outer.kind == "box":
        return 1.0 / np.sqrt(np.diag(design.S_e.Q_e))
    H = design.S_e_outer.given
    return np.array([H.b[np.argmax(H.A[:, i])] for i in range(design.n)])


def box_tube_sets(design, *, period=None, horizon=None) -> MpcSets:
    """Stand-in for compute_sets: tube of the box S_e_bar under A_K, no terminal set."""
    period = design.planner_period if period is None else period
    N = design.horizon if horizon is None else horizon
    s = MpcSets.untightened(design, period=period, horizon=N)
    r = box_half_widths(design)

    def support(C):  # rows c -> (N + 1, m) supports h(E_k, c)
        out, D = np.zeros((N + 1, C.shape[0])), C.copy()
        for k in range(1, N + 1):
            out[k] = out[k - 1] + np.abs(D) @ r
            D = D @ s.A_K
        return out

    return dataclasses.replace(s, state_rhs=s.state_rhs - support(s.state_rows),
                               input_rhs=s.input_rhs - support(s.input_rows @ s.K),
                               terminal_reason="test fixture: no terminal set")


def _check_prediction(mpc: TubeMpc, x0, sol, atol=1e-7):
    s = mpc.sets
    assert sol.ok
    np.testing.assert_allclose(sol.x[0], x0, atol=atol)
    np.testing.assert_allclose(sol.x[1:], sol.x[:-1] @ s.A_K.T + sol.v[:-1] @ s.B_K.T, atol=atol)
    assert np.all(sol.x @ s.state_rows.T <= s.state_rhs + atol)
    assert np.all((sol.v + sol.x @ s.K.T) @ s.input_rows.T <= s.input_rhs + atol)


def test_fixture_matches_published_tightening():
    d = load_design(EXAMPLES / "published-code" / "example1.toml")
    s = box_tube_sets(d)
    u_pub = published.parameter(0.5, "u_tightening")
    x_pub = published.parameter(0.5, "x_tightening")
    # input row +v: rhs[k] = 25 - h(K E_k, +1); the file stores -h (5 significant digits)
    np.testing.assert_allclose(s.input_rhs[:, 0] - 25.0, u_pub, atol=1e-4)
    # state rows +v, +theta, +omega (the file's position row is computed differently)
    for i in (1, 2, 3):
        row = int(np.flatnonzero(np.all(s.state_rows == np.eye(4)[i], axis=1))[0])
        np.testing.assert_allclose(s.state_rhs[:, row] - d.X_d.b[row], x_pub[i], atol=1e-4)


@pytest.mark.parametrize("backend", ["clarabel", "cvxpy"])
@pytest.mark.parametrize("name", ["example1", "example2"])
def test_goal_is_an_equilibrium(name, backend):
    d = load_design(EXAMPLES / f"{name}.toml")
    mpc = TubeMpc.from_design(d, box_tube_sets(d), backend=backend)
    x = d.goal.copy()
    A_bar = mpc.sets.A_K - mpc.sets.B_K @ mpc.K  # T = I for the Segway
    for k in range(4):
        r = mpc.plan(x, k * mpc.period)
        assert r.ok
        np.testing.assert_allclose(r.v, 0.0, atol=1e-7)
        np.testing.assert_allclose(r.predicted, 0.0, atol=1e-7)
        x = A_bar @ x + mpc.sets.B_K @ r.v
    np.testing.assert_allclose(x, d.goal, atol=1e-7)


@pytest.mark.parametrize("name", ["example1", "example2"])
def test_first_plan_feasible_and_tightened(name):
    d = load_design(EXAMPLES / f"{name}.toml")
    mpc = TubeMpc.from_design(d, box_tube_sets(d), solver="clarabel")
    x0 = np.array([-1.0, 0.0, 0.0, 0.0])
    r = mpc.plan(x0, 0.0)
    assert r.ok and r.status == "Solved"
    sol = mpc.solve(x0)
    _check_prediction(mpc, x0, sol)
    np.testing.assert_allclose(r.predicted, sol.x, atol=1e-9)
    np.testing.assert_array_equal(r.xbar, x0)
    assert r.predicted.shape == (d.horizon + 1, d.n)
    # the tightening is really there: step k's input bound is below V's
    assert np.all(mpc.sets.input_rhs[1:] < d.V.b - 1.0)


def test_theta_constraint_active_and_respected(ex2):
    """From a far start the tightened |theta| bound binds; the plan touches it, not more."""
    mpc = TubeMpc.from_design(ex2, box_tube_sets(ex2))
    x0 = np.array([-20.0, 0.0, 0.0, 0.0])
    sol = mpc.solve(x0)
    _check_prediction(mpc, x0, sol)
    slack = mpc.sets.state_rhs - sol.x @ mpc.sets.state_rows.T
    assert slack.min() < 1e-6
    assert np.abs(sol.x[:, 2]).max() < 0.78 - 0.05  # E_1 already removes theta's half-width 0.05
    loose = TubeMpc.from_design(ex2, MpcSets.untightened(ex2, period=0.1, horizon=10)).solve(x0)
    assert np.abs(loose.x[:, 2]).max() > np.abs(sol.x[:, 2]).max() + 0.05


def test_policy_is_v0_plus_K_x0(ex1):
    mpc = TubeMpc.from_design(ex1, box_tube_sets(ex1))
    x0 = np.array([-1.0, 0.3, 0.05, -0.2])
    assert abs((mpc.K @ x0).item()) > 0.5  # the K x term matters
    r = mpc.plan(x0, 0.0)
    sol = mpc.solve(x0)
    np.testing.assert_allclose(r.v, sol.v[0] + mpc.K @ sol.x[0], atol=1e-9)
    assert abs(float(r.v[0] - sol.v[0, 0])) > 0.5


def test_objective_is_the_literal_cost(ex2):
    mpc = TubeMpc.from_design(ex2, box_tube_sets(ex2))
    x0 = np.array([-1.0, 0.2, 0.0, 0.1])
    sol = mpc.solve(x0)
    w = mpc.weights
    e = sol.x - w.goal
    literal = (np.einsum("ki,ij,kj->", e, w.Q, e) + np.einsum("ki,ij,kj->", sol.v, w.R, sol.v)
               + e[-1] @ w.Q_F @ e[-1])
    assert sol.objective == pytest.approx(literal, rel=1e-7)


@pytest.mark.parametrize("name", ["example1", "example2"])
def test_cvxpy_and_direct_clarabel_agree(name):
    d = load_design(EXAMPLES / f"{name}.toml")
    sets = box_tube_sets(d)
    direct = TubeMpc.from_design(d, sets, backend="clarabel")
    viacp = TubeMpc.from_design(d, sets, backend="cvxpy")
    rng = np.random.default_rng(3)
    starts = [np.array([-1.0, 0, 0, 0])] + [rng.uniform([-3, -0.5, -0.2, -0.5], [3, 0.5, 0.2, 0.5])
                                            for _ in range(4)]
    for x0 in starts:
        a, b = direct.solve(x0), viacp.solve(x0)
        assert a.ok and b.ok
        assert a.objective == pytest.approx(b.objective, rel=1e-6)
        scale = max(1.0, np.abs(b.v).max())
        np.testing.assert_allclose(a.v[0], b.v[0], atol=1e-4 * scale)


@pytest.mark.parametrize("backend,status", [("clarabel", "PrimalInfeasible"),
                                            ("cvxpy", "infeasible")])
def test_infeasible_without_previous_plan(ex2, backend, status, caplog):
    mpc = TubeMpc.from_design(ex2, box_tube_sets(ex2), backend=backend)
    x = np.array([0.0, 0.0, 1.5, 0.0])
    with caplog.at_level("WARNING", logger="mrverify.control.planner.tube_mpc"):
        r = mpc.plan(x, 0.0)
    assert not r.ok
    assert r.status == status
    assert "fallback" in r.note and "no previous plan" in r.note
    np.testing.assert_array_equal(r.v, 0.0)
    assert r.predicted is None
    assert "fallback" in caplog.text


def test_infeasible_uses_shifted_previous_plan(ex2):
    mpc = TubeMpc.from_design(ex2, box_tube_sets(ex2))
    x0 = np.array([-1.0, 0.0, 0.0, 0.0])
    first = mpc.solve(x0)
    assert mpc.plan(x0, 0.0).ok
    T = mpc.period
    for j in (1, 2):  # consecutive failures walk down the same optimal plan
        x = np.array([0.0, 0.0, 1.5, 0.0])
        r = mpc.plan(x, j * T)
        assert not r.ok and r.status == "PrimalInfeasible"
        expected = first.v[j] + mpc.K @ x
        np.testing.assert_allclose(r.v, np.clip(expected, -20.0, 20.0), atol=1e-6)
        assert f"v_bar[{j}]" in r.note
        # the prediction is the roll-out of the shifted plan, not a solver iterate
        np.testing.assert_allclose(r.predicted[1], mpc.sets.A_K @ x + mpc.sets.B_K @ first.v[j])
    r = mpc.plan(np.array([0.0, 0.0, 1.5, 0.0]), (mpc.horizon + 1) * T)
    assert "exhausted" in r.note and not r.ok


def test_fallback_input_stays_in_V(ex2):
    mpc = TubeMpc.from_design(ex2, box_tube_sets(ex2))
    assert mpc.plan(np.zeros(4), 0.0).ok
    x = np.array([0.0, 0.0, 2.5, 0.0])  # K x = 26 > 20
    r = mpc.plan(x, mpc.period)
    assert not r.ok and "projected onto V" in r.note
    assert abs(float(r.v[0])) <= 20.0 + 1e-6


def test_reset_forgets_previous_plan(ex2):
    mpc = TubeMpc.from_design(ex2, box_tube_sets(ex2))
    assert mpc.plan(np.zeros(4), 0.0).ok
    mpc.reset()
    r = mpc.plan(np.array([0.0, 0.0, 1.5, 0.0]), mpc.period)
    assert "no previous plan" in r.note


def test_sets_are_immutable(ex1):
    s = box_tube_sets(ex1)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.K = np.zeros((1, 4))
    with pytest.raises(ValueError):
        s.input_rhs[0, 0] = 1.0


def _bad(**changes):
    def make(design):
        return dataclasses.replace(MpcSets.untightened(design, period=0.5, horizon=10), **changes)
    return make


@pytest.mark.parametrize("make_sets,exc,match", [
    (_bad(K=np.zeros((1, 3))), ValueError, r"sets\.K must have shape \(1, 4\)"),
    (_bad(input_rhs=np.zeros((10, 2))), ValueError, r"sets\.input_rhs must have shape \(11, 2\)"),
    (_bad(state_rows=np.zeros((1, 4))), ValueError, r"sets\.state_rhs must have shape"),
    (_bad(terminal_rows=np.zeros((1, 4))), ValueError, "both given or both None"),
    (_bad(input_rhs=np.full((11, 2), np.inf)), ValueError, "finite"),
    (lambda d: object(), TypeError, "sets must be an MpcSets or a DesignSets; got object"),
])
def test_bad_sets_are_rejected(ex1, make_sets, exc, match):
    with pytest.raises(exc, match=match):
        TubeMpc.from_design(ex1, make_sets(ex1))


@pytest.mark.parametrize("kwargs,x,exc,match", [
    ({"backend": "osqp"}, None, ValueError, "accepted: clarabel, cvxpy"),
    ({}, [0.0, 0.0, 0.0], ValueError, "length 4"),
    ({}, [0.0, np.nan, 0.0, 0.0], ValueError, "finite"),
])
def test_bad_arguments(ex1, kwargs, x, exc, match):
    with pytest.raises(exc, match=match):
        TubeMpc.from_design(ex1, box_tube_sets(ex1), **kwargs).plan(x, 0.0)


@pytest.mark.parametrize("name", ["example1", "example2"])
def test_with_compute_sets(name):
    """The real tube floor: same tightening as the fixture, and its terminal set is met."""
    from mrverify.tube import sets_for_design as pipeline
    d = load_design(EXAMPLES / f"{name}.toml")
    real = MpcSets.coerce(pipeline.compute_sets(d))
    fixture = box_tube_sets(d)
    np.testing.assert_allclose(real.state_rhs, fixture.state_rhs, atol=1e-9)
    np.testing.assert_allclose(real.input_rhs, fixture.input_rhs, atol=1e-9)
    mpc = TubeMpc.from_design(d, real)
    x0 = np.array([-1.0, 0.0, 0.0, 0.0])
    sol = mpc.solve(x0)
    _check_prediction(mpc, x0, sol)
    if real.terminal_rows is not None:
        assert np.all(real.terminal_rows @ sol.x[-1] <= real.terminal_rhs + 1e-7)
    else:
        assert real.terminal_reason
