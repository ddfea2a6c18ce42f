"""The hybrid simulator with test-double planners: timing, resets, ZOH, events, CSV."""

from __future__ import annotations

import csv
import dataclasses
import logging

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from mrverify.control.low_level.cbf_qp import CbfQp
from mrverify.loop import trajectory as trajectory_module
from mrverify.loop.hybrid import simulate
from mrverify.loop.integrate import compile_rhs
from mrverify.loop.trajectory import csv_columns
from tests.data import published
from tests.loop._doubles import EX1_TEXT, EX2_TEXT, FixedPlanner, ProtocolOnly, example, variant

EX1 = example("example1.toml")
QP1 = CbfQp.from_design(EX1)
STATE_COLS = ["p_x", "v_x", "theta", "omega"]
INTERFACE_COLUMNS = ["t", *STATE_COLS, *(f"xbar_{s}" for s in STATE_COLS), "u", "v", "w", "h_e"]


def switching(k):
    return [2.0, -1.5, 0.5][k % 3]


@pytest.fixture(scope="module")
def run():
    planner = FixedPlanner(EX1.planner_period, switching)
    return planner, simulate(EX1, planner, QP1, duration=1.7)


def test_resets_exactly_every_planner_period(run):
    planner, traj = run
    m = EX1.steps_per_period
    assert len(traj.t) == 1700
    assert traj.plan_index.tolist() == [0, m, 2 * m, 3 * m]
    assert traj.plan_t.tolist() == [k * EX1.planner_period for k in range(4)]
    assert [t for t, _ in planner.calls] == traj.plan_t.tolist()
    assert np.allclose(np.diff(traj.t), EX1.low_level_period, rtol=0, atol=1e-12)
    assert traj.t_end == pytest.approx(1.7)


def test_error_is_zero_after_every_reset(run):
    _, traj = run
    idx = traj.plan_index
    assert np.array_equal(traj.x[idx], traj.xbar[idx])
    assert np.array_equal(traj.x_plus, traj.xbar_plus)
    assert np.all(traj.h_e[idx] == 1.0)
    # ... and not zero in between (the error does evolve on the flow)
    assert np.abs(traj.x[idx[1] - 1] - traj.xbar[idx[1] - 1]).max() > 0
    # the planner was called with the reset state, i.e. the left limit (identity reset)
    assert np.array_equal(traj.x_minus[1:], traj.x_plus[1:])
    for (_, x_called), x_plus in zip(run[0].calls, traj.x_plus, strict=True):
        assert np.array_equal(x_called, x_plus)


def test_v_constant_over_each_planner_period(run):
    _, traj = run
    m = EX1.steps_per_period
    for k, i0 in enumerate(traj.plan_index):
        block = traj.v[i0:i0 + m, 0]
        assert np.all(block == switching(k))
    assert np.array_equal(traj.w, traj.u + traj.v)


def test_u_held_constant_over_each_low_level_period(run):
    """Integrating with the logged w held over each 1 ms reproduces the logged states."""
    _, traj = run
    rhs = compile_rhs(EX1)
    x = traj.x[0].copy()
    for i in range(400):
        if i in traj.plan_index:
            x = traj.x[i].copy()
        assert np.allclose(x, traj.x[i], rtol=0, atol=1e-9)
        sol = solve_ivp(lambda t, y, w=traj.w[i, 0]: rhs(*y, w), (0, EX1.low_level_period), x,
                        method="DOP853", rtol=1e-11, atol=1e-13)
        x = sol.y[:, -1]


def test_one_low_level_call_per_sample_and_same_numbers_through_the_protocol(run):
    _, fast = run
    wrapped = ProtocolOnly(QP1)
    slow = simulate(EX1, FixedPlanner(EX1.planner_period, switching), wrapped, duration=1.7)
    assert wrapped.calls == len(slow.t)
    assert np.array_equal(fast.x, slow.x) and np.array_equal(fast.u, slow.u)
    assert slow.qp_status.tolist() == fast.qp_status.tolist()


def test_without_low_level_u_is_zero():
    traj = simulate(EX1, FixedPlanner(EX1.planner_period, 1.0), None, duration=0.6)
    assert np.all(traj.u == 0.0) and set(traj.qp_status.tolist()) == {"none"}
    assert np.all(traj.w == traj.v)


def test_reset_map_is_applied():
    design = variant(EX1_TEXT, ("[sets]", "[reset]\np = [0.5, 0.0, 0.0, 0.0]\n\n[sets]"))
    traj = simulate(design, FixedPlanner(design.planner_period, 0.0), None, duration=1.0)
    assert np.array_equal(traj.x_plus[0], design.initial_state)       # no reset at t = 0
    assert np.allclose(traj.x_plus[1], traj.x_minus[1] + [0.5, 0, 0, 0], rtol=0, atol=1e-15)
    assert np.array_equal(traj.x[500], traj.x_plus[1])


