"""[system.parameters] and the new [uncertainty] keys: exact nominal substitution, bad input."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import pytest
import sympy

from mrverify.cli import main
from mrverify.design import load_design
from mrverify.design.uncertainty import uncertainty_of

ROOT = Path(__file__).resolve().parents[2]
LAG = ROOT / "examples" / "uncertainty" / "first-order-lag.toml"
SCALAR = ROOT / "examples" / "scalar" / "scalar.toml"


def test_nominal_design_is_the_design_without_parameters():
    lag, scalar = load_design(LAG), load_design(SCALAR)
    assert lag.f == scalar.f and lag.g == scalar.g          # -x and 1, exactly
    assert lag.parameters.names == ("tau", "k")
    assert lag.parameters.nominal == (Fraction(1), Fraction(1))
    tau, k, x = sympy.symbols("tau k x", real=True)
    assert lag.parameters.f == sympy.Matrix([-x / tau]) and lag.parameters.g == sympy.Matrix([[k / tau]])
    assert scalar.parameters is None
    unc = uncertainty_of(lag)
    assert unc.parameters == (("tau", 0.9, 1.1), ("k", 0.9, 1.1))
    assert unc.sensor_noise == ((-0.001,), (0.001,)) and unc.low_level_jitter == 0.0001
    assert load_design_text(LAG.read_text()).to_toml() == lag.to_toml()   # round trip


def load_design_text(text: str):
    from mrverify.design import load_design_bytes

    return load_design_bytes(text.encode(), "<text>")


def test_nominal_values_are_exact_rationals(tmp_path):
    text = LAG.read_text().replace("tau = 1.0\nk = 1.0", "tau = 0.3\nk = 1.0")
    d = load_design_text(text)
    assert d.f[0] == sympy.Rational(-10, 3) * sympy.Symbol("x", real=True)
    assert d.parameters.value("tau") == Fraction(3, 10)
    assert uncertainty_of(d).parameters[0] == ("tau", 0.27, 0.33)


def _cut(text: str) -> str:
    return text[:text.index("\n[uncertainty]\n") + 1]


BASE = _cut(LAG.read_text())
PARAMS = "[system.parameters]\ntau = 1.0\nk = 1.0\n"


@pytest.mark.parametrize("params, tail, key", [
    ('tau = "one"\nk = 1.0', "", "system.parameters.tau"),
    ("tau = 1.0\nk = 1.0\nx = 2.0", "", "system.parameters.x"),
    ("tau = 1.0\nk = 1.0\nw = 2.0", "", "system.parameters.w"),
    ("tau = 1.0\nk = 1.0\npi = 3.0", "", "system.parameters.pi"),
    ("tau = 1.0\nk = 1.0\nsin = 3.0", "", "system.parameters.sin"),
    ("tau = 1.0\nk = 1.0\n_a = 3.0", "", "system.parameters._a"),
    ('tau = 1.0\nk = 1.0\n"a b" = 3.0', "", "system.parameters.a b"),
    ("tau = 1.0\nk = 1.0\nbig = 1e13", "", "system.parameters.big"),
    ("tau = 0.0\nk = 1.0", "", "system.f"),
    ("tau = 1.0", "", "system.g"),
    ("tau = 1.0\nk = 1.0\n" + "\n".join(f"p{i} = 1.0" for i in range(31)), "", "system.parameters.tau"),
    ("tau = 1.0\nk = 1.0", "[uncertainty.parameters]\nzz = { relative = 0.1 }", "uncertainty.parameters.zz"),
    ("tau = 1.0\nk = 1.0", "[uncertainty.parameters]\ntau = 0.1", "uncertainty.parameters.tau"),
    ("tau = 1.0\nk = 1.0", "[uncertainty.parameters]\ntau = { relative = -0.1 }", "uncertainty.parameters.tau.relative"),
    ("tau = 1.0\nk = 1.0", "[uncertainty.parameters]\ntau = { relative = 0.1, lower = 0.5 }",
     "uncertainty.parameters.tau.relative"),
    ("tau = 1.0\nk = 1.0", "[uncertainty.parameters]\ntau = { lower = 2.0, upper = 1.0 }", "uncertainty.parameters.tau.lower"),
    ("tau = 1.0\nk = 1.0", "[uncertainty.parameters]\ntau = { lower = 0.5 }", "uncertainty.parameters.tau.upper"),
    ("tau = 1.0\nk = 1.0", "[uncertainty.parameters]\ntau = { rel = 0.1 }", "uncertainty.parameters.tau.lower"),
    ("tau = 1.0\nk = 1.0", "[uncertainty.parameters]\ntau = { lower = 0.5, upper = 2.0, x = 1 }",
     "uncertainty.parameters.tau.x"),
    ("tau = 1.0\nk = 1.0", "[uncertainty]\nsensor_noise = { lower = [-1.0, -1.0], upper = [1.0, 1.0] }",
     "uncertainty.sensor_noise.lower"),
    ("tau = 1.0\nk = 1.0", "[uncertainty]\nsensor_noise = { lower = [1.0], upper = [-1.0] }",
     "uncertainty.sensor_noise.lower"),
    ("tau = 1.0\nk = 1.0", "[uncertainty]\nsensor_noise = { lower = [-1.0] }", "uncertainty.sensor_noise.upper"),
    ("tau = 1.0\nk = 1.0", "[uncertainty]\nsensor_noise = { lower = [-1.0], upper = [1.0], seed = 1 }",
     "uncertainty.sensor_noise.seed"),
    ("tau = 1.0\nk = 1.0", "[uncertainty]\nlow_level_jitter = -0.0001", "uncertainty.low_level_jitter"),
    ("tau = 1.0\nk = 1.0", "[uncertainty]\nlow_level_jitter = 0.0005", "uncertainty.low_level_jitter"),
    ("tau = 1.0\nk = 1.0", '[uncertainty]\nlow_level_jitter = "0.0001"', "uncertainty.low_level_jitter"),
    ("tau = 1.0\nk = 1.0", "[uncertainty]\nnoise = { lower = [-1.0], upper = [1.0] }", "uncertainty.noise"),
])
def test_bad_parameters_and_uncertainty_exit_2_naming_file_and_key(tmp_path, capsys, params, tail, key):
    path = tmp_path / "bad.toml"
    path.write_text(BASE.replace(PARAMS, "[system.parameters]\n" + params + "\n") + "\n" + tail + "\n")
    assert main(["sets", str(path)]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and f"key '{key}'" in err, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_uncertainty_parameters_need_system_parameters(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(SCALAR.read_text() + "\n[uncertainty.parameters]\ntau = { relative = 0.1 }\n")
    assert main(["sets", str(path)]) == 2
    err = capsys.readouterr().err
    assert "key 'uncertainty.parameters.tau'" in err and "none declared" in err


def test_unknown_symbol_is_still_an_error_without_the_parameter(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(BASE.replace(PARAMS, "[system.parameters]\ntau = 1.0\n"))
    assert main(["sets", str(path)]) == 2
    assert "key 'system.g'" in capsys.readouterr().err
