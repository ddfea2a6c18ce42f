"""Integrators against solve_ivp, step doubling, the planning model's exact flow, published data."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.integrate import solve_ivp

from mrverify.loop.integrate import PlanningFlow, compile_rhs, make_step
from tests.data import published
from tests.loop._doubles import example

DESIGN = example("example1.toml")
RHS = compile_rhs(DESIGN)
RNG = np.random.default_rng(0)
W = RNG.uniform(-5.0, 5.0, size=500)          # one input per 1 ms period (ZOH), 0.5 s
X0 = (0.0, 1.0, 0.6, 2.0)                      # far from upright: |x| reaches 8


def run(step, x0=X0, inputs=W):
    x, out = tuple(x0), [x0]
    for w in inputs:
        x = step(x, (float(w),))
        out.append(x)
    return np.array(out)


def reference(x0=X0, inputs=W, rtol=1e-10):
    x, out = np.array(x0, dtype=float), [np.array(x0, dtype=float)]
    for w in inputs:
        sol = solve_ivp(lambda t, y, w=w: RHS(*y, w), (0.0, DESIGN.low_level_period), x,
                        method="DOP853", rtol=rtol, atol=1e-12)
        x = sol.y[:, -1]
        out.append(x)
    return np.array(out)


REF = reference()


def test_rk4_agrees_with_dop853():
    err = np.abs(run(make_step(DESIGN)) - REF).max()
    assert err < 1e-9                                      # measured 4e-13


def test_rk4_step_doubling_shows_fourth_order():
    x1, x2, x4 = (run(make_step(DESIGN, substeps=s)) for s in (1, 2, 4))
    e1, e2 = np.abs(x1 - x4).max(), np.abs(x2 - x4).max()
    assert e2 < 1e-11
    assert 10.0 < e1 / e2 < 25.0                           # 2^4 = 16 for a 4th-order method


def test_euler10_is_first_order_and_much_less_accurate():
    err = np.abs(run(make_step(DESIGN, integrator="euler10")) - REF).max()
    assert 1e-5 < err < 5e-3


def test_planning_flow_is_exact_zoh():
    m = DESIGN.steps_per_period
    flow = PlanningFlow(DESIGN.A, DESIGN.B, DESIGN.low_level_period, m)
    n, d = DESIGN.B.shape
    M = np.zeros((n + d, n + d))
    M[:n, :n], M[:n, n:] = DESIGN.A * DESIGN.planner_period, DESIGN.B * DESIGN.planner_period
    E = sla.expm(M)
    xbar0, v = np.array([-1.0, 0.2, 0.05, -0.1]), np.array([3.0])
    seq = flow.sequence(xbar0, v)
    assert seq.shape == (m + 1, n)
    assert np.allclose(seq[-1], E[:n, :n] @ xbar0 + E[:n, n:] @ v, rtol=1e-12, atol=1e-12)
    assert np.allclose(seq[1], flow.A_d @ xbar0 + flow.B_d @ v, rtol=1e-14, atol=1e-15)
    assert np.array_equal(seq[0], xbar0)


@pytest.mark.parametrize(("kwargs", "match"), [
    (dict(integrator="rk45"), "integrator must be one of rk4, euler10"),
    (dict(substeps=0), "substeps must be a positive integer"),
    (dict(substeps=2.0), "substeps must be a positive integer"),
])
def test_bad_integrator_options(kwargs, match):
    with pytest.raises(ValueError, match=match):
        make_step(DESIGN, **kwargs)


def test_euler10_replays_the_published_data():
    """The stored total input, held 1 ms, reproduces the stored state (6 decimals) for 0.5 s."""
    design = example("published-code/example1.toml")
    X = published.stored("xcl_dt_mpc_0.5_lowLevelUsed_1")[:, :501]
    w = published.stored("ucl_dt_mpc_0.5_lowLevelUsed_1")[:500]
    euler = np.abs(run(make_step(design, integrator="euler10"), tuple(X[:, 0]), w) - X.T).max()
    rk4 = np.abs(run(make_step(design), tuple(X[:, 0]), w) - X.T).max()
    assert euler < 2e-5                                    # rounding of the stored data
    assert rk4 > 10 * euler                                # that code's Euler error is visible
