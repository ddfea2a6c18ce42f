"""Longer campaigns (marked slow: run with ``python -m pytest -m slow tests/falsify``)."""

from __future__ import annotations

from pathlib import Path

import pytest

from mrverify.falsify.campaign import run_campaign
from mrverify.falsify.counterexample import write_counterexamples
from mrverify.falsify.junit import report_json
from mrverify.falsify.replay import replay

EX2 = str(Path(__file__).resolve().parents[2] / "examples" / "segway" / "published-code"
          / "example2.toml")


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["proposed", "linear-mpc"])
def test_200_trial_campaign_on_example2_every_violation_replays(controller, tmp_path):
    report = run_campaign(EX2, controller=controller, trials=200, seed=0, workers=2, batch=16)
    data = report_json(report)
    assert data["trials_run"] == 200 and not data["interrupted"]
    assert data["properties"]["property_3"]["violated"]          # no terminal set: see README
    files = write_counterexamples(report, tmp_path)
    assert files
    for path in files.values():
        res = replay(path)
        assert res.reproduced and res.still_violates
