"""Issue 3's acceptance items on the example designs: the paper's Section V reproduced.

Each test runs the real pipeline (sets -> tube MPC -> CLF-CBF QP -> hybrid loop).
Where the paper's stated parameters do not show what the paper reports, the
test pins down what they do show (and the README says so).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mrverify.design import load_design
from mrverify.loop.properties import monitor_properties
from mrverify.studies import RunSpec, compare, metrics
from tests.data import published

ROOT = Path(__file__).resolve().parents[2]
SEGWAY = ROOT / "examples" / "segway"


def _runs(path: Path, *specs: RunSpec, **kw):
    design = load_design(path)
    return design, list(compare(design, specs, **kw).values())


@pytest.fixture(scope="module")
def pub1():
    return _runs(SEGWAY / "published-code" / "example1.toml", RunSpec("proposed"),
                 RunSpec("linear-mpc"))


@pytest.fixture(scope="module")
def paper1():
    return _runs(SEGWAY / "example1.toml", RunSpec("proposed"), RunSpec("linear-mpc"))


@pytest.fixture(scope="module")
def pub2():
    return _runs(SEGWAY / "published-code" / "example2.toml", RunSpec("proposed"),
                 RunSpec("linear-mpc"))


@pytest.fixture(scope="module")
def paper2():
    return _runs(SEGWAY / "example2.toml", RunSpec("proposed"))


def test_example1_proposed_reaches_goal_without_overshoot_linear_mpc_overshoots(pub1):
    design, (proposed, linear) = pub1
    mp, ml = metrics(proposed, design), metrics(linear, design)
    assert mp.overshoot < 1e-3            # published run: max p_x = 0.0
    assert mp.settling_time < 3.0 and mp.final_error < 1e-4
    assert ml.overshoot > 0.05            # published run: max p_x = 0.0819
    assert ml.overshoot == pytest.approx(0.0819, abs=0.005)


def test_example1_paper_parameters_do_not_reach_goal_in_10_s(paper1):
    """With the paper's Q = diag(0, 1e-3, 1e-3, 1e-2), R = 1 the planner is slow:
    no overshoot, but p_x is still about 3 cm from the goal after 10 s (README)."""
    design, (proposed, linear) = paper1
    mp = metrics(proposed, design)
    ml = metrics(linear, design)
    assert mp.overshoot == 0.0 and ml.overshoot == 0.0
    assert mp.final_error == pytest.approx(0.0301, abs=5e-4)      # README: 3 cm from the goal
    assert ml.final_error == pytest.approx(0.0301, abs=5e-4)      # as is 2 Hz linear MPC
    assert mp.settling_time == np.inf


def test_example1_inputs_piecewise_constant_and_1khz(pub1):
    design, (proposed, _) = pub1
    steps = design.steps_per_period
    v = proposed.v[:, 0].reshape(-1, steps)
    assert np.all(v == v[:, :1])                      # v constant over each 0.5 s
    assert np.count_nonzero(np.diff(v[:, 0])) >= len(v) - 2  # and changes between periods
    u = proposed.u[:, 0].reshape(-1, steps)
    changes = np.mean(np.diff(u, axis=1) != 0, axis=1)
    # while the QP is active (first second) u changes at every 1 ms sample; later it may sit
    # at its optimum u = 0 when the CLF row holds without effort
    assert changes[:2].min() == 1.0 and np.mean(changes) > 0.9
    assert len(proposed.qp_status) == u.size          # one QP per 1 ms sample
    assert np.array_equal(proposed.w, proposed.u + proposed.v)


def test_example2_proposed_keeps_theta_linear_mpc_violates_and_reports(pub2):
    design, (proposed, linear) = pub2
    i = design.states.index("theta")
    assert np.max(np.abs(proposed.x[:, i])) <= 0.78
    m = metrics(linear, design, bounds={"theta": 0.78})
    assert m.first_exceed["theta"] == pytest.approx(0.28, abs=0.01)   # published run: ~0.28 s
    failures = linear.events_of("planner_failure")
    assert failures and failures[0].t == pytest.approx(0.3)
    assert "Infeasible" in failures[0].message
    (outside,) = linear.events_of("reset_outside_X_d")
    assert outside.t == pytest.approx(0.3) and outside.message.endswith(": theta <= 0.78")


def test_example2_monitors_report_the_first_crossing_of_linear_mpc(pub2):
    """Issue 6: the monitors see |theta| = 0.78 crossed at 0.281 s, between the resets at 0.2
    and 0.3 s; at the reset at 0.3 s Property 3 fails on the same constraint."""
    design, (proposed, linear) = pub2
    res = monitor_properties(linear, design)
    flow = res["X_d_every_sample"]
    assert not flow.passed and flow.first_where == "theta <= 0.78 (x in X_d)"
    assert flow.first_t == pytest.approx(0.281, abs=1e-3)
    i = flow.first_index
    assert abs(linear.x[i, 2]) > 0.78 and np.all(np.abs(linear.x[:i, 2]) <= 0.78)
    p3 = res["property_3"]
    assert not p3.passed and p3.first_t == pytest.approx(0.3) and p3.first_index == 3
    assert p3.first_where == "theta <= 0.78 (x^+ in X_d at reset)"
    assert p3.worst_margin == pytest.approx(0.78 - linear.x_plus[3, 2], abs=1e-12)
    assert p3.summary().startswith("Property 3 (high-level safety): VIOLATED, first at "
                                   "t = 0.300 s: theta <= 0.78 (x^+ in X_d at reset)")
    # the proposed strategy stays inside at every sample: closest approach 0.777 at 0.449 s
    ok = monitor_properties(proposed, design)["X_d_every_sample"]
    assert ok.passed and ok.first_t is None
    assert ok.worst_margin == pytest.approx(0.78 - 0.7766, abs=1e-4)
    assert ok.t == pytest.approx(0.449, abs=1e-3)


def test_example2_paper_parameters_stay_far_from_the_bound(paper2):
    """The paper's weights make the 10 Hz planner so gentle that theta stays far below 0.78."""
    design, (proposed,) = paper2
    assert np.max(np.abs(proposed.x[:, design.states.index("theta")])) < 0.08   # README


