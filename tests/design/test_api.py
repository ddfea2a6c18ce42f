"""The Python API for designs: TOML round trip, equal designs, the loader's errors."""

from __future__ import annotations

import copy
import tomllib
from decimal import Decimal
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import sympy

from mrverify.design import (
    DesignError,
    design_from_tables,
    design_from_toml,
    designs_equal,
    load_design,
    load_design_bytes,
    make_design,
)
from mrverify.design.toml_text import exact_decimal
from mrverify.sets import Ellipsoid, Polytope

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "examples").rglob("*.toml")) + [ROOT / "mrverify" / "data" / "segway-example1.toml"]
DI = ROOT / "examples" / "double-integrator" / "double-integrator.toml"


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: str(p.relative_to(ROOT)))
def test_to_toml_loads_back_to_an_equal_design(path):
    design = load_design(path)
    text = design.to_toml()
    again = design_from_toml(text)
    assert designs_equal(design, again)
    assert dict(again.exact) == dict(design.exact)
    assert again.to_toml() == text                     # canonical: a fixed point


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: str(p.relative_to(ROOT)))
def test_tables_in_python_give_the_file_design(path):
    """The file's tables as plain Python values (Decimal numbers, lists) through the API."""
    tables = tomllib.loads(path.read_text(), parse_float=Decimal)
    assert designs_equal(design_from_tables(tables), load_design(path))


def test_python_floats_are_their_repr():
    """A float is the decimal its repr shows (what was typed): the file's design for DI."""
    assert designs_equal(design_from_tables(tomllib.loads(DI.read_text())), load_design(DI))


def _mutated(key: str, value):
    tables = tomllib.loads(DI.read_text())
    *head, last = key.split(".")
    t = tables
    for k in head:
        t = t[k]
    t[last] = value
    return tables


@pytest.mark.parametrize("key, value", [
    ("planner.horizon", 9),
    ("planner.Q", [1.0, 0.2]),
    ("sets.V", {"lower": [-3.0], "upper": [2.5]}),
    ("system.f", ["v", "0*p"]),                      # same function, different expression? no: 0*p = 0
    ("planner.K", {"gain": [[-1.0, -1.5]], "convention": "minus"}),
])
def test_designs_equal_sees_a_change(key, value):
    base = design_from_tables(tomllib.loads(DI.read_text()))
    other = design_from_tables(_mutated(key, value))
    if key == "system.f":
        assert designs_equal(base, other)            # parsed to the same exact expression
    else:
        assert not designs_equal(base, other)


def test_designs_equal_compares_exact_decimals():
    """0.1 and 0.10000000000000001 are the same float but not the same number."""
    base = design_from_tables(tomllib.loads(DI.read_text()))
    text = DI.read_text().replace("c1 = 0.01", "c1 = 0.010000000000000000001")
    other = load_design_bytes(text.encode(), "x.toml")
    assert other.low_level.c1 == base.low_level.c1
    assert not designs_equal(base, other)
    assert other.exact["low_level.c1"] == Fraction("0.010000000000000000001")
    assert design_from_toml(other.to_toml()).exact["low_level.c1"] == Fraction("0.010000000000000000001")


class StateSpace:
    """Stands in for python-control's StateSpace (A, B, C, D, dt); not installed here."""

    def __init__(self, A, B, dt=0):
        self.A, self.B, self.dt = np.asarray(A), np.asarray(B), dt
        self.C, self.D = np.eye(len(A)), np.zeros((len(A), self.B.shape[1]))


def _python_double_integrator(**over):
    p, v = sympy.symbols("p v", real=True)
    parts = dict(
        name="di-python", states=["p", "v"], inputs=["w"],
        f=sympy.Matrix([v, 0]), g=sympy.Matrix([[0], [1]]),
        planning_model=StateSpace([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]]),
        timing={"planner_period": Fraction(1, 2), "low_level_period": 0.001},
        sets={"X_c": Polytope.from_box(lower=[-6.0, -3.0], upper=[6.0, 3.0]),
              "X_d": Polytope(np.vstack([np.eye(2), -np.eye(2)]), [5.0, 2.0, 5.0, 2.0]),
              "U": "unbounded", "V": {"lower": [-3.0], "upper": [3.0]},
              "h_x": 5 - p,
              "S_e": Ellipsoid(np.diag([400.0, 100.0])), "S_e_outer": {"kind": "box"}},
        planner={"horizon": 8, "Q": np.array([1.0, 0.1]), "R": [0.1], "Q_F": [10.0, 1.0],
                 "goal": np.zeros(2), "K": {"gain": np.array([[-1.0, -1.5]]), "convention": "plus"}},
        low_level={"c1": 0.01, "c2": 10.0, "Q_v": [10.0, 10.0], "alpha_x": 10.0, "alpha_e": 10.0},
        simulation={"initial_state": [2.0, 0.0], "duration": 10.0},
        verification={"domain": {"lower": [-6.0, -3.0], "upper": [6.0, 3.0]}},
    )
    parts.update(over)
    return parts


