"""The batched simulator against the single-trial one, signal by signal."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mrverify.control.low_level.cbf_qp import CbfQp
from mrverify.control.registry import build_controller
from mrverify.design import load_design
from mrverify.loop.batch import simulate_batch
from mrverify.loop.hybrid import simulate

from ._compare import assert_same
from ._doubles import FixedPlanner

PUB = Path(__file__).resolve().parents[2] / "examples" / "segway" / "published-code"


def _starts(design, count, scale, seed=0):
    x0 = np.tile(np.asarray(design.initial_state, dtype=float), (count, 1))
    x0[1:] += np.random.default_rng(seed).normal(0.0, scale, (count - 1, design.n))
    return x0


@pytest.mark.parametrize("file, controller, duration", [
    ("example1.toml", "proposed", 2.0),
    ("example2.toml", "proposed", 2.0),
    ("example2.toml", "linear-mpc", 1.0),     # planner failure, fallback and X_d exits at 0.3 s
])
def test_batch_agrees_with_single_trial_on_every_signal(file, controller, duration):
    design = load_design(PUB / file)
    x0 = _starts(design, 5, 0.02)
    lanes = [build_controller(design, controller)[0] for _ in range(5)]
    planner, low, _ = build_controller(design, controller)
    runs = simulate_batch(design, lanes, low, x0, duration=duration, vector_min=4)
    assert len(runs) == 5 and runs[0].x.shape == (int(round(duration * 1000)), 4)
    for b in (0, 3):                           # the design's start and a perturbed one
        planner.reset()
        assert_same(simulate(design, planner, low, duration=duration, x0=x0[b]), runs[b])
    if controller == "linear-mpc":
        assert runs[0].events_of("planner_failure")[0].t == pytest.approx(0.3)
    # the per-trial loop (below vector_min) gives the same trajectories
    again = simulate_batch(design, lanes[:2], low, x0[:2], duration=duration, vector_min=4)
    assert_same(runs[1], again[1], tol=0.0 if controller == "linear-mpc" else 1e-9)


def test_batch_stops_a_diverging_trial_like_the_single_trial_loop(ex1):
    """A trial blowing up mid-period stops alone; the others run on."""
    low = CbfQp.from_design(ex1)
    big = FixedPlanner(0.5, [1e300])
    x0 = np.zeros((4, 4))
    planners = [big] + [FixedPlanner(0.5, [0.1]) for _ in range(3)]
    runs = simulate_batch(ex1, planners, low, x0, duration=1.0, vector_min=2)
    ref = simulate(ex1, FixedPlanner(0.5, [1e300]), low, duration=1.0, x0=x0[0])
    assert ref.stopped and runs[0].stopped and len(runs[0].t) == len(ref.t) < 500
    assert_same(ref, runs[0])
    assert not runs[1].stopped and len(runs[1].t) == 1000
    assert_same(simulate(ex1, FixedPlanner(0.5, [0.1]), low, duration=1.0, x0=x0[1]), runs[1])


def test_initial_and_reset_errors_are_applied_where_documented(ex1):
    low = CbfQp.from_design(ex1)
    e0 = np.array([0.0, 0.01, 0.0, 0.0])
    e_reset = np.full((1, 2, 4), np.nan)
    e_reset[0, 1] = [0.0, 0.0, 0.02, 0.0]
    run, = simulate_batch(ex1, [FixedPlanner(0.5, [0.0])], low, np.zeros((1, 4)), duration=1.0,
                          initial_error=e0[None, :], reset_error=e_reset)
    np.testing.assert_array_equal(run.x[0], e0)                 # true state x0 + e0
    np.testing.assert_array_equal(run.xbar[0], np.zeros(4))     # the planner starts at x0
    np.testing.assert_array_equal(run.x_minus[1], run.xbar_minus[1] + e_reset[0, 1])
    np.testing.assert_array_equal(run.x[500], run.x_plus[1])


@pytest.mark.parametrize("kwargs, match", [
    (dict(x0=np.zeros((2, 4)), planners=1), "at least 2"),
    (dict(x0=np.full((1, 4), np.nan), planners=1), "x0 must be finite"),
    (dict(x0=np.zeros((1, 4)), planners=1, duration=0.0), "at least one low-level period"),
])
def test_batch_bad_input(ex1, kwargs, match):
    planners = [FixedPlanner(0.5, [0.0]) for _ in range(kwargs.pop("planners"))]
    with pytest.raises(ValueError, match=match):
        simulate_batch(ex1, planners, None, **kwargs)


def test_input_disturbance_enters_the_plant_only(ex1):
    low = CbfQp.from_design(ex1)
    x0 = np.zeros((2, 4))
    planners = [FixedPlanner(0.5, [0.1]) for _ in range(2)]
    none = simulate_batch(ex1, planners, low, x0, duration=0.5, vector_min=1)
    zero = simulate_batch(ex1, planners, low, x0, duration=0.5, input_disturbance=np.zeros((2, 1)))
    assert_same(none[1], zero[1], tol=0.0)
    push = simulate_batch(ex1, planners, low, x0, duration=0.5,
                          input_disturbance=np.array([[0.0], [2.0]]))
    assert_same(none[0], push[0], tol=0.0)
    assert np.abs(push[1].x - none[1].x).max() > 1e-3
    np.testing.assert_array_equal(push[1].w, push[1].u + push[1].v)   # w logged without d



def test_batch_agrees_with_single_trial_with_a_sampled_data_margin():
    """The margin is in the compiled rows, so the batched QP tightens exactly as the scalar one."""
    path = PUB.parents[1] / "assumption2"
    design = load_design(path / "di-positive-bounded-margin.toml")          # sampled_data_margin = 0.2
    low, plain = CbfQp.from_design(design), CbfQp.from_design(load_design(path / "di-positive-bounded.toml"))
    assert (low.margin, plain.margin) == (0.2, 0.0)
    offset = np.array([0.0, 0.66])                                            # h_e = 0.129 after each reset
    x0 = np.array([[1.0, 0.0], [0.5, 0.1], [-0.5, 0.2], [0.0, -0.1]])
    runs = simulate_batch(design, [FixedPlanner(0.1, [0.3], offset=offset) for _ in range(4)], low, x0,
                          duration=0.5, vector_min=4)
    for b in (0, 2):
        ref = simulate(design, FixedPlanner(0.1, [0.3], offset=offset), low, duration=0.5, x0=x0[b])
        assert_same(ref, runs[b])
    other = simulate(design, FixedPlanner(0.1, [0.3], offset=offset), plain, duration=0.5, x0=x0[2])
    assert np.max(np.abs(other.u - ref.u)) > 1e-3                             # the margin binds here