def test_planner_at_another_rate():
    traj = simulate(EX1, FixedPlanner(0.1, 0.0), QP1, duration=0.35)
    assert traj.plan_index.tolist() == [0, 100, 200, 300] and traj.planner_period == 0.1


def test_events_for_infeasible_qp_with_time_and_state(caplog):
    design = variant(EX1_TEXT, ('U = "unbounded"', 'U = { lower = [-0.01], upper = [0.01] }'))
    with caplog.at_level(logging.WARNING, logger="mrverify.loop.hybrid"):
        traj = simulate(design, FixedPlanner(0.5, 20.0), CbfQp.from_design(design), duration=0.5)
    bad = np.flatnonzero(~traj.qp_ok)
    events = traj.events_of("qp_infeasible")
    assert bad.size > 0 and len(events) == bad.size
    assert set(traj.qp_status[bad].tolist()) == {"infeasible"}
    assert [e.t for e in events] == pytest.approx(traj.t[bad].tolist())
    assert np.array_equal(events[0].state, traj.x[bad[0]])
    assert np.all(np.abs(traj.u) <= 0.01 + 1e-15)                      # fallback stays in U
    assert "QP infeasible" in caplog.text


def test_planner_failure_fallback_and_constraint_events():
    design = example("example2.toml")
    x0 = np.array([0.0, 0.0, 0.9, 0.0])                                   # |theta| > 0.78
    failing = FixedPlanner(design.planner_period, 25.0, status="infeasible", ok=False, note="no")
    traj = simulate(design, failing, None, duration=0.1, x0=x0)
    kinds = [e.kind for e in traj.events]
    assert kinds == ["reset_outside_X_d", "planner_failure", "v_outside_V"]
    # events name the constraint, not a row number
    assert traj.events[0].message == "x+ outside X_d by 0.12: theta <= 0.78"
    assert traj.events[2].message == "v = [25.0] outside V by 5: w <= 20"
    assert traj.events[0].t == 0.0 and np.array_equal(traj.events[0].state, x0)
    fallback = FixedPlanner(design.planner_period, 0.0, status="fallback:previous", ok=False)
    traj = simulate(design, fallback, None, duration=0.2)
    assert [e.kind for e in traj.events] == ["planner_fallback"] * 2
    assert traj.plan_status.tolist() == ["fallback:previous"] * 2 and not traj.plan_ok.any()


def test_nonfinite_state_stops_cleanly(caplog):
    with caplog.at_level(logging.WARNING, logger="mrverify.loop.hybrid"):
        traj = simulate(EX1, FixedPlanner(0.5, 1e300), None, duration=1.0)
    assert traj.stopped and "non-finite" in traj.stop_reason
    assert traj.events[-1].kind == "nonfinite_state"
    assert np.all(np.isfinite(traj.x)) and len(traj.t) < 1000
    assert "run stopped" in caplog.text


def test_progress_callback():
    seen = []
    simulate(EX1, FixedPlanner(0.5, 0.0), QP1, duration=1.2, progress=lambda a, b: seen.append((a, b)))
    assert seen == [(500, 1200), (1000, 1200), (1200, 1200)]


class _BadShape(FixedPlanner):
    def plan(self, x, t):
        r = super().plan(x, t)
        return dataclasses.replace(r, v=np.zeros(2))


