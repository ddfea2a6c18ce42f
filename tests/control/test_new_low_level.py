"""A low level defined here, registered through the registry, runs everywhere the tool runs one.

``Saturating`` is a trivial low-level controller, ``u = clip(-k (x - x_bar), U)``: no
module of the package names it. Registered with
:func:`~mrverify.control.registry.register_low_level` and a strategy that pairs it with
the tube MPC (:func:`~mrverify.control.registry.register_strategy`), it runs through

* ``simulate`` (the Python API the command calls, :func:`mrverify.studies.run_one`),
* a batched falsification campaign (:func:`mrverify.falsify.campaign.run_campaign`,
  whose trials run in :func:`~mrverify.loop.batch.simulate_batch`), and
* ``mrverify check CERT --simulate`` on a shipped certificate, in-process, with the
  ``"proposed"`` strategy bound to this low level for the duration of the test,

with no edit to ``loop/``, ``falsify/`` or the commands: they use what the low level
declares (``properties``, ``error_state``) and offers (``solve_flat``, ``batch_solver``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from mrverify.cli import main
from mrverify.control.low_level.protocol import LowLevelResult
from mrverify.control.registry import (
    build_controller,
    low_level_traits,
    register_low_level,
    register_strategy,
    strategy_names,
    unregister_low_level,
    unregister_strategy,
)
from mrverify.design import load_design
from mrverify.errors import BadInput, LowLevelStatus
from mrverify.falsify.campaign import run_campaign
from mrverify.falsify.evaluate import Evaluator, default_attacked, trajectory_digest
from mrverify.loop.properties import monitor_properties
from mrverify.studies import run_one

ROOT = Path(__file__).resolve().parents[2]
DESIGN = ROOT / "examples" / "acc" / "acc.toml"      # bounded U = [-0.87, 0.87], d = 1
CERT = ROOT / "certificates" / "acc.json"
GAIN = (400.0, 0.0)                                  # on e = (dv - dv_bar, dz - dz_bar)
LO, HI = -0.87, 0.87


class Saturating:
    """``u = clip(-GAIN . (x - x_bar), U)``, with a scalar, a flat and a batched form."""

    properties = ("property_1", "property_2", "property_3", "property_4")
    error_state = True
    #: calls per form, over every instance (what the loop dispatched to)
    calls = {"solve": 0, "flat": 0, "batch": 0}

    def __init__(self, n: int, lo: float, hi: float) -> None:
        self.n, self.lo, self.hi = n, lo, hi

    @classmethod
    def from_design(cls, design, *, margin=None):
        A, b = np.asarray(design.U.A, dtype=float)[:, 0], np.asarray(design.U.b, dtype=float)
        return cls(design.n, float(np.max(b[A < 0] / A[A < 0])), float(np.min(b[A > 0] / A[A > 0])))

    def _u(self, x, xbar) -> float:
        fb = -sum(k * (xi - xb) for k, xi, xb in zip(GAIN, x, xbar, strict=True))
        return min(max(fb, self.lo), self.hi)

    def solve(self, x, xbar, v) -> LowLevelResult:
        type(self).calls["solve"] += 1
        return LowLevelResult(np.array([self._u(list(x), list(xbar))]), 0.0,
                              LowLevelStatus.OPTIMAL, True, 0.0)

    def solve_flat(self, args):
        type(self).calls["flat"] += 1
        n = self.n
        return (self._u(args[:n], args[n:2 * n]),), 0.0, 0

    def batch_solver(self):
        def solve(cols, lanes):
            type(self).calls["batch"] += 1
            n = self.n
            fb = -sum(k * (cols[i] - cols[n + i]) for i, k in enumerate(GAIN))
            u = np.minimum(np.maximum(fb, self.lo), self.hi)
            return u[:, None], np.zeros(lanes.size), np.zeros(lanes.size, dtype=int)
        return solve


def clip_feedback(x: np.ndarray, xbar: np.ndarray) -> np.ndarray:
    """The controller's law over logged samples (rows), computed independently."""
    fb = -((x - xbar) @ np.array(GAIN))
    return np.clip(fb, LO, HI)


@pytest.fixture(scope="module")
def registered():
    register_low_level("saturating", Saturating)
    register_strategy("saturating", planner="tube-mpc", low_level="saturating")
    yield
    unregister_strategy("saturating")
    unregister_low_level("saturating")


