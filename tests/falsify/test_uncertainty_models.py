"""[uncertainty] beyond the input disturbance: parameter mismatch, sensor noise, jitter.

For each kind, on a design whose certificate proves Theorem 1 (the first-order lag is
examples/scalar once its parameters are substituted; double-integrator-jitter proves
theorem_1 too), a declared uncertainty large enough breaks Property 2 (the violation
replays bit for bit) and a tiny one finds none.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from mrverify.design import load_design
from mrverify.falsify.attack import TrialInput
from mrverify.falsify.campaign import run_campaign
from mrverify.falsify.counterexample import read_counterexample, write_counterexamples
from mrverify.falsify.evaluate import Evaluator, Setup, default_attacked, trajectory_digest
from mrverify.falsify.replay import replay

ROOT = Path(__file__).resolve().parents[2]
LAG = ROOT / "examples" / "uncertainty" / "first-order-lag.toml"
DIJ = ROOT / "examples" / "uncertainty" / "double-integrator-jitter.toml"
SCALAR = ROOT / "examples" / "scalar" / "scalar.toml"


def _with(base: Path, tmp_path: Path, table: str, name: str = "variant") -> Path:
    text = base.read_text()
    cut = text.find("\n[uncertainty]\n")
    text = text if cut < 0 else text[:cut + 1]
    path = tmp_path / f"{name}.toml"
    path.write_text(text + "\n[uncertainty]\n" + table + "\n")
    return path


def _campaign(path: Path, trials: int):
    return run_campaign(str(path), controller="proposed", trials=trials, seed=0, batch=8,
                        duration=2.0, optimiser="none")


# kind, design, large, tiny, trials, the worst Property 2 margin the large one reaches (measured:
# -14.1, -4.74, -1.18e-5)
CASES = [
    ("parameters", LAG, "parameters = { tau = { lower = 0.05, upper = 20.0 } }",
     "parameters = { tau = { relative = 0.001 }, k = { relative = 0.001 } }", 16, -1.0),
    ("sensor_noise", LAG, "sensor_noise = { lower = [-0.2], upper = [0.2] }",
     "sensor_noise = { lower = [-1e-6], upper = [1e-6] }", 16, -1.0),
    ("low_level_jitter", DIJ, "low_level_jitter = 0.00049", "low_level_jitter = 0.000001", 32, -5e-6),
]


@pytest.mark.parametrize("kind, base, large, tiny, trials, bound", CASES, ids=[c[0] for c in CASES])
def test_large_uncertainty_breaks_property_2_and_replays(tmp_path, kind, base, large, tiny, trials, bound):
    report = _campaign(_with(base, tmp_path, large), trials)
    worst = report.worst_violation("property_2")
    assert worst is not None and worst.robustness.properties["property_2"].margin < bound
    files = write_counterexamples(report, tmp_path)
    data = json.loads(Path(files["property_2"]).read_text())
    unc = data["uncertainty"]
    if kind == "parameters":
        assert set(unc) == {"parameters"} and 0.05 <= unc["parameters"]["tau"] <= 20.0
        assert all(0.05 <= t.inputs.parameters[0][1] <= 20.0 for t in report.trials)
    else:
        assert unc["seed"] == worst.inputs.seed and isinstance(unc["seed"], int)
        if kind == "sensor_noise":
            assert unc["sensor_noise"] == {"lower": [-0.2], "upper": [0.2]}
        else:
            assert unc["low_level_jitter"] == 0.00049
    assert read_counterexample(files["property_2"]).inputs == worst.inputs
    res = replay(files["property_2"])
    assert res.reproduced and res.still_violates
    assert trajectory_digest(res.trajectory) == worst.digest


@pytest.mark.parametrize("kind, base, large, tiny, trials, bound", CASES, ids=[c[0] for c in CASES])
def test_tiny_uncertainty_finds_no_violation(tmp_path, kind, base, large, tiny, trials, bound):
    report = _campaign(_with(base, tmp_path, tiny), trials)
    assert len(report.trials) == trials and report.violations == []
    assert min(t.robustness.properties["property_2"].margin for t in report.trials) > -1e-6


def _evaluator(path: Path, duration: float = 1.0) -> Evaluator:
    return Evaluator(Setup(str(path), "proposed", duration, 1, 1e-6, default_attacked("proposed")))


def test_declared_zero_uncertainty_is_the_nominal_loop_bit_for_bit(tmp_path):
    """Zero noise, J = 0 and the nominal parameters: the scalar design's trajectory, exactly."""
    zero = _with(LAG, tmp_path, "sensor_noise = { lower = [0.0], upper = [0.0] }\nlow_level_jitter = 0.0\n"
                                "[uncertainty.parameters]\ntau = { relative = 0.0 }\nk = { relative = 0.0 }")
    core = TrialInput((0.6,), (0.05,), 1, (-0.08,))
    trial = dataclasses.replace(core, parameters=(("tau", 1.0), ("k", 1.0)), seed=7,
                                sensor_noise=((0.0,), (0.0,)), jitter=0.0)
    (a,) = _evaluator(zero).simulate([trial])
    (b,) = _evaluator(SCALAR).simulate([core])
    assert trajectory_digest(a) == trajectory_digest(b)
    assert np.array_equal(a.t, b.t)


def test_the_plant_uses_the_trials_parameters_the_controllers_the_nominal_ones(tmp_path):
    """k = 0 cuts the input off: x(t) = x0 exp(-t / tau) whatever the low level asks."""
    path = _with(LAG, tmp_path, "[uncertainty.parameters]\nk = { lower = 0.0, upper = 0.0 }\n"
                                "tau = { lower = 2.0, upper = 2.0 }")
    trial = TrialInput((0.5,), (0.0,), None, None, parameters=(("k", 0.0), ("tau", 2.0)))
    (traj,) = _evaluator(path).simulate([trial])
    assert np.max(np.abs(traj.x[:, 0] - 0.5 * np.exp(-traj.t / 2.0))) < 1e-12
    assert np.max(np.abs(traj.u)) > 1e-3          # the low level acted on its nominal model


