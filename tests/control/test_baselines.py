"""Single-rate baselines: linear MPC (QP) and nonlinear MPC (casadi + IPOPT)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla

from mrverify.control.planner.baselines import LinearMpc, NonlinearMpc, rate_period
from mrverify.control.planner.mpc_sets import MpcSets, resample_tightening
from mrverify.design.symbolic import compile_vector, make_symbols

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "segway"


def _zoh(A, B, T):
    n, d = B.shape
    M = np.zeros((n + d, n + d))
    M[:n, :n], M[:n, n:] = A, B
    E = sla.expm(M * T)
    return E[:n, :n], E[:n, n:]


def test_linear_mpc_at_100hz_n500_builds_once_and_solves(ex1):
    mpc = LinearMpc.from_design(ex1, rate_hz=100, horizon=500, tightening=False)
    r = mpc.plan(ex1.initial_state, 0.0)
    assert r.ok and r.status == "Solved"
    assert r.predicted.shape == (501, 4)
    assert mpc._mpc._qp.size == (501 * 5, 501 * 4, 501 * 2)  # sparse QP, built once
    assert mpc._mpc._qp.updates_in_place           # its build time: bench_planners.py
    # the model really is the 10 ms discretisation
    A_bar, B_bar = _zoh(ex1.A, ex1.B, 0.01)
    s = mpc.sets
    np.testing.assert_allclose(s.A_K, A_bar + B_bar @ ex1.gain.K, atol=1e-12)
    X = r.predicted
    np.testing.assert_allclose(X[1], s.A_K @ X[0] + s.B_K @ mpc.solve(X[0]).v[0], atol=1e-7)
    assert abs(float(r.v[0])) <= 20.0 + 1e-7


def test_linear_mpc_plain_form_applies_v0(ex1):
    pre = LinearMpc.from_design(ex1, rate_hz=20, horizon=100, tightening=False)
    plain = LinearMpc.from_design(ex1, rate_hz=20, horizon=100, tightening=False,
                                  prestabilised=False)
    x0 = np.array([-1.0, 0.3, 0.05, -0.2])
    sol = plain.solve(x0)
    np.testing.assert_allclose(plain.plan(x0, 0.0).v, sol.v[0], atol=1e-12)
    np.testing.assert_array_equal(plain.K, 0.0)
    A_bar, B_bar = _zoh(ex1.A, ex1.B, 0.05)
    np.testing.assert_allclose(plain.sets.A_K, A_bar, atol=1e-12)
    # the two forms charge different inputs, so their plans differ
    assert abs(float(pre.plan(x0, 0.0).v[0] - plain.plan(x0, 0.0).v[0])) > 1e-3


def test_linear_mpc_uses_given_tightening(ex2):
    """Example 2 at 20 Hz with the 10 Hz tube applied at the same times."""
    coarse = MpcSets.untightened(ex2, period=0.1, horizon=10)
    shrink = np.r_[0.0, np.linspace(0.45, 0.5, 10)][:, None]
    coarse = MpcSets(coarse.A_K, coarse.B_K, coarse.K, coarse.state_rows,
                     coarse.state_rhs - shrink, coarse.input_rows, coarse.input_rhs - 4 * shrink)
    fine = MpcSets.untightened(ex2, period=0.05, horizon=20)
    sets = resample_tightening(coarse, design_period=0.1, base=fine, period=0.05)
    # step k at 20 Hz (time k/20) uses design step ceil(k/2)
    np.testing.assert_array_equal(sets.state_rhs[[0, 1, 2, 3, 20]],
                                  coarse.state_rhs[[0, 1, 1, 2, 10]])
    mpc = LinearMpc.from_design(ex2, rate_hz=20, horizon=20, sets=sets, tightening="design-time")
    x0 = np.array([-20.0, 0.0, 0.0, 0.0])
    sol = mpc.solve(x0)
    assert sol.ok
    assert np.all(sol.x @ sets.state_rows.T <= sets.state_rhs + 1e-7)
    assert np.all((sol.v + sol.x @ sets.K.T) @ sets.input_rows.T <= sets.input_rhs + 1e-7)
    # the tightening changes the answer: the untightened plan violates it
    loose = LinearMpc.from_design(ex2, rate_hz=20, horizon=20, tightening=False).solve(x0)
    violation = max((loose.x @ sets.state_rows.T - sets.state_rhs).max(),
                    ((loose.v + loose.x @ sets.K.T) @ sets.input_rows.T - sets.input_rhs).max())
    assert violation > 0.05


def test_resample_refuses_a_longer_window(ex2):
    coarse = MpcSets.untightened(ex2, period=0.1, horizon=10)
    fine = MpcSets.untightened(ex2, period=0.01, horizon=200)
    with pytest.raises(ValueError, match="more than the design tube"):
        resample_tightening(coarse, design_period=0.1, base=fine, period=0.01)


@pytest.mark.parametrize("rate,horizon,exc,match", [
    (3, 10, ValueError, r"rate_hz=3: period 0.333333 s: expected a positive whole multiple of the low-level period 0.001 s"),
    (0, 10, ValueError, "rate_hz must be positive"),
    ("fast", 10, TypeError, "rate_hz must be a number"),
    (2000, 10, ValueError, "expected a positive whole multiple"),
    (20, 0, ValueError, "horizon must be a positive integer"),
    (20, 2.5, ValueError, "horizon must be a positive integer"),
])
def test_bad_rates_and_horizons(ex1, rate, horizon, exc, match):
    with pytest.raises(exc, match=match):
        LinearMpc.from_design(ex1, rate_hz=rate, horizon=horizon, tightening=False)


def test_unknown_tightening_lists_the_accepted(ex1):
    with pytest.raises(ValueError, match="accepted: True/'rate', 'design-time', False/'none'"):
        LinearMpc.from_design(ex1, rate_hz=20, horizon=10, tightening="loose")


def test_rate_period_is_exact(ex1):
    assert rate_period(ex1, 20) == 0.05 and rate_period(ex1, 100) == 0.01


def test_nonlinear_mpc_without_casadi_names_the_extra(ex1, monkeypatch):
    monkeypatch.setitem(sys.modules, "casadi", None)  # import casadi now fails
    with pytest.raises(ImportError, match=r"pip install mrverify\[nmpc\]"):
        NonlinearMpc.from_design(ex1, rate_hz=20, horizon=10)


def _rk4(design, x, w, h):
    syms = make_symbols(design.states)
    f, g = compile_vector(design.f, syms), compile_vector(design.g, syms)

    def ode(z):
        return f(z).ravel() + g(z) @ w

    k1 = ode(x)
    k2 = ode(x + h / 2 * k1)
    k3 = ode(x + h / 2 * k2)
    k4 = ode(x + h * k3)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def test_nonlinear_mpc_solves_from_x0(ex1):
    pytest.importorskip("casadi")
    mpc = NonlinearMpc.from_design(ex1, rate_hz=20, horizon=100)
    x0 = ex1.initial_state
    r = mpc.plan(x0, 0.0)
    assert r.ok and r.status == "Solve_Succeeded"
    X = r.predicted
    assert X.shape == (101, 4)
    np.testing.assert_allclose(X[0], x0, atol=1e-12)
    # the casadi model is the design's f + g w: compare one RK4 step computed with numpy
    np.testing.assert_allclose(X[1], _rk4(ex1, x0, r.v, 0.05), atol=1e-6)
    assert abs(float(r.v[0])) <= 20.0 + 1e-6
    assert r.v[0] < 0.0  # goal is ahead (p = -1 -> 0): the Segway first leans back
    # warm-started second solve from the predicted state is also optimal
    r2 = mpc.plan(X[1], 0.05)
    assert r2.ok
    assert r2.solve_time < 5.0


def test_nonlinear_mpc_at_goal_stays(ex1):
    pytest.importorskip("casadi")
    mpc = NonlinearMpc.from_design(ex1, rate_hz=20, horizon=20)
    r = mpc.plan(np.zeros(4), 0.0)
    assert r.ok
    np.testing.assert_allclose(r.v, 0.0, atol=1e-6)
    np.testing.assert_allclose(r.predicted, 0.0, atol=1e-6)


def test_nonlinear_mpc_infeasible_falls_back(ex2):
    pytest.importorskip("casadi")
    mpc = NonlinearMpc.from_design(ex2, rate_hz=10, horizon=10)
    first = mpc.plan(ex2.initial_state, 0.0)
    assert first.ok
    r = mpc.plan(np.array([0.0, 0.0, 1.5, 0.0]), 0.1)
    assert not r.ok
    assert r.status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    assert "fallback" in r.note and "w*[1]" in r.note
    assert r.predicted is None
    np.testing.assert_array_equal(r.v, mpc._last[2][:, 1])  # the first plan's w*_1


def test_rate_tightening_empties_example2_at_20hz(ex2):
    """W added at every 50 ms step empties |theta| <= 0.78 within 1 s; design-time does not."""
    rate = LinearMpc.from_design(ex2, rate_hz=20, horizon=20, tightening=True)
    assert rate.sets.state_rhs[-1].min() < 0.0
    r = rate.plan(ex2.initial_state, 0.0)
    assert not r.ok and r.status == "PrimalInfeasible"
    same_times = LinearMpc.from_design(ex2, rate_hz=20, horizon=20, tightening="design-time")
    assert same_times.plan(ex2.initial_state, 0.0).ok


@pytest.mark.slow
def test_nonlinear_mpc_at_100hz_n500_solves(ex1):
    """The paper's high-rate nonlinear MPC (about 3 s to build, 0.1 s per solve)."""
    pytest.importorskip("casadi")
    mpc = NonlinearMpc.from_design(ex1, rate_hz=100, horizon=500)
    r = mpc.plan(ex1.initial_state, 0.0)
    assert r.ok and r.status == "Solve_Succeeded"
    np.testing.assert_allclose(r.predicted[1], _rk4(ex1, ex1.initial_state, r.v, 0.01), atol=1e-6)


@pytest.mark.parametrize(("scaling", "factor"), [("per-step", 1.0), ("per-time", 0.1)])
def test_stage_weights_scaling(scaling, factor):
    from mrverify.control.planner.mpc_sets import stage_weights
    from mrverify.design import load_embedded

    design = load_embedded()
    Q, R = stage_weights(design, 0.05, scaling)
    np.testing.assert_allclose(Q, np.asarray(design.Q) * factor)
    np.testing.assert_allclose(R, np.asarray(design.R) * factor)


def test_stage_weights_rejects_unknown_scaling():
    from mrverify.control.planner.mpc_sets import stage_weights
    from mrverify.design import load_embedded

    with pytest.raises(ValueError, match="per-time, per-step"):
        stage_weights(load_embedded(), 0.05, "per-hour")
