"""The expression grammar: what builds (exactly), and what is refused with which message."""

from __future__ import annotations

import re
import time

import pytest
import sympy

from mrverify.design.expr import LIMITS, ExpressionError, check_name, parse_expression
from mrverify.errors import BadInput

X = sympy.Symbol("x", real=True)
TH = sympy.Symbol("theta", real=True)
SYMS = [X, TH]
R = sympy.Rational

ACCEPTED = [
    # (text, the exact sympy expression it must build)
    ("11.5*x", R(23, 2) * X),
    ("1e-3", R(1, 1000)),
    ("1E+3 + 0.25", R(4001, 4)),
    ("1_000", sympy.Integer(1000)),
    ("0x10*x", 16 * X),
    ("-x + +theta", -X + TH),
    ("x**2/3", X**2 / 3),
    ("x**0.5", sympy.sqrt(X)),
    ("x**(1/2)", sympy.sqrt(X)),
    ("x**-2", X**-2),
    ("sqrt(4)", sympy.Integer(2)),
    ("E*pi", sympy.E * sympy.pi),
    ("abs(x) + Abs(theta)", sympy.Abs(X) + sympy.Abs(TH)),
    ("atan2(x, theta)", sympy.atan2(X, TH)),
    ("Min(x, 1) - Max(theta, 0)", sympy.Min(X, 1) - sympy.Max(TH, 0)),
    ("(cos(theta)*(11.5*x + 9.8*sin(theta)))/(cos(theta) - 24.7)",
     sympy.cos(TH) * (R(23, 2) * X + R(49, 5) * sympy.sin(TH)) / (sympy.cos(TH) - R(247, 10))),
    (7, sympy.Integer(7)),
    ("(2**64)**2", sympy.Integer(2) ** 128),
]


@pytest.mark.parametrize(("text", "expected"), ACCEPTED, ids=[str(a[0]) for a in ACCEPTED])
def test_accepted_and_exact(text, expected):
    got = parse_expression(text, SYMS)
    assert sympy.simplify(got - expected) == 0
    assert not got.atoms(sympy.Float)  # every number is an exact rational


REFUSED = [
    # (text, a fragment of the message)
    ("x.real", "attribute access"),
    ("().__class__", "attribute access"),
    ("[x, 2][1]", "subscript"),
    ("(lambda x: x)(3)", "a call of something other than a function name"),
    ("[c for c in ()]", "comprehension"),
    ("{1: 2}", "a dict"),
    ("(x, theta)", "a tuple"),
    ("x if theta else 1", "'if' expression"),
    ("x < 1", "comparison"),
    ("x and theta", "'and'/'or'"),
    ("(y := 1)", "assignment"),
    ("'a'", "non-numeric constant"),
    ("f'{x}'", "a string"),
    ("1j*x", "imaginary number"),
    ("x // 2", "FloorDiv"),
    ("x % 2", "Mod"),
    ("x @ x", "MatMult"),
    ("~x", "Invert"),
    ("not x", "Not"),
    ("sin(x=1)", "keyword argument"),
    ("sin(*[x])", "'*' argument"),
    ("sin(x, x)", "takes 1 argument(s), got 2"),
    ("eval('1')", "not an allowed function"),
    ("__import__('os')", "not an allowed function"),
    ("Symbol('y')", "not an allowed function"),
    ("Integer(1)", "not an allowed function"),
    ("sin", "without calling it"),
    ("y + x", "unknown symbol(s) 'y'"),
    ("I*x", "unknown symbol(s) 'I'"),
    ("oo", "unknown symbol(s) 'oo'"),
    ("x**x", "exponent must be a constant number"),
    ("2**10**10", "outside the limit"),
    ("x**65", "outside the limit"),
    ("x**(1/65)", "outside the limit"),
    ("((2**64)**64)**64", "bits"),
    ("1/0", "divides by zero"),
    ("0**-1", "divides by zero"),
    ("1e400", "outside the range"),
    ("5e-324", "outside the range"),
    ("1" * 41, "more than 40 characters"),
    ("sqrt(-1)", "not real"),
    ("log(-1)", "not real"),
    ("asin(2)", "not real"),
    ("", "empty string"),
    ("x +", "cannot parse"),
    ("x\x00", "cannot parse"),
    ("(" * 300 + "x" + ")" * 300, "cannot parse"),
    ("-" * 5000 + "x", "nested too deeply"),
    ("-" * 100 + "x", "nested deeper"),
    ("+".join(["x"] * 1500), "syntax nodes"),
    ("sin(" * 61 + "x" + ")" * 61, "nested deeper"),
    ("x" * (LIMITS["characters"] + 1), "the limit is"),
    (1.5, "a float"),
    (True, "got bool"),
    (float("nan"), "a float"),
    ([1], "got list"),
    (10**31, "outside the range"),
]


@pytest.mark.parametrize(("text", "message"), REFUSED, ids=[repr(r[0])[:40] for r in REFUSED])
def test_refused_with_message(text, message):
    start = time.perf_counter()
    with pytest.raises(ExpressionError, match=re.escape(message)) as info:
        parse_expression(text, SYMS)
    assert time.perf_counter() - start < 2.0
    assert isinstance(info.value, BadInput)
    assert len(str(info.value)) < 600  # user text is quoted as a bounded excerpt


@pytest.mark.parametrize(("name", "ok"), [
    ("theta", True), ("p_x", True), ("e_theta", True),
    ("E", False), ("I", False), ("pi", False), ("sin", False), ("Integer", False), ("None", False),
    ("lambda", False), ("__class__", False), ("_x", False), ("oo", False), ("Symbol", False),
    ("1x", False), ("a-b", False),
])
def test_check_name(name, ok):
    assert (check_name(name) is None) is ok


def test_toml_float_keeps_its_decimal():
    from mrverify.design.reader import parse_toml

    data = parse_toml("g = [0.1, 1e-3, 2.5e40]")
    assert parse_expression(data["g"][0], SYMS) == R(1, 10)
    assert parse_expression(data["g"][1], SYMS) == R(1, 1000)
    with pytest.raises(ExpressionError, match="outside the range"):
        parse_expression(data["g"][2], SYMS)
