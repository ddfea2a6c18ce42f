"""control.registry: strategies by name, raising the package's errors (not the CLI's)."""

from __future__ import annotations

import sys

import pytest

from mrverify.control.low_level.cbf_qp import CbfQp
from mrverify.control.planner.baselines import LinearMpc
from mrverify.control.planner.tube_mpc import TubeMpc
from mrverify.control.registry import CONTROLLERS, build_controller, planner_period
from mrverify.errors import BadInput, UnsupportedDesign, UsageError


def test_names():
    assert CONTROLLERS == ("proposed", "linear-mpc", "nonlinear-mpc")


def test_proposed_and_linear_mpc(ex1):
    planner, low, label = build_controller(ex1, "proposed")
    assert isinstance(planner, TubeMpc) and isinstance(low, CbfQp)
    assert label == "proposed (2 Hz, N = 10)"
    assert planner.sets.horizon == 10 and planner.period == 0.5
    planner, low, label = build_controller(ex1, "linear-mpc", rate_hz=20, horizon=100)
    assert isinstance(planner, LinearMpc) and low is None
    assert label == "linear MPC (20 Hz, N = 100)" and planner.period == 0.05


@pytest.mark.parametrize("kwargs,exc,match", [
    ({"name": "pid"}, BadInput, "controller 'pid': expected one of proposed, linear-mpc, "
                                "nonlinear-mpc"),
    ({"name": "proposed", "rate_hz": 3}, BadInput, r"planner rate 3 Hz: expected a rate whose "
                                                   r"period is a whole multiple of the low-level "
                                                   r"period 0.001 s"),
    ({"name": "linear-mpc", "rate_hz": "fast"}, BadInput, "rate_hz must be a number"),
])
def test_bad_requests_raise_package_errors(ex1, kwargs, exc, match):
    with pytest.raises(exc, match=match) as info:
        build_controller(ex1, **kwargs)
    assert not isinstance(info.value, UsageError)   # the library's error, not the CLI's


def test_nonlinear_mpc_without_casadi_is_unsupported(ex1, monkeypatch):
    monkeypatch.setitem(sys.modules, "casadi", None)
    with pytest.raises(UnsupportedDesign, match=r"key 'controller': nonlinear-mpc needs casadi"):
        build_controller(ex1, "nonlinear-mpc")


def test_planner_period(ex1):
    assert planner_period(ex1, None) == 0.5 and planner_period(ex1, 100) == 0.01