def test_sensor_noise_reaches_the_planner_and_the_monitors_see_the_true_state(tmp_path):
    path = _with(LAG, tmp_path, "sensor_noise = { lower = [-0.01], upper = [0.02] }")
    ev = _evaluator(path, 2.0)
    trial = ev.space.decode(np.full(ev.space.dim, 0.5))
    assert trial.sensor_noise == ((-0.01,), (0.02,)) and isinstance(trial.seed, int)
    (a,) = ev.simulate([trial])
    (b,) = ev.simulate([trial])
    assert trajectory_digest(a) == trajectory_digest(b)              # the trial's own stream
    (c,) = ev.simulate([dataclasses.replace(trial, seed=trial.seed + 1)])
    assert trajectory_digest(c) != trajectory_digest(a)
    measured = a.xbar_plus[1:, 0] - a.x_plus[1:, 0]                 # x_bar^+ = x^+ + n: e^+ = -n
    assert np.all(measured >= -0.01) and np.all(measured <= 0.02) and np.ptp(measured) > 1e-3
    assert np.array_equal(a.x[a.plan_index[1:], 0], a.x_plus[1:, 0])  # the log is the true state


def test_jitter_moves_the_low_level_samples_and_logs_their_times(tmp_path):
    ev = _evaluator(DIJ, 1.0)
    trial = ev.space.decode(np.full(ev.space.dim, 0.3))
    (traj,) = ev.simulate([trial])
    grid = np.arange(len(traj.t)) * 0.001
    offsets = traj.t - grid
    assert np.max(np.abs(offsets)) <= 0.00049 and np.max(np.abs(offsets)) > 0.0004
    assert np.all(offsets[traj.plan_index] == 0.0) and np.all(np.diff(traj.t) > 0.0)
    assert traj.plan_t.tolist() == [0.0, 0.5]
    # x_bar is the planner state at the actual times: on the double integrator's exact flow
    k, i = 0, 137
    p, v = traj.xbar_plus[k]
    tau, vp = traj.t[i], traj.v_plan[k, 0]
    assert math.isclose(traj.xbar[i, 0], p + v * tau + vp * tau ** 2 / 2, abs_tol=1e-12)
    assert math.isclose(traj.xbar[i, 1], v + vp * tau, abs_tol=1e-12)


def test_strategies_draw_the_declared_uncertainty():
    from hypothesis import given, settings

    from mrverify.testing import trials

    design = load_design(LAG)
    seen = []

    @settings(max_examples=6, deadline=None, database=None)
    @given(trials(LAG, duration=0.5))
    def draw(trial):
        seen.append(trial)

    draw()
    assert seen and all(dict(t.parameters).keys() == {"tau", "k"} for t in seen)
    assert all(0.9 <= v <= 1.1 for t in seen for _, v in t.parameters)
    assert all(isinstance(t.seed, int) and t.sensor_noise == ((-0.001,), (0.001,)) and t.jitter == 0.0001
               for t in seen)
    assert design.parameters.names == ("tau", "k")
    from mrverify.testing import assert_properties

    inner = dataclasses.replace(seen[0], x0=(0.5,), e0=(0.0,))   # (at x0 = -1, on X_d's boundary,
    rob = assert_properties(LAG, inner, duration=0.5)             # the noise may put the MPC's x outside)
    assert rob.properties["property_2"].margin > 0.0
    big = dataclasses.replace(inner, sensor_noise=((-0.2,), (0.2,)))
    with pytest.raises(AssertionError, match="property_2 violated"):
        assert_properties(LAG, big, duration=0.5)


def test_cli_replay_of_a_parameter_counterexample(tmp_path, capsys):
    from mrverify.cli import main

    path = _with(LAG, tmp_path, "parameters = { tau = { lower = 0.05, upper = 20.0 } }\n"
                                "sensor_noise = { lower = [-0.001], upper = [0.001] }")
    report = _campaign(path, 8)
    files = write_counterexamples(report, tmp_path)
    capsys.readouterr()
    csv = tmp_path / "replay.csv"
    assert main(["simulate", str(path), "--replay", files["property_2"], "-o", str(csv)]) == 1
    out = capsys.readouterr().out
    assert "property_2 still violated" in out and "identical to the recorded one" in out
    tau = dict(report.worst_violation("property_2").inputs.parameters)["tau"]
    assert f"'tau': {tau!r}" in out and "seed = " in out
    assert csv.is_file()


def test_theta_ends_with_the_disturbance_then_the_parameters(tmp_path):
    from mrverify.falsify.attack import AttackSpace

    path = _with(LAG, tmp_path, "input_disturbance = { lower = [-1.0], upper = [3.0] }\n"
                                "[uncertainty.parameters]\nk = { lower = 0.5, upper = 1.5 }\n"
                                "tau = { relative = 0.5 }")
    ev = _evaluator(path)
    design = ev.design
    assert AttackSpace.dimension(design, errors=True) == 3 * 1 + 1 + 1 + 2 == ev.space.dim
    theta = np.full(ev.space.dim, 0.5)
    theta[-3:] = [0.25, 1.0, 0.0]               # d, k, tau
    trial = ev.space.decode(theta)
    assert trial.disturbance == (0.0,) and trial.parameters == (("k", 1.5), ("tau", 0.5))
    assert trial.seed is None and trial.sensor_noise is None and trial.jitter is None
    assert TrialInput.from_json(trial.to_json()) == trial
