"""The design loader: example designs, known values, and a table of bad inputs."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from mrverify.design import DesignError, load_design, load_design_bytes, load_embedded

ROOT = Path(__file__).resolve().parents[2]
EX1 = ROOT / "examples" / "segway" / "example1.toml"
EXAMPLES = sorted((ROOT / "examples" / "segway").rglob("*.toml"))


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: str(p.relative_to(ROOT)))
def test_examples_load(path):
    d = load_design(path)
    assert d.n == 4 and d.d == 1
    assert d.states == ("p_x", "v_x", "theta", "omega")
    assert d.steps_per_period * d.low_level_period == pytest.approx(d.planner_period)


def test_embedded_default_is_the_paper_example1():
    assert (ROOT / "mrverify" / "data" / "segway-example1.toml").read_bytes() == EX1.read_bytes()
    d = load_embedded()
    assert d.name == "segway-example1"
    assert d.sha256 == load_design(EX1).sha256


def test_linearisation_matches_reference_readme():
    d = load_design(EX1)
    A = np.array([[0, 1, 0, 0],
                  [0, (11.5 + 68.4) / -23.7, 9.8 / -23.7, 0],
                  [0, 0, 0, 1],
                  [0, (-58.8 - 234.5) / -23.7, -208.3 / -23.7, 0]])
    B = np.array([[0], [12.7 / 23.7], [0], [-47.9 / 23.7]])
    np.testing.assert_allclose(d.A, A, atol=1e-12)
    np.testing.assert_allclose(d.B, B, atol=1e-12)


def test_published_planning_model_uses_12_8():
    d = load_design(ROOT / "examples" / "segway" / "published-code" / "example1.toml")
    assert d.B[1, 0] == pytest.approx(12.8 / 23.7, rel=1e-12)
    assert d.S_e_outer.kind == "given"
    np.testing.assert_allclose(d.S_e_outer.given.b, [0.2, 0.2, 0.1, 0.1, 0.01, 0.01, 0.1, 0.1])


def test_gain_convention_is_converted():
    d = load_design(EX1)
    # written as the published code's K (A - B K): stored in the paper's convention (A + B K)
    np.testing.assert_array_equal(d.gain.K, [[0.0, 7.3989, 10.435, 3.7039]])


def test_ellipsoid_h_e():
    d = load_design(EX1)
    np.testing.assert_allclose(d.S_e.Q_e, np.diag([25.0, 100.0, 400.0, 10000.0]))
    e = {s: 0.0 for s in d.S_e.h_e.free_symbols}
    assert float(d.S_e.h_e.subs(e)) == 1.0


def test_design_is_immutable():
    d = load_design(EX1)
    with pytest.raises(AttributeError):
        d.horizon = 3
    with pytest.raises(ValueError):
        d.A[0, 0] = 1.0


def _mutate(old: str, new: str) -> bytes:
    text = EX1.read_text()
    assert old in text, old
    return text.replace(old, new, 1).encode()


_DOM = "upper = [10.0, 5.0, 0.78, 10.0] }"

BAD = [
    # (old text, new text, key named in the message, what the message says)
    ("horizon = 10", "horizn = 10", "planner.horizon", "found unknown key 'horizn'"),
    ("horizon = 10", "horizon = 10\nwarm_start = true", "planner.warm_start", "unknown key"),
    ("horizon = 10", "horizon = 0", "planner.horizon", "integer >= 1"),
    ("horizon = 10", 'horizon = "ten"', "planner.horizon", "expected an integer"),
    ("Q = [0.0, 1e-3, 1e-3, 1e-2]", "Q = [0.0, 1e-3, 1e-3]", "planner.Q", "list of 4"),
    ("Q = [0.0, 1e-3, 1e-3, 1e-2]", "Q = [0.0, -1e-3, 1e-3, 1e-2]", "planner.Q", "positive semidefinite"),
    ("Q = [0.0, 1e-3, 1e-3, 1e-2]", "Q = [[1,2,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]", "planner.Q", "symmetric"),
    ("R = [1.0]", "R = [0.0]", "planner.R", "positive definite"),
    ("R = [1.0]", 'R = ["a"]', "planner.R", "non-numeric"),
    ('"omega",\n', '"omega + zeta",\n', "system.f", "unknown symbol"),
    ('"omega",\n', '"omega +",\n', "system.f", "cannot parse"),
    ("planner_period = 0.5", "planner_period = 0.5005", "timing.planner_period", "whole multiple"),
    ("planner_period = 0.5", "planner_period = -0.5", "timing.planner_period", "positive"),
    ("V = { lower = [-20.0], upper = [20.0] }", "V = { lower = [20.0], upper = [-20.0] }", "sets.V",
     "exceeds upper"),
    ("V = { lower = [-20.0], upper = [20.0] }", 'V = "everything"', "sets.V", "unbounded"),
    ('X_d = "unbounded"', "X_d = { bounds = { phi = [-1, 1] } }", "sets.X_d.bounds.phi", "unknown name"),
    ("semi_axes = [0.2, 0.1, 0.05, 0.01]", "semi_axes = [0.2, 0.1, -0.05, 0.01]",
     "sets.S_e.ellipsoid.semi_axes", "positive semi-axes"),
    ('kind = "box"', 'kind = "sphere"', "sets.S_e_outer.kind", "expected one of"),
    ('kind = "box"', 'kind = "polytope"\nfacets = 7', "sets.S_e_outer.facets", "integer >= 8"),
    ('convention = "minus"', 'convention = "negative"', "planner.K.convention", "'plus', 'minus'"),
    ("gain = [[0.0, -7.3989, -10.435, -3.7039]]", "gain = [[0.0, -7.3989, -10.435]]", "planner.K.gain",
     "row 0"),
    ("c1 = 0.01", "c1 = 0", "low_level.c1", "positive"),
    ("c1 = 0.01", "c1 = 0.01\nsampled_data_margin = -0.1", "low_level.sampled_data_margin", '[0, 1000000] or "auto"'),
    ("c1 = 0.01", 'c1 = 0.01\nsampled_data_margin = "max"', "low_level.sampled_data_margin", '[0, 1000000] or "auto"'),
    ("c1 = 0.01", "c1 = 0.01\nsampled_data_margin = 1e7", "low_level.sampled_data_margin", "(the limit)"),
    ("c1 = 0.01", "c1 = 0.01\nsampled_data_margin = nan", "low_level.sampled_data_margin", '[0, 1000000] or "auto"'),
    ("Q_v = [10.0, 1000.0, 10.0, 1000.0]", "Q_v = [10.0, 0.0, 10.0, 1000.0]", "low_level.Q_v",
     "positive definite"),
    ("initial_state = [-1.0, 0.0, 0.0, 0.0]", "initial_state = [-1.0, 0.0, nan, 0.0]",
     "simulation.initial_state", "non-finite"),
    ("upper = [10.0, 5.0, 0.78, 10.0]", "upper = [10.0, 5.0, -0.78, 10.0]", "verification.domain.lower",
     "lower < upper"),
    ("linearize_at = { x = [0.0, 0.0, 0.0, 0.0], u = [0.0] }",
     "linearize_at = { x = [0.0, 0.0, 0.3, 0.0], u = [0.0] }", "planning_model.linearize_at.x",
     "not an equilibrium"),
    ('name = "segway-example1"', "", "name", "required but missing"),
    ('inputs = ["w"]', 'inputs = ["theta"]', "system.inputs", "differ from state names"),
    (_DOM, _DOM + '\n[runtime]\nmonitor = "yes"', "runtime.monitor",
     "expected true or false"),
    (_DOM, _DOM + '\n[runtime]\nmonitor = 1', "runtime.monitor",
     "expected true or false"),
    (_DOM, _DOM + '\n[runtime]\nmonitr = true', "runtime.monitr",
     "unknown key"),
    ('name = "segway-example1"', 'runtime = true\nname = "segway-example1"', "runtime", "expected a table"),
]


@pytest.mark.parametrize(("old", "new", "key", "message"), BAD, ids=[b[2] + ":" + b[3] for b in BAD])
def test_bad_design_names_key(old, new, key, message):
    with pytest.raises(DesignError, match=re.escape(message)) as info:
        load_design_bytes(_mutate(old, new), "bad.toml")
    assert info.value.key == key
    assert str(info.value).startswith("bad.toml: key '")


@pytest.mark.parametrize(("line", "value"), [("", 0.0), ("sampled_data_margin = 0.25", 0.25),
                                              ('sampled_data_margin = "auto"', "auto")])
def test_sampled_data_margin_is_read(line, value):
    design = load_design_bytes(_mutate("c1 = 0.01", "c1 = 0.01\n" + line), "ok.toml")
    assert design.low_level.sampled_data_margin == value


@pytest.mark.parametrize(("text", "value"), [("", False), ("[runtime]\n", False),
                                              ("[runtime]\nmonitor = false", False),
                                              ("[runtime]\nmonitor = true", True)])
def test_runtime_monitor_is_read(text, value):
    design = load_design_bytes(EX1.read_bytes() + b"\n" + text.encode(), "ok.toml")
    assert design.runtime_monitor is value


def test_not_toml_and_not_utf8():
    with pytest.raises(DesignError, match="not valid TOML"):
        load_design_bytes(b"name = = 1", "x.toml")
    with pytest.raises(DesignError, match="UTF-8"):
        load_design_bytes(b"\xff\xfe", "x.toml")


def test_missing_file(tmp_path):
    with pytest.raises(DesignError, match="cannot be read"):
        load_design(tmp_path / "nope.toml")
