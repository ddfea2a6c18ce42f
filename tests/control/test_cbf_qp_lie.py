"""The QP rows' Lie derivatives against finite differences of h_e, h_x and V along the flow."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import sympy

from mrverify.control.low_level.cbf_qp import CbfQp
from mrverify.control.low_level.lie import derive_rows, lie_derivative
from mrverify.design import load_design, load_design_bytes
from mrverify.loop.barriers import h_e_function, h_x_function
from mrverify.loop.integrate import compile_rhs

SEGWAY = Path(__file__).resolve().parents[2] / "examples" / "segway"
TEXT = (SEGWAY / "example1.toml").read_text().replace(
    'V = { lower = [-20.0], upper = [20.0] }',
    'V = { lower = [-20.0], upper = [20.0] }\nh_x = "0.78**2 - theta**2 - 0.01*omega**2 + 0.1*sin(v_x)"')
DESIGNS = [load_design(SEGWAY / "example1.toml"),
           load_design(SEGWAY / "published-code" / "example2.toml"),
           load_design_bytes(TEXT.encode(), "<with h_x>")]


def central_difference(fn, start, direction, eps=1e-6):
    """d/ds fn(start + s direction) at s = 0."""
    return (fn(start + eps * direction) - fn(start - eps * direction)) / (2 * eps)


def check_point(design, qp, rng):
    rhs = compile_rhs(design)
    h_e, h_x = h_e_function(design), h_x_function(design)
    Qv, ll = design.low_level.Q_v, design.low_level
    x = rng.uniform(design.domain_lower, design.domain_upper)
    xbar = x - rng.normal(size=4) * [0.1, 0.05, 0.02, 0.005]
    v = rng.uniform(-20, 20, size=1)
    u = rng.normal(size=1) * 3
    xdot = np.array(rhs(*x, *(u + v)))
    edot = xdot - (design.A @ xbar + design.B @ v)         # e = x - x_bar along the flow
    e = x - xbar
    qd = qp.data(x, xbar, v)
    # h_e row: a.u <= b with a = -L_g h_e and b = L_f h_e + alpha_e h_e
    i = qd.names.index("h_e")
    hdot = qd.b_hard[i] - qd.A_hard[i] @ u - ll.alpha_e * qd.h_e
    assert hdot == pytest.approx(central_difference(lambda p: h_e(p[None, :])[0], e, edot),
                                 rel=1e-6, abs=1e-5)
    assert qd.h_e == pytest.approx(h_e(e[None, :])[0], abs=1e-12)
    # CLF row: a_V.u - gamma <= b_V with a_V = L_g V and b_V = -c2 V - L_f V
    assert qd.V == pytest.approx(e @ Qv @ e, rel=1e-12)
    Vdot = -ll.c2 * qd.V - qd.b_V + qd.a_V @ u
    assert Vdot == pytest.approx(central_difference(lambda p: float(p @ Qv @ p), e, edot),
                                 rel=1e-6, abs=1e-5)
    if h_x is not None:
        j = qd.names.index("h_x")
        hxdot = qd.b_hard[j] - qd.A_hard[j] @ u - ll.alpha_x * qd.h_x
        assert hxdot == pytest.approx(central_difference(lambda p: h_x(p[None, :])[0], x, xdot),
                                      rel=1e-6, abs=1e-5)


@pytest.mark.parametrize("design", DESIGNS, ids=["example1", "published-example2", "example1+h_x"])
def test_rows_match_finite_differences(design):
    qp = CbfQp.from_design(design)
    rng = np.random.default_rng(1)
    for _ in range(25):
        check_point(design, qp, rng)


def test_rows_do_not_depend_on_u_through_x_bar():
    """u enters x_dot only: the h_e row's coefficient is -dh_e/de . g(x), not involving B."""
    design = DESIGNS[0]
    rows = derive_rows(design)
    x = sympy.Matrix(rows.x)
    xbar = sympy.Matrix(rows.xbar)
    e = x - xbar
    expected = -(sympy.Matrix([design.S_e.h_e]).jacobian(
        sympy.Matrix([sympy.Symbol(f"e_{s}", real=True) for s in design.states])))
    expected = (expected.subs(dict(zip([sympy.Symbol(f"e_{s}", real=True) for s in design.states],
                                       list(e), strict=True))) * design.g)[0, 0]
    assert sympy.simplify(rows.hard_a[0][0] - expected) == 0


def test_lie_derivative_known_answer():
    a, b = sympy.symbols("a b")
    assert sympy.expand(lie_derivative(a**2 * b, [a, b], sympy.Matrix([1, a]))) == 2 * a * b + a**3
    with pytest.raises(ValueError, match="field must have 2 rows"):
        lie_derivative(a, [a, b], sympy.Matrix([1]))
