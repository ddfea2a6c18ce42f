"""The [uncertainty] table: a declared input disturbance is attacked, and breaks the tube."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mrverify.design import load_design
from mrverify.design.uncertainty import uncertainty_of
from mrverify.errors import DesignError
from mrverify.falsify.campaign import run_campaign
from mrverify.falsify.counterexample import write_counterexamples
from mrverify.falsify.replay import replay

DI = Path(__file__).resolve().parents[2] / "examples" / "double-integrator" / "double-integrator.toml"


def _variant(tmp_path, table: str) -> Path:
    path = tmp_path / "di-uncertain.toml"
    path.write_text(DI.read_text() + "\n[uncertainty]\n" + table + "\n")
    return path


def test_declared_disturbance_large_enough_breaks_the_tube_and_replays(tmp_path):
    path = _variant(tmp_path, "input_disturbance = { lower = [-5.0], upper = [5.0] }")
    assert uncertainty_of(load_design(path)).input_disturbance == ((-5.0,), (5.0,))
    report = run_campaign(str(path), controller="proposed", trials=8, seed=0, batch=8,
                          duration=1.0, optimiser="none")
    worst = report.worst_violation("property_2")
    assert worst is not None and worst.robustness.properties["property_2"].margin < -1.0
    assert all(-5.0 <= t.inputs.disturbance[0] <= 5.0 for t in report.trials)
    files = write_counterexamples(report, tmp_path)
    data = json.loads(Path(files["property_2"]).read_text())
    assert data["uncertainty"]["input_disturbance"] == list(worst.inputs.disturbance)
    res = replay(files["property_2"])
    assert res.reproduced and res.still_violates


def test_without_the_table_no_disturbance_is_drawn():
    assert not uncertainty_of(load_design(DI)).declared
    report = run_campaign(str(DI), controller="proposed", trials=2, seed=0, batch=2,
                          duration=0.2, optimiser="none")
    assert all(t.inputs.disturbance is None for t in report.trials)


@pytest.mark.parametrize("table, key", [
    ("input_disturbance = { lower = [-1.0, 0.0], upper = [1.0, 1.0] }", "uncertainty.input_disturbance.lower"),
    ("input_disturbance = { lower = [1.0], upper = [-1.0] }", "uncertainty.input_disturbance.lower"),
    ("input_disturbance = { lower = [-1.0] }", "uncertainty.input_disturbance.upper"),
    ("mass = 0.1", "uncertainty.mass"),
])
def test_bad_uncertainty_table(tmp_path, table, key):
    with pytest.raises(DesignError, match=key.replace(".", r"\.")):
        load_design(_variant(tmp_path, table))
