"""simulate_batch on the compiled flow (numba) against its Python paths: every signal to 1e-9."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mrverify.control.registry import build_controller
from mrverify.design import load_design
from mrverify.loop.batch import simulate_batch

from ._compare import assert_same

ROOT = Path(__file__).resolve().parents[2]
PUB = ROOT / "examples" / "segway" / "published-code"
LAG = ROOT / "examples" / "uncertainty" / "first-order-lag.toml"

pytest.importorskip("numba")


@pytest.mark.parametrize("controller", ["proposed", "linear-mpc"])
def test_compiled_batch_equals_python_batch(controller, monkeypatch):
    import mrverify.loop.batch as batch

    calls = []
    real = batch._flow_kernel
    monkeypatch.setattr(batch, "_flow_kernel", lambda *a: calls.append(a[1]) or real(*a))
    design = load_design(PUB / "example2.toml")
    B = 4
    x0 = np.tile(np.asarray(design.initial_state, dtype=float), (B, 1))
    x0[1:] += np.random.default_rng(3).normal(0.0, 0.02, (B - 1, design.n))
    e0 = np.zeros((B, design.n))
    e0[1, 1] = 0.01
    reset = np.full((B, 3, design.n), np.nan)
    reset[2, 1] = [0.0, 0.01, -0.005, 0.0]
    dist = np.array([[0.0], [0.3], [-0.2], [0.1]])
    runs = {}
    for engine in ("python", "numba"):
        planners = [build_controller(design, controller)[0] for _ in range(B)]
        low = build_controller(design, controller)[1]
        runs[engine] = simulate_batch(design, planners, low, x0, duration=1.0, initial_error=e0,
                                      reset_error=reset, input_disturbance=dist, engine=engine)
    assert len(calls) == round(1.0 / design.planner_period) and calls[0] == list(range(B))  # compiled
    for ref, run in zip(runs["python"], runs["numba"], strict=True):
        assert_same(ref, run)


def test_model_uncertainty_keeps_the_python_path_and_numba_refuses_it():
    design = load_design(LAG)
    planner, low, _ = build_controller(design, "proposed")
    x0 = np.array([[0.5]])
    auto = simulate_batch(design, [planner], low, x0, duration=0.5, jitter=1e-4, seeds=[1])
    assert auto[0].t[1] != 0.001                                  # the jittered Python path ran
    with pytest.raises(ValueError, match="no parameters, sensor noise or jitter"):
        simulate_batch(design, [planner], low, x0, duration=0.5, parameters=[[1.0, 1.0]],
                       engine="numba")
