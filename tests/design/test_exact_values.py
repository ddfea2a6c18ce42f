"""Design.exact (the file's numbers exactly), exact expressions and the exact decisions of the loader."""

from __future__ import annotations

import dataclasses
from fractions import Fraction as F
from pathlib import Path

import numpy as np
import pytest
import sympy

from mrverify.design import load_design, load_design_bytes
from mrverify.design.exact import inverse_pd, is_psd, is_symmetric
from mrverify.design.smooth import singularity_at

ROOT = Path(__file__).resolve().parents[2]
EX1 = ROOT / "examples" / "segway" / "example1.toml"
PUB1 = ROOT / "examples" / "segway" / "published-code" / "example1.toml"


def test_exact_holds_the_decimals_as_written():
    d = load_design(EX1)
    ex = d.exact
    assert ex["timing.planner_period"] == F(1, 2)
    assert ex["timing.low_level_period"] == F(1, 1000)
    assert ex["planner.Q"] == (F(0), F(1, 1000), F(1, 1000), F(1, 100))
    assert ex["planner.horizon"] == F(10) and isinstance(ex["planner.horizon"], F)
    assert ex["planner.K.gain"] == ((F(0), F(-73989, 10000), F(-10435, 1000), F(-37039, 10000)),)
    assert ex["sets.V.lower"] == (F(-20),)
    assert ex["sets.S_e.ellipsoid.semi_axes"] == (F(1, 5), F(1, 10), F(1, 20), F(1, 100))
    assert ex["verification.domain.upper"][2] == F(39, 50)
    assert ex["planning_model.linearize_at.x"] == (F(0),) * 4
    assert "system.f" not in ex and "name" not in ex  # strings are not numbers
    assert F(0.1) != F(1, 10)  # what a float would have given instead


def test_exact_is_read_only_and_outside_equality():
    d = load_design(EX1)
    with pytest.raises(TypeError):
        d.exact["planner.horizon"] = F(3)  # type: ignore[index]
    fields = {f.name: f for f in dataclasses.fields(d)}
    assert fields["exact"].compare is False and fields["h_x_affine"].compare is False


def test_exact_Q_e_from_semi_axes():
    d = load_design(PUB1)
    diag = (F(25), F(100), F(10000), F(100))  # semi-axes 0.2, 0.1, 0.01, 0.1
    assert d.S_e.Q_e_exact == tuple(tuple(diag[i] if i == j else F(0) for j in range(4)) for i in range(4))
    assert F(1 / 0.1**2) != 100  # the float Q_e is not the decimal one


def test_infinite_bounds_stay_floats():
    text = EX1.read_text().replace('X_d = "unbounded"', "X_d = { bounds = { theta = [-inf, 0.78] } }")
    d = load_design_bytes(text.encode(), "t.toml")
    assert d.exact["sets.X_d.bounds.theta"] == (float("-inf"), F(39, 50))


def test_expressions_are_exact_rationals():
    d = load_design(EX1)
    numbers = set().union(*(e.atoms(sympy.Number) for e in list(d.f) + list(d.g)))
    assert numbers and all(isinstance(x, sympy.Rational) for x in numbers)
    assert sympy.Rational(23, 2) in numbers and sympy.Rational(-247, 10) in numbers


def test_linearisation_is_exact_then_rounded_once():
    d = load_design(EX1)
    # A[1, 1] = (11.5 + 68.4) / (1 - 24.7) exactly = -799/237, rounded once to the nearest float
    assert d.A[1, 1] == float(F(-799, 237))
    assert d.B[3, 0] == float(F(479, 237) * -1)


def test_h_x_affine_is_exact():
    text = EX1.read_text().replace('U = "unbounded"', 'U = "unbounded"\nh_x = "0.78 - 0.1*theta + 2*omega"')
    d = load_design_bytes(text.encode(), "t.toml")
    assert d.h_x_affine == ((F(0), F(0), F(-1, 10), F(2)), F(39, 50))
    text = EX1.read_text().replace('U = "unbounded"', 'U = "unbounded"\nh_x = "0.78**2 - theta**2"')
    assert load_design_bytes(text.encode(), "t.toml").h_x_affine is None


def test_given_outer_box_equal_to_the_ellipsoid_bounds_is_accepted_exactly():
    # 0.01 as a float: 1/(0.01)^2 is not 10000 in binary; in the file's decimals the box touches S_e
    d = load_design(PUB1)
    assert d.S_e_outer.kind == "given"
    np.testing.assert_array_equal(d.S_e_outer.given.b, [0.2, 0.2, 0.1, 0.1, 0.01, 0.01, 0.1, 0.1])


@pytest.mark.parametrize(("M", "sym", "psd", "pd"), [
    ([[1, 0], [0, 1]], True, True, True),
    ([[1, 1], [1, 1]], True, True, False),
    ([[0, 0], [0, 0]], True, True, False),
    ([[0, 1], [1, 0]], True, False, False),
    ([[1, 2], [2, 1]], True, False, False),
    ([[0, 0], [0, -1]], True, False, False),
    ([[2, -1, 0], [-1, 2, -1], [0, -1, 2]], True, True, True),
    ([[1, 2], [0, 1]], False, None, None),
    ([[F(1, 10**12), 0], [0, F(1, 10**12)]], True, True, True),
])
def test_exact_definiteness(M, sym, psd, pd):
    M = [[F(x) for x in row] for row in M]
    assert is_symmetric(M) is sym
    if sym:
        assert is_psd(M) is psd
        assert (inverse_pd(M) is not None) is pd


def test_inverse_pd_is_the_inverse():
    M = [[F(4), F(1)], [F(1), F(3)]]
    inv = inverse_pd(M)
    prod = [[sum(M[i][k] * inv[k][j] for k in range(2)) for j in range(2)] for i in range(2)]
    assert prod == [[1, 0], [0, 1]]


TH = sympy.Symbol("theta", real=True)
Z = {TH: sympy.Integer(0)}


@pytest.mark.parametrize(("expr", "fragment"), [
    (sympy.cos(TH), None),
    (sympy.sqrt(TH + 1), None),
    (sympy.Abs(TH - 1), None),
    (sympy.sin(TH) / TH, "divides by theta = 0"),
    (sympy.sqrt(TH), "needs theta > 0"),
    (sympy.log(TH), "needs theta > 0"),
    (sympy.sign(TH), "not differentiable"),
    (sympy.Abs(TH), "not differentiable"),
    (sympy.Max(TH, 0), "not differentiable"),
    (sympy.tan(TH + sympy.pi / 2), "has a pole"),
    (sympy.asin(TH + 1), "needs -1 <"),
    (sympy.atan2(TH, TH - 1), "not differentiable"),
    (sympy.exp(1 / TH), "divides by theta = 0"),
])
def test_singularity_at(expr, fragment):
    why = singularity_at(expr, Z)
    if fragment is None:
        assert why is None
    else:
        assert why is not None and fragment in why
