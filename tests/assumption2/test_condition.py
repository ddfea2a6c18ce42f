"""The condition derived from the design: the QP's own rows, exact, with unused variables dropped."""

from __future__ import annotations

import numpy as np
import pytest
import sympy

from mrverify.certify.assumption2.condition import derive_condition, rationalize
from mrverify.control.low_level.cbf_qp import CbfQp
from mrverify.design import load_design

from .conftest import DESIGNS


def _rows_at(cond, x, e, v, states, inputs):
    sub = {}
    for name, s in zip(cond.names, cond.symbols, strict=True):
        kind, _, base = name.partition("_")
        src = {"x": dict(zip(states, x, strict=True)), "e": dict(zip(states, e, strict=True)),
               "v": dict(zip(inputs, v, strict=True))}[kind]
        sub[s] = src[base]
    return [(float(r.a[0].xreplace(sub)), float(r.psi.xreplace(sub))) for r in cond.rows]


@pytest.mark.parametrize("path", ["segway/example1.toml", "segway/example2.toml",
                                  "segway/published-code/example1.toml", "assumption2/di-positive.toml"])
def test_rows_are_the_qp_rows(path):
    """psi + a u >= 0 is the QP's hard row -a_hard u <= b_hard at random points (float check)."""
    design = load_design(DESIGNS.parent / path)
    cond = derive_condition(design)
    qp = CbfQp.from_design(design)
    rng = np.random.default_rng(1)
    for _ in range(20):
        x = rng.uniform(design.domain_lower, design.domain_upper)
        e = rng.uniform(-0.01, 0.01, design.n)
        v = rng.uniform(-1, 1, design.d)
        data = qp.data(x, x - e, v)
        ours = _rows_at(cond, x, e, v, design.states, design.inputs)
        for (a, psi), a_h, b_h in zip(ours, data.A_hard[:, 0], data.b_hard, strict=True):
            assert a == pytest.approx(-a_h, rel=1e-9, abs=1e-9)
            assert psi == pytest.approx(b_h, rel=1e-9, abs=1e-7)


def test_segway_drops_position_and_keeps_eight_variables(ex1):
    cond = derive_condition(ex1)
    assert cond.dropped == ("x_p_x",)
    assert cond.names == ("x_v_x", "x_theta", "x_omega", "e_p_x", "e_v_x", "e_theta", "e_omega", "v_w")
    assert cond.lower[1] == -cond.upper[1] == sympy.Rational(-39, 50)   # theta's 0.78, exactly
    assert cond.u_unbounded


def test_double_integrator_reduces_to_the_issue_formula():
    """On a = 0 (e_v = -(b/c) e_p): psi = 2 (b/c)(a - b^2/c) e_p^2 + alpha h_e, symbolically."""
    for name, (a, b, c) in {"di-positive": (4, 1, 2), "di-negative": (4, -1, 2), "di-zero": (4, 0, 2)}.items():
        cond = derive_condition(load_design(DESIGNS / f"{name}.toml"))
        assert cond.names == ("e_p", "e_v") and set(cond.dropped) == {"x_p", "x_v", "v_w"}
        ep, ev = cond.symbols
        row = cond.rows[0]
        assert sympy.expand(row.a[0] - (-2 * (b * ep + c * ev))) == 0
        on = {ev: -sympy.Rational(b, c) * ep}
        expected = 2 * sympy.Rational(b, c) * (a - sympy.Rational(b * b, c)) * ep**2 + cond.h_e.xreplace(on)
        assert sympy.expand(row.psi.xreplace(on) - expected) == 0


def test_error_box_is_outward_and_rational():
    cond = derive_condition(load_design(DESIGNS / "di-positive.toml"))
    # Q_e = [[4, 1], [1, 2]]: Q^-1 = [[2, -1], [-1, 4]] / 7, half widths sqrt(2/7), sqrt(4/7)
    for hi, sq in zip(cond.upper, (sympy.Rational(2, 7), sympy.Rational(4, 7)), strict=True):
        assert hi * hi >= sq and hi * hi - sq < sympy.Rational(1, 10**5)


def test_rationalize_uses_the_decimal_text():
    assert rationalize(sympy.Float(9.8)) == sympy.Rational(49, 5)
    assert rationalize(sympy.Float(0.78)) == sympy.Rational(39, 50)