@pytest.fixture(scope="module")
def design():
    return load_design(DESIGN)


def test_registry_builds_the_new_low_level(registered, design):
    assert strategy_names()[:3] == ("proposed", "linear-mpc", "nonlinear-mpc")
    assert "saturating" in strategy_names()
    planner, low, label = build_controller(design, "saturating")
    assert isinstance(low, Saturating) and (low.lo, low.hi) == (LO, HI)
    assert label == "saturating (2 Hz, N = 20)" and planner.period == 0.5
    assert low_level_traits("saturating").error_state is True
    assert default_attacked("saturating") == Saturating.properties
    with pytest.raises(BadInput, match="registered already"):
        register_low_level("saturating", Saturating)
    with pytest.raises(BadInput, match="run by saturating"):
        unregister_low_level("saturating")


def test_simulate_applies_the_clipped_feedback(registered, design):
    before = dict(Saturating.calls)
    traj, label = run_one(design, "saturating", duration=3.0)
    assert label == "saturating (2 Hz, N = 20)"
    assert traj.u.shape == (3000, 1) and not traj.stopped
    assert Saturating.calls["flat"] - before["flat"] == 3000      # the flat form, per sample
    assert Saturating.calls["solve"] == before["solve"]
    u = traj.u[:, 0]
    assert np.all((LO <= u) & (u <= HI))
    np.testing.assert_array_equal(u, clip_feedback(traj.x, traj.xbar))
    assert np.all(traj.qp_status == "optimal") and np.all(traj.qp_ok)
    assert np.abs(u).max() > 0.0                                  # the feedback acts
    props = monitor_properties(traj, design)
    assert all(math.isfinite(r.worst_margin) for r in props.values())


def test_batched_campaign_runs_the_new_low_level(registered, design):
    before = dict(Saturating.calls)
    report = run_campaign(str(DESIGN), controller="saturating", trials=6, batch=3, seed=3,
                          duration=2.0, optimiser="none", engine="auto")
    assert report.setup.engine == "python"          # no kernel form: the compiled flow is not taken
    assert report.setup.attacked == Saturating.properties and report.setup.attacks_errors
    assert len(report.trials) == 6 and sorted(t.index for t in report.trials) == list(range(6))
    for t in report.trials:
        assert set(t.robustness.properties) == set(Saturating.properties)
        assert all(math.isfinite(m.margin) for m in t.robustness.properties.values())
        assert math.isfinite(t.objective) and not t.stopped
    assert Saturating.calls["batch"] - before["batch"] == 2 * 2000   # 2 batches x 2000 samples
    # the trials again, by the campaign's evaluator: the same trajectories, the clipped law
    ev = Evaluator(report.setup)
    first = sorted(report.trials, key=lambda t: t.index)[:3]
    runs = ev.simulate([t.inputs for t in first])
    assert [trajectory_digest(r) for r in runs] == [t.digest for t in first]
    saturated = 0
    for r in runs:
        u = r.u[:, 0]
        assert np.all((LO <= u) & (u <= HI))
        np.testing.assert_array_equal(u, clip_feedback(r.x, r.xbar))
        saturated += int(np.sum(np.abs(u) == HI))
    assert saturated > 0                            # attacked initial errors reach the bounds


def test_check_simulate_runs_the_registered_low_level(registered, design, capsys, tmp_path):
    report = tmp_path / "report.json"
    reference, _ = run_one(design, "saturating")
    before = dict(Saturating.calls)
    register_strategy("proposed", planner="tube-mpc", low_level="saturating", replace=True)
    try:
        code = main(["check", str(CERT), "--simulate", "--json", str(report)])
    finally:
        unregister_strategy("proposed")
    out = capsys.readouterr().out
    assert build_controller(design, "proposed")[1].__class__.__name__ == "CbfQp"   # restored
    assert code in (0, 1) and "closed-loop run (evidence, not proof)" in out
    assert Saturating.calls["flat"] - before["flat"] == len(reference.t) == 30000
    sim = json.loads(report.read_text())["simulation"]
    assert set(sim["properties"]) >= set(Saturating.properties)
    expected = monitor_properties(reference, design)
    for name, entry in sim["properties"].items():
        assert isinstance(entry["worst_margin"], float) and math.isfinite(entry["worst_margin"])
        assert entry["worst_margin"] == expected[name].worst_margin