# worst margins of Property 3 along the proposed strategy (x^+ in X_d and v in V at resets)
PROPERTY_3 = {"pub1": (3.199, "v_x <= 5 (x^+ in X_d at reset)"),
              "paper1": (18.075, "w <= 20 (v in V at reset)"),
              "pub2": (0.0, "w >= -25 (v in V at reset)"),       # v on the bound at t = 0
              "paper2": (0.7014, "theta <= 0.78 (x^+ in X_d at reset)")}


@pytest.mark.parametrize("which", ["pub1", "paper1", "pub2", "paper2"])
def test_properties_1_to_4_and_every_solve_accounted_for(which, request):
    design, runs = request.getfixturevalue(which)
    proposed = runs[0]
    props = monitor_properties(proposed, design, tol=1e-6)
    # Property 1: X_c = R^n, U = R^d and no h_x in these designs: every point is finite, and
    # that is all there is to check
    p1 = props["property_1"]
    assert p1.passed and p1.worst_margin == np.inf and p1.where == "nothing to check"
    assert p1.checked == 2 * len(proposed.t) + len(proposed.plan_t)
    p3 = props["property_3"]
    margin, where = PROPERTY_3[which]
    assert p3.passed and p3.where == where and p3.first_t is None
    assert p3.worst_margin == pytest.approx(margin, abs=1e-3)
    assert p3.checked == 2 * len(proposed.plan_t)
    assert props["property_2"].passed, props["property_2"]
    assert props["property_4"].passed
    n_samples = int(round(design.duration / design.low_level_period))
    assert len(proposed.t) == len(proposed.qp_status) == len(proposed.qp_solve_time) == n_samples
    assert len(proposed.plan_t) == len(proposed.plan_status) == n_samples // design.steps_per_period
    assert proposed.qp_ok.all() and proposed.plan_ok.all() and not proposed.events


def test_published_example1_matches_stored_closed_loop(pub1):
    """Low level off and on, against the authors' stored 10 s runs (README's figures)."""
    design, (proposed, linear) = pub1
    for traj, used, tol in ((linear, 0, 3e-3), (proposed, 1, 1e-2)):
        x = published.stored(f"xcl_dt_mpc_0.5_lowLevelUsed_{used}")
        m = len(traj.t)
        err = np.abs(traj.x - x[:, :m].T).max()
        assert err < tol, (used, err)
