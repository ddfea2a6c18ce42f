"""Counterexamples record the low-level engine; a replay takes the same one (bit for bit)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from mrverify.falsify.counterexample import (
    Counterexample,
    read_counterexample,
    write_counterexample,
)
from mrverify.falsify.evaluate import Evaluator, Setup
from mrverify.falsify.replay import replay

ROOT = Path(__file__).resolve().parents[2]
DI = ROOT / "examples" / "double-integrator" / "double-integrator.toml"


def _cex(tmp_path, engine: str) -> tuple[Path, object]:
    setup = Setup(str(DI), "proposed", 1.0, 2, 1e-6, ("property_2",), engine=engine)
    ev = Evaluator(setup)
    rng = np.random.default_rng(5)
    results = ev.run([(i, "random", tuple(rng.random(ev.space.dim).tolist())) for i in range(2)])
    trial = min(results, key=lambda r: r.robustness.properties["property_2"].margin)
    cex = Counterexample.from_trial(setup, ev.design, 0, trial, "property_2")
    return write_counterexample(tmp_path / f"cex-{engine}.json", cex, ev.design.planner_period), trial


@pytest.mark.parametrize("engine", ["python", "numba"])
def test_replay_uses_the_recorded_engine(tmp_path, engine):
    if engine == "numba":
        pytest.importorskip("numba")
    path, trial = _cex(tmp_path, engine)
    assert json.loads(path.read_text())["engine"] == engine
    assert read_counterexample(path).setup.engine == engine
    res = replay(path)
    assert res.reproduced and res.robustness.properties["property_2"].margin == \
        trial.robustness.properties["property_2"].margin


def test_a_file_without_engine_is_python_and_a_bad_engine_is_refused(tmp_path):
    path, _ = _cex(tmp_path, "python")
    data = json.loads(path.read_text())
    del data["engine"]
    path.write_text(json.dumps(data))
    assert read_counterexample(path).engine == "python"
    data["engine"] = "auto"
    path.write_text(json.dumps(data))
    from mrverify.errors import DesignError

    with pytest.raises(DesignError, match="engine"):
        read_counterexample(path)
    with pytest.raises(ValueError, match="engine"):
        Evaluator(Setup(str(DI), "proposed", 1.0, 1, 1e-6, ("property_2",), engine="auto"))
