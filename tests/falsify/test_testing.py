"""mrverify.testing: the strategies draw what they promise; the README's example file runs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings

from mrverify.design import load_design
from mrverify.falsify.attack import TrialInput
from mrverify.loop.barriers import h_e_function, halfspace_margins
from mrverify.testing import assert_properties, trials

ROOT = Path(__file__).resolve().parents[2]
EX2 = ROOT / "examples" / "segway" / "published-code" / "example2.toml"
DESIGN = load_design(EX2)
H_E = h_e_function(DESIGN)


@settings(max_examples=25, deadline=None)
@given(trials(EX2, duration=1.0))
def test_trials_lie_where_theorem_1_applies(trial):
    x0, e0 = np.array(trial.x0), np.array(trial.e0)
    assert halfspace_margins(DESIGN.X_d, x0[None, :]).min() >= 0.0
    assert halfspace_margins(DESIGN.X_d, (x0 + e0)[None, :]).min() >= 0.0
    assert H_E(e0[None, :])[0] >= 0.0
    assert trial.reset_k is not None and 1 <= trial.reset_k <= 9
    assert H_E(np.array(trial.reset_e)[None, :])[0] >= 0.0


def test_assert_properties_names_property_constraint_and_time():
    with pytest.raises(AssertionError, match=r"property_3 violated .*t = 0\.3 s"):
        assert_properties(EX2, controller="linear-mpc", duration=0.5)
    rob = assert_properties(EX2, duration=0.3)
    assert rob.violated == () and rob.properties["property_4"].margin >= -1e-6


@pytest.mark.parametrize("design, match", [
    (ROOT / "no-such.toml", "design file path"),
])
def test_assert_properties_bad_design(design, match):
    with pytest.raises(ValueError, match=match):
        assert_properties(design)


def test_readme_example_file_runs_and_passes():
    path = ROOT / "examples" / "testing" / "test_my_design.py"
    assert pytest.main(["-q", "-p", "no:cacheprovider", str(path)]) == 0


def test_trial_input_json_round_trip():
    t = TrialInput((0.1, 0.2, 0.3, 0.4), (0.0, 1e-17, 0.0, 0.0), 3, (0.1, 0.0, 0.0, 0.0))
    assert TrialInput.from_json(t.to_json()) == t
