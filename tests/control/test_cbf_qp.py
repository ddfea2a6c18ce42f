"""CLF-CBF QP: closed form against cvxpy (Clarabel), infeasibility, fallback, d > 1."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import cvxpy as cp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mrverify.control.low_level.cbf_closed_form import interval, least_violation, solve_1d
from mrverify.control.low_level.cbf_qp import CbfQp, QpData
from mrverify.design import load_design, load_design_bytes

REPO = Path(__file__).resolve().parents[2]
SEGWAY = REPO / "examples" / "segway"
DESIGNS = {p: load_design(SEGWAY / p) for p in
           ("example1.toml", "example2.toml", "published-code/example1.toml",
            "published-code/example2.toml")}
QPS = {p: CbfQp.from_design(d) for p, d in DESIGNS.items()}
EX1_TEXT = (SEGWAY / "example1.toml").read_text()


def variant(text: str = EX1_TEXT, **subs: str):
    """Example 1 with some lines replaced (old line -> new line)."""
    for old, new in subs.values():
        assert old in text, old
        text = text.replace(old, new)
    return load_design_bytes(text.encode(), "<test variant>")


TIGHT_U = ('U = "unbounded"', 'U = { lower = [-0.01], upper = [0.01] }')
WITH_HX = ('V = { lower = [-20.0], upper = [20.0] }',
           'V = { lower = [-20.0], upper = [20.0] }\nh_x = "0.78**2 - theta**2 - 0.01*omega**2"')

TWO_INPUTS = """
name = "planar-two-input"
[system]
states = ["x1", "x2"]
inputs = ["w1", "w2"]
f = ["sin(x2)", "-x1 - 0.5*x2**3"]
g = [["1", "0.5*cos(x1)"], ["0.2*x1", "1"]]
[planning_model]
linearize_at = { x = [0.0, 0.0], u = [0.0, 0.0] }
[timing]
planner_period = 0.1
low_level_period = 0.001
[sets]
X_c = "unbounded"
X_d = "unbounded"
U = { lower = [-3.0, -2.0], upper = [3.0, 2.0] }
V = { lower = [-5.0, -5.0], upper = [5.0, 5.0] }
h_x = "4 - x1**2 - x2**2"
[sets.S_e]
ellipsoid = { semi_axes = [0.1, 0.2] }
[sets.S_e_outer]
kind = "box"
[planner]
horizon = 5
Q = [1.0, 1.0]
R = [1.0, 1.0]
Q_F = [1.0, 1.0]
goal = [0.0, 0.0]
[planner.K]
gain = [[0.0, 0.0], [0.0, 0.0]]
convention = "plus"
[low_level]
c1 = 0.5
c2 = 5.0
Q_v = [10.0, 20.0]
alpha_x = 2.0
alpha_e = 3.0
[simulation]
initial_state = [0.5, -0.5]
duration = 1.0
[verification]
domain = { lower = [-2.0, -2.0], upper = [2.0, 2.0] }
"""


def reference(data: QpData) -> tuple[np.ndarray, float, str]:
    """The QP as written in the paper, solved by cvxpy/Clarabel: (u, cost, status)."""
    d = data.a_V.size
    u, gamma = cp.Variable(d), cp.Variable()
    cons = [data.a_V @ u - gamma <= data.b_V]
    if data.A_hard.size:
        cons.append(data.A_hard @ u <= data.b_hard)
    if data.A_U.size:
        cons.append(data.A_U @ u <= data.b_U)
    prob = cp.Problem(cp.Minimize(cp.sum_squares(u) + data.c1 * cp.square(gamma)), cons)
    prob.solve(solver=cp.CLARABEL)
    return (u.value if u.value is not None else np.full(d, np.nan)), prob.value, prob.status


def random_point(design, data, scale):
    """(x, x_bar, v) in the domain box, error at ``scale`` times the S_e boundary."""
    lo, hi = design.domain_lower, design.domain_upper
    x = lo + (hi - lo) * np.asarray(data[0])
    direction = np.asarray(data[1]) - 0.5
    direction /= max(np.linalg.norm(direction), 1e-9)
    Q_e = design.S_e.Q_e
    e = scale * direction / np.sqrt(direction @ Q_e @ direction)
    vlo, vhi = -design.V.b[1::2], design.V.b[0::2]
    v = vlo + (vhi - vlo) * np.asarray(data[2])
    return x, x - e, v


HX_DESIGN = variant(u=('U = "unbounded"', 'U = { lower = [-2.0], upper = [3.0] }'), hx=WITH_HX)
HX_QP = CbfQp.from_design(HX_DESIGN)
unit = st.floats(0.0, 1.0)
point = st.tuples(st.lists(unit, min_size=4, max_size=4), st.lists(unit, min_size=4, max_size=4),
                  st.lists(unit, min_size=1, max_size=1))


@pytest.mark.parametrize("name", list(DESIGNS))
@settings(max_examples=50, deadline=None, derandomize=True)
@given(data=point, scale=st.floats(0.0, 1.3))
def test_closed_form_matches_cvxpy(name, data, scale):
    design, qp = DESIGNS[name], QPS[name]
    x, xbar, v = random_point(design, data, scale)
    res = qp.solve(x, xbar, v)
    qd = qp.data(x, xbar, v)
    u_ref, cost_ref, status = reference(qd)
    assert status == "optimal" and res.ok and res.status == "optimal"
    scale_u = 1.0 + abs(u_ref[0])
    assert abs(res.u[0] - u_ref[0]) <= 1e-5 * scale_u
    cost = qd.cost(res.u, res.gamma)
    assert abs(cost - cost_ref) <= 1e-6 * (1.0 + abs(cost_ref))
    # the returned (u, gamma) is feasible and gamma is the smallest slack
    assert qd.a_V @ res.u - res.gamma <= qd.b_V + 1e-9 * (1 + abs(qd.b_V))
    assert np.all(qd.A_hard @ res.u <= qd.b_hard + 1e-9 * (1 + np.abs(qd.b_hard)))
    assert res.gamma == pytest.approx(max(0.0, float(qd.a_V @ res.u) - qd.b_V), abs=1e-12)


@settings(max_examples=50, deadline=None, derandomize=True)
@given(data=point, scale=st.floats(0.0, 1.3))
def test_closed_form_with_h_x_and_input_bounds_matches_cvxpy(data, scale):
    design, qp = HX_DESIGN, HX_QP
    x, xbar, v = random_point(design, data, scale)
    qd = qp.data(x, xbar, v)
    res = qp.solve(x, xbar, v)
    u_ref, cost_ref, status = reference(qd)
    if status != "optimal":
        assert not res.ok and res.status == "infeasible" and status == "infeasible"
        return
    assert res.ok
    assert abs(res.u[0] - u_ref[0]) <= 1e-5 * (1.0 + abs(u_ref[0]))
    assert abs(qd.cost(res.u, res.gamma) - cost_ref) <= 1e-6 * (1.0 + abs(cost_ref))


def test_infeasible_case_by_hand():
    """theta = 0.5, omega error -0.0099 (S_e semi-axis 0.01), x_bar at theta = 0.5 too.

    The nonlinear omega_dot is 4.173 and the planning model's 4.395, so the error
    runs outward unless g4 u >= 0.22, i.e. u <= -0.113; U = [-0.01, 0.01] forbids it.
    """
    x = np.array([0.0, 0.0, 0.5, -0.0099])
    xbar = np.array([0.0, 0.0, 0.5, 0.0])
    v = np.array([0.0])
    free_qp = CbfQp.from_design(variant())
    qd = free_qp.data(x, xbar, v)
    assert qd.A_hard[0, 0] > 0 and qd.b_hard[0] / qd.A_hard[0, 0] == pytest.approx(-0.11274, abs=1e-4)
    free = free_qp.solve(x, xbar, v)
    assert free.ok and free.u[0] <= -0.11274 + 1e-4
    qp = CbfQp.from_design(variant(u=TIGHT_U))
    res = qp.solve(x, xbar, v)
    assert (res.ok, res.status) == (False, "infeasible")
    # least violation: the only hard row wants u as negative as possible -> U's lower end
    assert res.u[0] == pytest.approx(-0.01)
    assert reference(qp.data(x, xbar, v))[2] == "infeasible"


def test_fallback_is_least_violation_against_an_lp():
    rng = np.random.default_rng(3)
    for _ in range(200):
        rows = [(float(a), float(b)) for a, b in rng.normal(size=(3, 2)) * [1.0, 2.0]]
        rows.append((0.0, float(rng.normal())))
        lo, hi = sorted(rng.uniform(-3, 3, size=2))
        t, u_arg = least_violation(rows, lo, hi)
        u, tv = cp.Variable(), cp.Variable()
        A, b = np.array(rows).T
        prob = cp.Problem(cp.Minimize(tv), [A * u - b <= tv, u >= lo, u <= hi])
        prob.solve(solver=cp.CLARABEL)
        assert t == pytest.approx(prob.value, abs=1e-7)
        assert lo <= u_arg <= hi and max(A * u_arg - b) == pytest.approx(t, abs=1e-9)


@pytest.mark.parametrize(("rows", "lo", "hi", "expected"), [
    ([(1.0, 2.0), (-1.0, 1.0)], -np.inf, np.inf, (-1.0, 2.0, True)),
    ([(2.0, 2.0)], -5.0, 0.5, (-5.0, 0.5, True)),
    ([(1.0, -1.0), (-1.0, -1.0)], -np.inf, np.inf, (1.0, -1.0, False)),
    ([(0.0, -1e-300)], -1.0, 1.0, (-1.0, 1.0, False)),
    ([(0.0, 0.0)], -1.0, 1.0, (-1.0, 1.0, True)),
])
def test_interval_known_answers(rows, lo, hi, expected):
    assert interval(rows, lo, hi) == expected


@pytest.mark.parametrize(("a_V", "b_V", "c1", "lo", "hi", "u"), [
    (2.0, 1.0, 1.0, -1.0, 1.0, 0.0),              # CLF met at u = 0: no effort
    (1.0, -2.0, 1.0, -9.0, 9.0, -1.0),            # min u^2 + (u + 2)^2
    (1.0, -2.0, 1.0, -0.5, 9.0, -0.5),            # clipped to the interval
    (0.0, -2.0, 1.0, -9.0, 9.0, 0.0),             # u cannot help the CLF
    (-3.0, -1.0, 0.01, 1.0, 2.0, 1.0),            # forced away from 0 by a CBF
])
def test_solve_1d_known_answers(a_V, b_V, c1, lo, hi, u):
    got, gamma = solve_1d(a_V, b_V, c1, lo, hi)
    assert got == pytest.approx(u)
    assert gamma == pytest.approx(max(0.0, a_V * u - b_V))


TWO = load_design_bytes(TWO_INPUTS.encode(), "<two inputs>")
QP2 = CbfQp.from_design(TWO)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(x=st.tuples(st.floats(-1.8, 1.8), st.floats(-1.8, 1.8)),
       e=st.tuples(st.floats(-0.12, 0.12), st.floats(-0.25, 0.25)),
       v=st.tuples(st.floats(-5, 5), st.floats(-5, 5)))
def test_osqp_matches_cvxpy_for_two_inputs(x, e, v):
    x, e, v = np.array(x), np.array(e), np.array(v)
    res = QP2.solve(x, x - e, v)
    qd = QP2.data(x, x - e, v)
    u_ref, cost_ref, status = reference(qd)
    if status != "optimal":
        assert status == "infeasible" and (res.ok, res.status) == (False, "infeasible")
        assert np.all(qd.A_U @ res.u <= qd.b_U + 1e-7)  # the fallback keeps u in U
        return
    assert res.ok and res.status == "optimal"
    assert np.allclose(res.u, u_ref, atol=1e-5 * (1 + np.abs(u_ref).max()))
    assert qd.cost(res.u, res.gamma) == pytest.approx(cost_ref, rel=1e-6, abs=1e-8)


def test_osqp_infeasible_reported():
    # outside S_x with v pushing outward: h_x_dot >= -alpha_x h_x needs
    # 5.56 u1 + 3.17 u2 <= -31.5, but U = [-3, 3] x [-2, 2] reaches only -23.0
    x = np.array([1.99, 1.99])
    res = QP2.solve(x, x, np.array([5.0, 5.0]))
    qd = QP2.data(x, x, np.array([5.0, 5.0]))
    assert reference(qd)[2] == "infeasible"
    assert (res.ok, res.status) == (False, "infeasible")
    assert np.all(qd.A_U @ res.u <= qd.b_U + 1e-7)


@pytest.mark.parametrize(("make", "exc", "match"), [
    (lambda: CbfQp.from_design(TWO, solver="closed_form"), ValueError, "needs one input"),
    (lambda: CbfQp.from_design(DESIGNS["example1.toml"], solver="qpoases"), ValueError,
     "'auto', 'closed_form' or 'osqp'"),
    (lambda: CbfQp.from_design(variant(u=('U = "unbounded"', 'U = { A = [[1.0], [-1.0]], b = [-1.0, -1.0] }'))),
     ValueError, "U is empty"),
    (lambda: QPS["example1.toml"].solve(np.zeros(3), np.zeros(4), np.zeros(1)), ValueError,
     r"x must have shape \(4,\)"),
    (lambda: QPS["example1.toml"].solve(np.zeros(4), np.zeros(4), np.zeros(2)), ValueError,
     r"v must have shape \(1,\)"),
])
def test_bad_inputs(make, exc, match):
    with pytest.raises(exc, match=match):
        make()


def test_osqp_path_agrees_with_closed_form_on_segway():
    d = DESIGNS["example1.toml"]
    closed, osqp = QPS["example1.toml"], CbfQp.from_design(d, solver="osqp")
    rng = np.random.default_rng(0)
    for _ in range(30):
        x = rng.uniform(d.domain_lower, d.domain_upper)
        xbar = x - rng.normal(size=4) * [0.1, 0.05, 0.02, 0.005]
        v = rng.uniform(-20, 20, size=1)
        a, b = closed.solve(x, xbar, v), osqp.solve(x, xbar, v)
        assert a.ok and b.ok
        assert b.u[0] == pytest.approx(a.u[0], rel=1e-5, abs=1e-6)


def test_nonfinite_data_reported():
    res = QPS["example1.toml"].solve(np.array([0.0, np.nan, 0.0, 0.0]), np.zeros(4), np.zeros(1))
    assert (res.ok, res.status) == (False, "nonfinite")


def test_qp_data_is_immutable():
    qd = QPS["example1.toml"].data(np.zeros(4), np.zeros(4), np.zeros(1))
    with pytest.raises(dataclasses.FrozenInstanceError):
        qd.b_V = 1.0  # type: ignore[misc]


DI = load_design(REPO / "examples" / "assumption2" / "di-positive-bounded.toml")


@pytest.mark.parametrize(("name", "solver", "tol"), [("di", "closed_form", 1e-9), ("di", "osqp", 1e-4),
                                                     ("two", "osqp", 1e-4)])
def test_sampled_data_margin_tightens_every_cbf_row(name, solver, tol):
    """With margin nu, L_f h + L_g h u + alpha h >= nu on every CBF row the solution meets."""
    design, nu = (DI, 0.2) if name == "di" else (TWO, 0.3)
    plain = CbfQp.from_design(design, solver=solver)
    tight = CbfQp.from_design(design, solver=solver, margin=nu)
    assert (plain.margin, tight.margin) == (0.0, nu)
    rng = np.random.default_rng(1)
    n = design.n
    feasible = binding = 0
    for _ in range(200):
        x = rng.uniform(design.domain_lower, design.domain_upper) * 0.9
        direction = rng.normal(size=n)
        e = direction / np.sqrt(direction @ np.array([[4.0, 1.0], [1.0, 2.0]]) @ direction) * rng.uniform(0.85, 1.0) \
            if name == "di" else rng.uniform(-1, 1, size=n) * [0.1, 0.2]
        v = rng.uniform(-1.0, 1.0, size=design.d)
        p, t = plain.data(x, x - e, v), tight.data(x, x - e, v)
        assert np.array_equal(t.A_hard, p.A_hard)
        assert np.allclose(t.b_hard, p.b_hard - nu, rtol=0, atol=1e-12)   # the one offset
        res = tight.solve(x, x - e, v)
        if not res.ok:
            continue
        feasible += 1
        assert np.all(p.b_hard - p.A_hard @ res.u >= nu - tol)           # the tightened rows hold
        u0 = plain.solve(x, x - e, v).u
        binding += bool(np.any(p.b_hard - p.A_hard @ u0 < nu - tol))      # ... and matter here
    assert feasible >= 100 and binding >= 10, (feasible, binding)


def test_auto_margin_needs_the_number_passed_in():
    from mrverify.errors import UnsupportedDesign

    text = (REPO / "examples" / "assumption2" / "di-positive-bounded.toml").read_text()
    auto = load_design_bytes(text.replace("c1 = 0.01", 'c1 = 0.01\nsampled_data_margin = "auto"').encode(), "a.toml")
    with pytest.raises(UnsupportedDesign, match="sampled_data_margin"):
        CbfQp.from_design(auto)
    assert CbfQp.from_design(auto, margin=0.125).margin == 0.125
