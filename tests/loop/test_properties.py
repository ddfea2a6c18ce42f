"""Monitors of Properties 1-4: known answers on constructed runs, and a real closed loop."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from mrverify.control.cbf_qp import CbfQp
from mrverify.loop.hybrid import simulate
from mrverify.loop.properties import monitor_properties
from tests.loop._doubles import EX1_TEXT, FixedPlanner, example, variant

EX1 = example("example1.toml")
EX2 = example("example2.toml")
QP1 = CbfQp.from_design(EX1)


@pytest.fixture(scope="module")
def hold_run():
    return simulate(EX1, FixedPlanner(0.5, 0.0), QP1, duration=1.0)


def test_quiet_run_passes_everything_with_known_margins(hold_run):
    res = monitor_properties(hold_run, EX1)
    assert all(r.passed for r in res.values())
    assert res["property_4"].worst_margin == 1.0 and "max |e^+| = 0" in res["property_4"].where
    assert res["property_2"].worst_margin == 1.0            # x0 is an equilibrium: e stays 0
    assert res["property_1"].worst_margin == np.inf and res["property_1"].where == "nothing to check"
    assert res["property_3"].worst_margin == pytest.approx(20.0)   # v = 0, V = [-20, 20]
    assert res["property_3"].where == "v in V row 0"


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
    assert (r.t, r.index) == (0.0, 0) and r.where.startswith("x^+ in X_d")
    traj = simulate(EX1, FixedPlanner(0.5, 25.0), None, duration=0.5)
    r = monitor_properties(traj, EX1)["property_3"]
    assert not r.passed and r.worst_margin == pytest.approx(-5.0) and r.where == "v in V row 0"


def test_property_1_input_outside_U_is_found(hold_run):
    design = variant(EX1_TEXT, ('U = "unbounded"', 'U = { lower = [-1.0], upper = [1.0] }'))
    u = np.zeros_like(hold_run.u)
    u[123] = 1.5
    r = monitor_properties(dataclasses.replace(hold_run, u=u), design)["property_1"]
    assert not r.passed and r.worst_margin == pytest.approx(-0.5)
    assert r.index == 123 and r.t == pytest.approx(0.123) and r.where == "u in U row 0"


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


def _tube_mpc(design):
    try:
        from mrverify.control.tube_mpc import TubeMpc
        return TubeMpc.from_design(design)
    except ImportError as exc:          # the planner or the sets it needs are not there yet
        pytest.skip(f"TubeMpc not available ({exc})")


def test_property_2_along_the_proposed_strategy_on_example1():
    planner = _tube_mpc(EX1)
    traj = simulate(EX1, planner, QP1)
    res = monitor_properties(traj, EX1)
    assert traj.plan_ok.all() and not traj.events
    assert res["property_2"].passed and res["property_2"].worst_margin > 0.9
    assert res["property_4"].passed