@pytest.mark.parametrize(("kwargs", "exc", "match"), [
    (dict(planner=FixedPlanner(0.0005, 0.0)), ValueError, "whole multiple of the low-level period"),
    (dict(planner=FixedPlanner(0.0015, 0.0)), ValueError, "whole multiple"),
    (dict(planner=FixedPlanner(0.5, 0.0), duration=0.0001), ValueError, "at least one low-level period"),
    (dict(planner=FixedPlanner(0.5, 0.0), x0=np.zeros(3)), ValueError, r"shape \(4,\)"),
    (dict(planner=FixedPlanner(0.5, 0.0), x0=[np.nan, 0, 0, 0]), ValueError, "finite"),
    (dict(planner=_BadShape(0.5, 0.0)), ValueError, "planner returned v of shape"),
    (dict(planner=FixedPlanner(0.5, 0.0), integrator="rk45"), ValueError, "integrator must be"),
])
def test_bad_arguments(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        simulate(EX1, kwargs.pop("planner"), QP1, **kwargs)


def test_trajectory_is_immutable(run):
    _, traj = run
    with pytest.raises(dataclasses.FrozenInstanceError):
        traj.t = np.zeros(3)  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        traj.x[0, 0] = 1.0
    assert "Trajectory(samples=1700" in repr(traj)
    event = simulate(EX1, FixedPlanner(0.5, 25.0), None, duration=0.01).events[0]
    with pytest.raises(ValueError, match="read-only"):
        event.state[0] = 1.0


# -- CSV --------------------------------------------------------------------------------------
def test_csv_columns_exactly_as_interface(run, tmp_path):
    _, traj = run
    path = traj.to_csv(tmp_path / "traj.csv", EX1)
    with open(path, newline="") as fh:
        header = next(csv.reader(fh))
    assert header == INTERFACE_COLUMNS
    table = np.loadtxt(path, delimiter=",", skiprows=1)
    assert table.shape == (len(traj.t), len(INTERFACE_COLUMNS))
    assert np.array_equal(table[:, 1:5], traj.x) and np.array_equal(table[:, 9], traj.u[:, 0])
    assert np.array_equal(table[:, -1], traj.h_e)


def test_csv_has_h_x_when_the_design_does(tmp_path):
    design = variant(EX2_TEXT, ('V = { lower = [-20.0], upper = [20.0] }',
                                'V = { lower = [-20.0], upper = [20.0] }\nh_x = "0.78**2 - theta**2"'))
    traj = simulate(design, FixedPlanner(0.1, 0.0), CbfQp.from_design(design), duration=0.2)
    path = traj.to_csv(tmp_path / "t.csv", design)
    header = path.read_text().splitlines()[0].split(",")
    assert header == INTERFACE_COLUMNS + ["h_x"]
    assert np.allclose(np.loadtxt(path, delimiter=",", skiprows=1)[:, -1], 0.78**2 - traj.x[:, 2] ** 2)


def test_csv_columns_for_several_inputs():
    class Two:
        states, inputs, h_x = ("a", "b"), ("w1", "w2"), None
        d = 2
    assert csv_columns(Two) == ["t", "a", "b", "xbar_a", "xbar_b", "u_1", "u_2", "v_1", "v_2",
                                "w_1", "w_2", "h_e"]


def test_csv_write_is_atomic(run, tmp_path, monkeypatch):
    _, traj = run
    target = tmp_path / "traj.csv"
    target.write_text("previous contents\n")

    def failing(fh, header, table):
        fh.write(header.encode() + b"\n1,2,3\n")
        raise OSError("disk full")

    monkeypatch.setattr(trajectory_module, "_write_rows", failing)
    with pytest.raises(OSError, match="disk full"):
        traj.to_csv(target, EX1)
    assert target.read_text() == "previous contents\n"
    with pytest.raises(OSError, match="disk full"):
        traj.to_csv(tmp_path / "new.csv", EX1)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["traj.csv"]


def test_csv_refuses_another_design(run, tmp_path):
    _, traj = run
    other = variant(EX1_TEXT, ('states = ["p_x", "v_x", "theta", "omega"]',
                               'states = ["p", "v_x", "theta", "omega"]'))
    with pytest.raises(ValueError, match="has states"):
        traj.to_csv(tmp_path / "x.csv", other)
    assert not (tmp_path / "x.csv").exists()


def test_replaying_the_published_high_level_input_reproduces_the_published_run():
    """Published Example 1, low level on: their v, our CLF-CBF QP and loop, their integrator.

    Differences left: their QP is skipped (u = 0) when V <= 1e-4 or h_e >= 1 - 1e-4, and their
    1 ms planning model (int_A_B.txt) is not the exact discretisation (|dA| = 4e-6).
    """
    design = example("published-code/example1.toml")
    X = published.stored("xcl_dt_mpc_0.5_lowLevelUsed_1")
    v_pub = published.stored("ucl_mpc_dt_mpc_0.5_lowLevelUsed_1")
    u_pub = published.stored("ucl_cbf_dt_mpc_0.5_lowLevelUsed_1")
    replay = FixedPlanner(design.planner_period, lambda k: v_pub[k * design.steps_per_period])
    traj = simulate(design, replay, CbfQp.from_design(design), duration=1.0, integrator="euler10")
    assert np.abs(traj.x[:500] - X[:, :500].T).max() < 1e-2          # measured 3e-3
    assert np.abs(traj.u[:500, 0] - u_pub[:500]).max() < 3e-2        # measured 1e-2
    assert traj.h_e.min() > 0.4
    # and our QP at their stored (x, x_bar, v) gives their u (first 2 s)
    Xbar = published.stored("xncl_dt_mpc_0.5_lowLevelUsed_1")
    qp = CbfQp.from_design(design)
    du = np.array([qp.solve(X[:, i], Xbar[:, i], v_pub[i:i + 1]).u[0] - u_pub[i] for i in range(2000)])
    assert np.median(np.abs(du)) < 1e-3 and np.abs(du).max() < 2e-2  # measured 5e-5 and 8e-3