def test_python_objects_become_the_design():
    design = make_design(**_python_double_integrator())
    p, v = sympy.symbols("p v", real=True)
    assert design.f == sympy.Matrix([v, 0]) and design.g == sympy.Matrix([[0], [1]])
    np.testing.assert_array_equal(design.A, [[0.0, 1.0], [0.0, 0.0]])
    np.testing.assert_array_equal(design.S_e.Q_e, np.diag([400.0, 100.0]))
    assert design.exact["timing.planner_period"] == Fraction(1, 2)
    assert design.h_x_affine == ((Fraction(-1), Fraction(0)), Fraction(5))
    assert design.X_d.A.shape == (4, 2) and design.X_c.A.shape[0] == 4
    again = design_from_toml(design.to_toml())
    assert designs_equal(design, again)


def test_python_design_and_file_design_with_the_same_tables_are_equal():
    parts = _python_double_integrator(planning_model=(np.array([[0.0, 1.0], [0.0, 0.0]]), [[0.0], [1.0]]))
    via_api = make_design(**parts)
    via_file = load_design_bytes(via_api.to_toml().encode(), "di-python.toml")
    assert designs_equal(via_api, via_file)


_BAD = [
    # (key, python value, text replacement in the TOML file: (old, new))
    ("planner.horizon", 0, ("horizon = 8", "horizon = 0")),
    ("planner.horizn", 8, ("horizon = 8", "horizon = 8\nhorizn = 8")),
    ("planner.Q", [[1.0, 2.0], [2.0, 1.0]], ("Q = [1.0, 0.1]", "Q = [[1.0, 2.0], [2.0, 1.0]]")),
    ("system.f", ["v", "q"], ('f = ["v", "0"]', 'f = ["v", "q"]')),
    ("system.f", ["v", "p.__class__"], ('f = ["v", "0"]', 'f = ["v", "p.__class__"]')),
    ("timing.planner_period", 0.5005, ("planner_period = 0.5", "planner_period = 0.5005")),
    ("sets.V", {"lower": [3.0], "upper": [-3.0]},
     ("V = { lower = [-3.0], upper = [3.0] }", "V = { lower = [3.0], upper = [-3.0] }")),
    ("simulation.initial_state", [2.0], ("initial_state = [2.0, 0.0]", "initial_state = [2.0]")),
    ("low_level.c1", -0.01, ("c1 = 0.01", "c1 = -0.01")),
]


@pytest.mark.parametrize("key, value, edit", _BAD, ids=[f"{k}={v}" for k, v, _ in _BAD])
def test_same_bad_input_same_message(key, value, edit):
    text = DI.read_text()
    assert edit[0] in text
    with pytest.raises(DesignError) as from_file:
        load_design_bytes(text.replace(edit[0], edit[1], 1).encode(), "di.toml")
    tables = _mutated(key, value)
    with pytest.raises(DesignError) as from_api:
        design_from_tables(copy.deepcopy(tables), label="di.toml")
    assert str(from_api.value) == str(from_file.value)
    assert from_api.value.key == from_file.value.key


@pytest.mark.parametrize("over, key, match", [
    ({"planning_model": StateSpace([[1.0]], [[1.0]], dt=0.1)}, "planning_model", "continuous-time"),
    ({"planning_model": "A"}, "planning_model", "expected (A, B)"),
    ({"sets": {**_python_double_integrator()["sets"], "S_e": Ellipsoid(np.eye(2), [0.1, 0.0])}},
     "sets.S_e", "centred at the origin"),
    ({"timing": {"planner_period": Fraction(1, 3), "low_level_period": 0.001}},
     "timing.planner_period", "no finite decimal expansion"),
    ({"low_level": {"c1": object()}}, "low_level.c1", "got a object"),
])
def test_python_only_bad_input_names_the_key(over, key, match):
    with pytest.raises(DesignError) as err:
        make_design(**_python_double_integrator(**over))
    assert err.value.key == key and match in str(err.value)


@pytest.mark.parametrize("q, text", [(Fraction(23, 2), "11.5"), (Fraction(-1, 1000), "-0.001"),
                                     (Fraction(3), "3.0"), (Fraction(1, 2**30), "9.31322574615478515625e-10"),
                                     (Fraction(1, 1024), "0.0009765625")])
def test_exact_decimal(q, text):
    assert exact_decimal(q) == text and Fraction(text) == q


def test_readme_python_api_example_runs():
    import re

    section = (ROOT / "docs" / "python-api.md").read_text()
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    scope: dict = {}
    exec(compile(code, "python-api.md", "exec"), scope)   # noqa: S102 (our own docs)
    assert scope["design"].exact["planner.Q"] == (1, Fraction(1, 10))


def test_python_control_state_space():
    control = pytest.importorskip("control")
    plant = control.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], np.eye(2), np.zeros((2, 1)))
    design = make_design(**_python_double_integrator(planning_model=plant))
    np.testing.assert_array_equal(design.A, [[0.0, 1.0], [0.0, 0.0]])
    np.testing.assert_array_equal(design.B, [[0.0], [1.0]])
    with pytest.raises(DesignError) as err:
        make_design(**_python_double_integrator(planning_model=control.c2d(plant, 0.5)))
    assert err.value.key == "planning_model" and "dt = 0.5" in str(err.value)
