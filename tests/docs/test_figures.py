"""The closed-loop figures a person reads: units on every axis, the constraint's bounds and
the tightened bounds as lines, the planner's resets marked."""

from __future__ import annotations

import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
UNIT = re.compile(r"^\S.* \[[^\]]+\]$")


@pytest.fixture(scope="module")
def example2():
    from mrverify.design import load_design

    return load_design(ROOT / "examples" / "segway" / "example2.toml")


def _trajectory(design, T: float = 0.1, seconds: float = 1.0):
    """A made-up run of ``design``'s shape: theta swinging up to 0.7, resets every T."""
    t = np.arange(0.0, seconds, 0.001)
    x = np.zeros((len(t), len(design.states)))
    x[:, design.states.index("theta")] = 0.7 * np.sin(2 * np.pi * t / seconds)
    d = len(design.inputs)
    v = np.full((len(t), d), 3.0)
    u = 0.1 * np.ones((len(t), d))
    return SimpleNamespace(states=design.states, inputs=design.inputs, t=t, x=x, v=v, u=u, w=u + v,
                           h_e=1.0 - t, gamma=np.zeros(len(t)), plan_t=np.arange(0.0, seconds, T))


def _horizontal(ax) -> list[float]:
    return [float(line.get_ydata()[0]) for line in ax.get_lines()
            if list(line.get_xdata()) == [0, 1] and len(set(line.get_ydata())) == 1]


def _vertical(ax) -> list[float]:
    return [float(line.get_xdata()[0]) for line in ax.get_lines()
            if list(line.get_ydata()) == [0, 1] and len(set(line.get_xdata())) == 1]


def test_units_are_the_papers_si_units_for_the_segway(example2):
    from mrverify import plots

    assert plots.units(example2) == {"p_x": "m", "v_x": "m/s", "theta": "rad", "omega": "rad/s",
                                     "w": "V"}
    assert plots.axis_label("theta", plots.units(example2)) == "theta [rad]"
    other = SimpleNamespace(states=("x",), inputs=("w",), extra={"units": {"x": "K"}})
    assert plots.units(other) == {"x": "K", "w": plots.NO_UNIT}     # not the Segway's volts


def test_state_bounds_are_x_d_and_its_tightening(example2):
    """|theta| <= 0.78 and (README findings) h(E_10, e_theta) = 0.4401 with the box."""
    from mrverify import plots

    b = plots.state_bounds(example2)
    assert set(b) == {"theta"}
    theta = b["theta"]
    assert (theta.lower, theta.upper, theta.label) == (-0.78, 0.78, "X_d")
    labels = [lab for lab, _, _ in theta.tightened]
    assert labels == ["X_d ⊖ E_1", "X_d ⊖ E_10"]
    lo, hi = theta.tightened[1][1:]
    assert (lo, hi) == pytest.approx((-(0.78 - 0.4401), 0.78 - 0.4401), abs=1e-4)
    assert 0.78 > theta.tightened[0][2] > hi          # E_1 tightens less than E_10
    v = plots.input_bounds(example2)["w"]
    assert (v.lower, v.upper) == (-20.0, 20.0) and all(abs(hi) < 20 for _, _, hi in v.tightened)


def test_the_states_figure_draws_bounds_resets_and_units(example2):
    from mrverify import plots

    tr = _trajectory(example2)
    bounds = plots.state_bounds(example2)
    fig = plots.draw_states({"proposed": tr}, bounds=bounds, unit_map=plots.units(example2))
    axes = fig.axes
    assert [ax.get_ylabel() for ax in axes] == ["p_x [m]", "v_x [m/s]", "theta [rad]", "omega [rad/s]"]
    assert axes[-1].get_xlabel() == "t [s]"
    theta_ax = axes[example2.states.index("theta")]
    want = sorted(bounds["theta"].values())
    assert sorted(_horizontal(theta_ax)) == pytest.approx(want)
    assert len(want) == 6
    for ax in axes:                                   # resets marked in every panel, at t_k
        assert _vertical(ax) == pytest.approx(list(tr.plan_t))
    assert _horizontal(axes[0]) == []                 # p_x is not bounded: no line
    labels = axes[0].get_legend_handles_labels()[1] + [t.get_text() for t in axes[0].get_legend().get_texts()]
    assert plots.RESET_LABEL in labels and "X_d ⊖ E_10" in labels


def test_the_inputs_constraint_and_error_figures_have_units_bounds_and_resets(example2):
    from mrverify import plots

    tr = _trajectory(example2)
    fig = plots.draw_inputs(tr, bounds=plots.input_bounds(example2), unit_map=plots.units(example2))
    (ax,) = fig.axes
    assert ax.get_ylabel() == "w [V]" and ax.get_xlabel() == "t [s]"
    assert {-20.0, 20.0} <= set(_horizontal(ax)) and len(_horizontal(ax)) == 6
    assert _vertical(ax) == pytest.approx(list(tr.plan_t))

    fig = plots.draw_constraint({"proposed": tr}, "theta", plots.state_bounds(example2)["theta"],
                                unit_map=plots.units(example2))
    for ax in fig.axes:
        assert UNIT.match(ax.get_xlabel()) and ax.get_ylabel() == "theta [rad]"
        assert sorted(_horizontal(ax)) == pytest.approx(sorted(plots.state_bounds(example2)["theta"].values()))
        assert _vertical(ax) == pytest.approx(list(tr.plan_t))

    fig = plots.draw_error(tr)
    (ax,) = fig.axes
    assert UNIT.match(ax.get_ylabel()) and ax.get_xlabel() == "t [s]"
    assert _horizontal(ax) == [0.0] and _vertical(ax) == pytest.approx(list(tr.plan_t))


def test_design_figures_of_a_real_run_have_units_on_every_axis(example2, tmp_path):
    """The figures ``simulate --plot`` writes, on a 0.5 s run of Example 2."""
    import matplotlib.pyplot as plt

    from mrverify import plots
    from mrverify.studies import run_one

    traj, label = run_one(example2, "proposed", duration=0.5)
    drawn = []
    real_save = plots._save

    def keep(fig, path):
        drawn.append([(ax.get_xlabel(), ax.get_ylabel()) for ax in fig.axes if ax.get_lines()])
        return real_save(fig, path)

    plots._save = keep
    try:
        paths = plots.design_figures({label: traj}, example2, tmp_path, stem="ex2")
    finally:
        plots._save = real_save
    plt.close("all")
    assert len(paths) == len(drawn) >= 3 and all(p.is_file() for p in paths)
    for labels in drawn:
        for xlabel, ylabel in labels:
            assert UNIT.match(ylabel), ylabel
            assert xlabel in ("", "t [s]")
    assert len(traj.plan_t) == 5


def test_the_figures_tool_lists_every_docs_figure(figures_tool):
    tool = figures_tool
    names = tool.figure_names()
    assert len(names) == len(set(names)) >= 15
    for job in tool.JOBS:
        script = Path(job.argv[0])
        assert job.argv[0] == "-m" or (ROOT / script).is_file(), job.name
        assert "{out}" in " ".join(job.argv), job.name      # every job writes into the one folder
