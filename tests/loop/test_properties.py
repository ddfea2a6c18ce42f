"""Monitors of Properties 1-4: known answers on constructed runs, and a real closed loop."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from mrverify.control.low_level.cbf_qp import CbfQp
from mrverify.control.planner.tube_mpc import TubeMpc
from mrverify.design.schema import HalfSpaces
from mrverify.loop.barriers import constraint_labels
from mrverify.loop.hybrid import simulate
from mrverify.loop.properties import all_passed, monitor_properties
from tests.loop._doubles import EX1_TEXT, EX2_TEXT, FixedPlanner, example, variant

EX1 = example("example1.toml")
EX2 = example("example2.toml")
QP1 = CbfQp.from_design(EX1)


@pytest.fixture(scope="module")
def hold_run():
    return simulate(EX1, FixedPlanner(0.5, 0.0), QP1, duration=1.0)


def test_quiet_run_passes_everything_with_known_margins(hold_run):
    res = monitor_properties(hold_run, EX1)
    assert all(r.passed for r in res.values())
    assert res["property_4"].worst_margin == 1.0 and res["property_4"].where == "h_e(e^+) >= 0 at reset"
    assert res["property_2"].worst_margin == 1.0            # x0 is an equilibrium: e stays 0
    assert res["property_1"].worst_margin == np.inf and res["property_1"].where == "nothing to check"
    # samples, the left limit before the reset at 0.5 s, the end; and u at every sample
    assert res["property_1"].checked == 1000 + 1 + 1 + 1000
    assert res["property_3"].worst_margin == pytest.approx(20.0)   # v = 0, V = [-20, 20]
    assert res["property_3"].where == "w <= 20 (v in V at reset)"
    assert res["X_d_every_sample"].worst_margin == np.inf and not res["X_d_every_sample"].decides
    assert all(r.first_t is None for r in res.values())
    assert all_passed(res)


def test_property_4_sees_a_nonzero_reset_error():
    offset = np.array([0.0, 0.0, 0.0, 0.005])                # half the omega semi-axis 0.01
    traj = simulate(EX1, FixedPlanner(0.5, 0.0, offset=offset), QP1, duration=1.0)
    r = monitor_properties(traj, EX1)["property_4"]
    assert r.passed and r.worst_margin == pytest.approx(1 - 0.5**2)
    bad = simulate(EX1, FixedPlanner(0.5, 0.0, offset=3 * offset), None, duration=1.0)
    r = monitor_properties(bad, EX1)["property_4"]
    assert not r.passed and r.worst_margin == pytest.approx(1 - 1.5**2) and r.index == 0


def test_property_3_reset_outside_X_d_and_v_outside_V():
    x0 = np.array([0.0, 0.0, 0.9, 0.0])
    traj = simulate(EX2, FixedPlanner(0.1, 0.0), None, duration=0.1, x0=x0)
    r = monitor_properties(traj, EX2)["property_3"]
    assert not r.passed and r.worst_margin == pytest.approx(0.78 - 0.9)
    assert (r.t, r.index) == (0.0, 0) and r.where == "theta <= 0.78 (x^+ in X_d at reset)"
    assert (r.first_t, r.first_index, r.first_where) == (0.0, 0, r.where)
    traj = simulate(EX1, FixedPlanner(0.5, 25.0), None, duration=0.5)
    r = monitor_properties(traj, EX1)["property_3"]
    assert not r.passed and r.worst_margin == pytest.approx(-5.0)
    assert r.where == "w <= 20 (v in V at reset)"


def test_property_1_input_outside_U_is_found(hold_run):
    design = variant(EX1_TEXT, ('U = "unbounded"', 'U = { lower = [-1.0], upper = [1.0] }'))
    u = np.zeros_like(hold_run.u)
    u[123] = 1.5
    r = monitor_properties(dataclasses.replace(hold_run, u=u), design)["property_1"]
    assert not r.passed and r.worst_margin == pytest.approx(-0.5)
    assert r.index == 123 and r.t == pytest.approx(0.123) and r.where == "w <= 1 (u in U)"


def test_property_2_and_tolerance(hold_run):
    h_e = hold_run.h_e.copy()
    h_e[42] = -1e-7
    traj = dataclasses.replace(hold_run, h_e=h_e)
    assert monitor_properties(traj, EX1, tol=1e-6)["property_2"].passed
    r = monitor_properties(traj, EX1, tol=1e-8)["property_2"]
    assert not r.passed and r.index == 42 and r.worst_margin == -1e-7


def test_property_2_fails_without_the_low_level_and_holds_with_it():
    """A planner that ignores the tracking error: v = 2 held 0.5 s lets e leave S_e open loop."""
    off = simulate(EX1, FixedPlanner(0.5, 2.0), None, duration=1.0)
    on = simulate(EX1, FixedPlanner(0.5, 2.0), QP1, duration=1.0)
    r_off = monitor_properties(off, EX1)["property_2"]
    r_on = monitor_properties(on, EX1)["property_2"]
    assert not r_off.passed
    assert r_on.passed and r_on.worst_margin > 0


def test_property_2_along_the_proposed_strategy_on_example1():
    planner = TubeMpc.from_design(EX1)
    traj = simulate(EX1, planner, QP1)
    res = monitor_properties(traj, EX1)
    assert traj.plan_ok.all() and not traj.events
    assert res["property_2"].passed and res["property_2"].worst_margin > 0.9
    assert res["property_4"].passed


# -- non-finite values are violations, never passes ------------------------------------------
@pytest.fixture(scope="module")
def ex2_run():
    return simulate(EX2, FixedPlanner(0.1, 0.0), CbfQp.from_design(EX2), duration=0.5)


def _nan_theta(a: np.ndarray, rows=slice(None)) -> np.ndarray:
    a = np.array(a, dtype=float)
    a[rows, 2] = np.nan
    return a


@pytest.mark.parametrize("field, value, failing, where", [
    ("x_plus", lambda tr: _nan_theta(tr.x_plus), ["property_3", "property_4"], "theta <= 0.78 (x^+ in X_d at reset)"),
    ("x", lambda tr: _nan_theta(tr.x), ["property_1", "X_d_every_sample"], None),
    ("x_minus", lambda tr: _nan_theta(tr.x_minus, slice(2, 3)),
     ["property_1", "property_2", "X_d_every_sample"], None),
    ("x_end", lambda tr: _nan_theta(tr.x_end[None, :])[0],
     ["property_1", "property_2", "X_d_every_sample"], None),
    ("h_e", lambda tr: np.full_like(tr.h_e, np.nan), ["property_2"], "h_e(x - x_bar) >= 0"),
    ("u", lambda tr: np.full_like(tr.u, np.nan), ["property_1"], "finite (u in U)"),
    ("v_plan", lambda tr: np.full_like(tr.v_plan, np.nan), ["property_3"],
     "w <= 20 (v in V at reset)"),
    ("xbar_plus", lambda tr: _nan_theta(tr.xbar_plus), ["property_4"], "h_e(e^+) >= 0 at reset"),
])
def test_nan_in_a_trajectory_fails_the_monitors(ex2_run, field, value, failing, where):
    assert all_passed(monitor_properties(ex2_run, EX2))
    traj = dataclasses.replace(ex2_run, **{field: value(ex2_run)})
    res = monitor_properties(traj, EX2)
    assert sorted(k for k, r in res.items() if not r.passed) == sorted(failing)
    for name in failing:
        assert res[name].worst_margin == -np.inf and res[name].first_t is not None
    if where is not None:
        assert res[failing[0]].where == where
    assert not all_passed(res) or failing == ["X_d_every_sample"]


def test_x_d_every_sample_reports_the_first_crossing(ex2_run):
    """theta ramps through 0.78 at sample 281; resets (every 100 samples) never see it."""
    x = np.array(ex2_run.x)
    x[:, 2] = np.where(np.arange(len(x)) >= 281, 0.79, 0.0)
    x[300:, 2] = 0.0        # back inside before the reset at 0.3 s
    x[290, 2] = -0.8        # the worst point is on the other side
    res = monitor_properties(dataclasses.replace(ex2_run, x=x), EX2)
    r = res["X_d_every_sample"]
    assert not r.passed and not r.decides and all_passed(res)
    assert (r.first_t, r.first_index, r.first_where) == (pytest.approx(0.281), 281,
                                                         "theta <= 0.78 (x in X_d)")
    assert r.first_margin == pytest.approx(-0.01)
    assert (r.index, r.where, r.worst_margin) == (290, "theta >= -0.78 (x in X_d)",
                                                  pytest.approx(-0.02))
    assert r.summary() == ("X_d at every sample (not one of the paper's properties): crossed, "
                           "first at t = 0.281 s: theta <= 0.78 (x in X_d) (margin -0.01); worst "
                           "margin -0.02 at t = 0.290 s: theta >= -0.78 (x in X_d)")


def test_summary_lines(ex2_run):
    res = monitor_properties(ex2_run, EX2)
    assert res["property_1"].summary() == ("Property 1 (low-level safety): ok, no constraint to check; "
                                           "all 1005 points finite")  # 500 + 4 + 1 + 500
    assert res["property_4"].summary() == ("Property 4 (high-level tracking): ok, worst margin 1 "
                                           "at t = 0.000 s: h_e(e^+) >= 0 at reset")
    bad = dataclasses.replace(ex2_run, v_plan=np.full_like(ex2_run.v_plan, 21.0))
    line = monitor_properties(bad, EX2)["property_3"].summary()
    assert line == ("Property 3 (high-level safety): VIOLATED, first at t = 0.000 s: w <= 20 "
                    "(v in V at reset) (margin -1); worst margin -1 at t = 0.000 s: w <= 20 "
                    "(v in V at reset)")


@pytest.mark.parametrize("A, b, names, labels", [
    ([[1.0, 0.0], [-1.0, 0.0]], [0.78, 0.78], ["theta", "p"], ("theta <= 0.78", "theta >= -0.78")),
    ([[0.0, 2.0]], [50.0], ["a", "w"], ("w <= 25",)),
    ([[0.0, -4.0]], [1.0], ["a", "w"], ("w >= -0.25",)),
    ([[0.5, -1.0]], [1.0], ["p_x", "theta"], ("0.5*p_x - theta <= 1",)),
    ([[-1.0, 3.0]], [0.0], ["p_x", "theta"], ("-p_x + 3*theta <= 0",)),
    ([[0.0, 0.0]], [2.0], ["p_x", "theta"], ("0 <= 2",)),
])
def test_constraint_labels(A, b, names, labels):
    H = HalfSpaces(np.array(A), np.array(b))
    assert constraint_labels(H, names) == labels


def test_constraint_labels_need_one_name_per_column():
    with pytest.raises(ValueError, match="one entry per column"):
        constraint_labels(HalfSpaces(np.eye(2), np.ones(2)), ["x"])


def test_s_x_violations_name_h_x():
    design = variant(EX2_TEXT, ('V = { lower = [-20.0], upper = [20.0] }',
                                'V = { lower = [-20.0], upper = [20.0] }\nh_x = "0.5**2 - theta**2"'))
    x0 = np.array([0.0, 0.0, 0.6, 0.0])                      # inside X_d, outside S_x
    traj = simulate(design, FixedPlanner(0.1, 0.0), None, duration=0.2, x0=x0)
    res = monitor_properties(traj, design)
    p3 = res["property_3"]
    assert not p3.passed and p3.first_t == 0.0
    assert p3.where == "h_x(x) = 1/4 - theta**2 >= 0 (x^+ in S_x at reset)"
    assert p3.worst_margin == pytest.approx(0.25 - traj.x_plus[:, 2].max() ** 2)
    p1 = res["property_1"]
    assert not p1.passed and p1.first_where == "h_x(x) = 1/4 - theta**2 >= 0 (x in S_x)"
    assert p1.first_index == 0
    assert not res["X_d_every_sample"].passed
