"""Signed margins of Properties 1-4, per segment, and the STL cross-check with rtamt."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from mrverify.control.registry import build_controller
from mrverify.design import load_design
from mrverify.falsify.robustness import (
    PROPERTIES,
    robustness,
    rtamt_installed,
    segment_margins,
    stl_robustness,
    stl_signals,
)
from mrverify.loop.hybrid import simulate
from mrverify.loop.properties import monitor_properties

EX2 = Path(__file__).resolve().parents[2] / "examples" / "segway" / "published-code" / "example2.toml"


@pytest.fixture(scope="module")
def runs():
    design = load_design(EX2)
    out = {}
    for name in ("proposed", "linear-mpc"):
        planner, low, _ = build_controller(design, name)
        out[name] = simulate(design, planner, low, duration=1.0)
    return design, out


def test_linear_mpc_violates_property_3_on_theta_and_infeasibility_counts(runs):
    design, r = runs
    rob = robustness(r["linear-mpc"], design)
    p3 = rob.properties["property_3"]
    assert not p3.passed and p3.margin < 0 and "theta" in p3.where
    assert p3.mpc_infeasible_at == pytest.approx(0.3)
    assert rob.objective <= p3.margin
    assert rob.first_violation().name in rob.violated


def test_proposed_margins_are_the_monitors_and_pass(runs):
    design, r = runs
    rob = robustness(r["proposed"], design)
    mon = monitor_properties(r["proposed"], design)
    for p in PROPERTIES:
        assert rob.properties[p].margin == mon[p].worst_margin
    assert rob.violated == () and rob.first_violation() is None
    assert math.isfinite(rob.properties["property_2"].margin)


@pytest.mark.parametrize("which", ["proposed", "linear-mpc"])
def test_segment_margins_cover_the_signals(runs, which):
    design, r = runs
    traj = r[which]
    seg, sig = segment_margins(traj, design), stl_signals(traj, design)
    assert all(len(v) == len(traj.plan_t) for v in seg.values())
    assert seg["property_2"].min() == sig["h_e"].min()
    assert seg["property_3"].min() == sig["p3_min"].min()
    mon = monitor_properties(traj, design)
    # the monitors also look at left limits and the end: never above the samples' minimum
    assert mon["property_2"].worst_margin <= seg["property_2"].min()
    assert mon["property_3"].worst_margin == seg["property_3"].min()
    assert mon["property_4"].worst_margin == seg["property_4"].min()


@pytest.mark.skipif(not rtamt_installed(), reason="rtamt not installed (extra 'falsify')")
@pytest.mark.parametrize("which", ["proposed", "linear-mpc"])
def test_stl_robustness_from_rtamt_agrees_with_the_monitors(runs, which):
    design, r = runs
    traj = r[which]
    stl = stl_robustness(traj, design)
    seg = segment_margins(traj, design)
    for p in PROPERTIES:
        expected = np.clip(seg[p].min(), -1e300, 1e300)
        assert stl[p] == pytest.approx(expected, rel=1e-12, abs=1e-12), p
    assert (stl["property_3"] < 0) == (which == "linear-mpc")


@pytest.mark.parametrize("attacked", [(), ("property_5",)])
def test_bad_attacked(runs, attacked):
    design, r = runs
    with pytest.raises(ValueError, match="attacked"):
        robustness(r["proposed"], design, attacked=attacked)
