"""Counterexample files: bad files are bad input naming the key."""

from __future__ import annotations

import json

import pytest

from mrverify.errors import DesignError
from mrverify.falsify.counterexample import SCHEMA, read_counterexample

GOOD = {"schema": SCHEMA, "design": {"name": "d", "path": "d.toml", "sha256": "0" * 64},
        "controller": "proposed", "seed": 0, "trial": 3, "source": "random", "theta": [0.5],
        "duration": 1.0, "tolerance": 1e-6, "attacked": ["property_2"],
        "initial_state": [0.0, 1.0], "initial_error": [0.0, 0.0], "reset": None,
        "uncertainty": {}, "property": "property_2", "constraint": "h_e >= 0", "time": 0.1,
        "margin": -0.5, "worst_time": 0.2, "worst_constraint": "h_e >= 0",
        "margins": {"property_2": -0.5}, "digest": "ab"}


def test_reads_the_documented_keys(tmp_path):
    path = tmp_path / "c.json"
    path.write_text(json.dumps({**GOOD, "margin": "-inf"}))
    cex = read_counterexample(path)
    assert cex.trial == 3 and cex.inputs.x0 == (0.0, 1.0) and cex.margin == float("-inf")
    assert cex.inputs.reset_k is None and cex.inputs.disturbance is None


@pytest.mark.parametrize("text, key", [
    ("not json", "(file)"),
    (json.dumps({**GOOD, "schema": "other/1"}), "schema"),
    (json.dumps({k: v for k, v in GOOD.items() if k != "digest"}), "digest"),
    (json.dumps({**GOOD, "seed": "x"}), "seed"),
    (json.dumps({**GOOD, "design": {"name": "d"}}), "path"),
])
def test_bad_counterexample_files(tmp_path, text, key):
    path = tmp_path / "c.json"
    path.write_text(text)
    with pytest.raises(DesignError) as info:
        read_counterexample(path)
    assert key in str(info.value)
