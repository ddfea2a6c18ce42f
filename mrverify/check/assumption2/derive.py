"""Checker: Assumption 2's rows re-derived from the design, on the checker's own.

Nothing here comes from the generator. From the design's f, g, planning model,
barriers and gains, the CBF rows of the CLF-CBF QP are written in the variables
(x, e = x - x_bar, v) as ``psi + a u >= 0``:

    h_e row:  a = dh_e/de . g(x)
              psi = dh_e/de . (f(x) + g(x) v - A (x - e) - B v) + alpha_e h_e(e)
    h_x row:  a = dh_x/dx . g(x),  psi = dh_x/dx . (f(x) + g(x) v) + alpha_x h_x(x)

Every number is read exactly: f, g, h_x and h_e are the design's sympy expressions
(exact rationals for the file's decimals; a float in them is refused), and A, B, U,
V, the verification domain, alpha_e, alpha_x and the low-level period come from
``Design.exact`` through :mod:`mrverify.check.design_data` (A, B re-linearised exactly
at ``planning_model.linearize_at``). A missing exact value raises ``ValueError``: the
checker then does not derive, and never falls back to the loaded floats.

The checker evaluates leaves and witnesses against these expressions only; the
certificate's own text of the condition is never parsed (it is compared as
text and a difference is reported).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import sympy

from mrverify.check._exact import CheckFailure
from mrverify.check.design_data import exact_number, exact_set, planning_model

__all__ = ["Derived", "derive"]


def _exact_expr(expr, what: str):
    """The design's expression, which must hold exact numbers only (no float atoms)."""
    expr = sympy.sympify(expr)
    if expr.atoms(sympy.Float):
        raise ValueError(f"{what} holds a floating-point number; the checker reads exact "
                         "rationals only")
    return expr


def _sq(q: Fraction) -> sympy.Rational:
    return sympy.Rational(q.numerator, q.denominator)


def _fr(value) -> Fraction:
    value = sympy.sympify(value)
    if not value.is_Rational:
        raise ValueError(f"{str(value)[:40]} is not rational")
    return Fraction(int(value.p), int(value.q))


@dataclass(frozen=True)
class Derived:
    """The checker's own reading of the condition (see the module docstring)."""

    names: tuple[str, ...]
    symbols: tuple[sympy.Symbol, ...]
    lower: tuple[Fraction | None, ...]
    upper: tuple[Fraction | None, ...]
    half_sq: tuple[Fraction | None, ...]
    row_names: tuple[str, ...]
    row_a: tuple[sympy.Expr, ...]
    row_psi: tuple[sympy.Expr, ...]
    h_e: sympy.Expr
    h_x: sympy.Expr | None
    u_lower: Fraction | None
    u_upper: Fraction | None
    q_e: sympy.Matrix
    flow: dict
    domain: dict
    #: ``timing.low_level_period``, exactly as written.
    low_level_period: Fraction | None = None


def _bounds(rows, rhs, k):
    """Per-coordinate [lo, hi] of an axis-aligned box given by exact rows (None: unbounded)."""
    lo: list = [None] * k
    hi: list = [None] * k
    for row, b in zip(rows, rhs, strict=True):
        idx = [i for i, c in enumerate(row) if c != 0]
        if len(idx) != 1:
            raise ValueError("a set that is not an axis-aligned box")
        i = idx[0]
        val = Fraction(b) / Fraction(row[i])
        if row[i] > 0:
            hi[i] = val if hi[i] is None else min(hi[i], val)
        else:
            lo[i] = val if lo[i] is None else max(lo[i], val)
    return lo, hi


def _linear_model(design):
    """A, B of the planning model, exactly (given, or the exact Jacobians at linearize_at)."""
    A, B = planning_model(design)
    return (sympy.Matrix([[_sq(v) for v in row] for row in A]),
            sympy.Matrix([[_sq(v) for v in row] for row in B]))


def _alpha(design, key: str) -> sympy.Rational:
    """``low_level.alpha_e`` / ``alpha_x`` as written; the format's default 1 when not written."""
    if f"low_level.{key}" in design.exact:
        return _sq(exact_number(design, f"low_level.{key}"))
    if not design.exact or getattr(design.low_level, key) != 1.0:
        raise CheckFailure(f"design: no exact value for key 'low_level.{key}'")
    return sympy.Integer(1)


def derive(design) -> Derived:
    """Re-derive the condition of ``design`` (one input) and its search box.

    Raises ``ValueError`` when the design is outside what the checker derives, or an exact
    value it needs is missing (see the module docstring).
    """
    try:
        return _derive(design)
    except CheckFailure as exc:
        raise ValueError(str(exc)) from None


def _derive(design) -> Derived:
    if design.S_e.kind != "ellipsoid":
        raise ValueError("S_e is not an ellipsoid")
    if design.d != 1:
        raise ValueError("the checker's Assumption 2 core handles one input")
    xs = [sympy.Symbol("x_" + s, real=True) for s in design.states]
    es = [sympy.Symbol("e_" + s, real=True) for s in design.states]
    vs = [sympy.Symbol("v_" + s, real=True) for s in design.inputs]
    to_x = {sympy.Symbol(s, real=True): xi for s, xi in zip(design.states, xs, strict=True)}
    to_e = {sympy.Symbol("e_" + s, real=True): ei for s, ei in zip(design.states, es, strict=True)}
    f = _exact_expr(design.f, "system.f").xreplace(to_x)
    g = _exact_expr(design.g, "system.g").xreplace(to_x)
    A, B = _linear_model(design)
    h_e = sympy.expand(_exact_expr(design.S_e.h_e, "sets.S_e").xreplace(to_e))
    q_e = sympy.Matrix(len(es), len(es), lambda i, j: -sympy.diff(h_e, es[i], es[j]) / 2)
    quad = sympy.expand((sympy.Matrix(es).T * q_e * sympy.Matrix(es))[0, 0])
    if sympy.expand(h_e - 1 + quad) != 0:
        raise ValueError("h_e is not 1 - e' Q_e e")
    w = sympy.Matrix(vs)
    e_dot = f + g * w - A * (sympy.Matrix(xs) - sympy.Matrix(es)) - B * w
    alpha_e = _alpha(design, "alpha_e")
    names, a_list, psi_list = [], [], []
    h_x = None
    if design.h_x is not None:
        h_x = sympy.expand(_exact_expr(design.h_x, "sets.h_x").xreplace(to_x))
        dx = [sympy.diff(h_x, s) for s in xs]
        a_list.append(sympy.expand(sum(dx[i] * g[i, 0] for i in range(len(xs)))))
        x_dot = f + g * w
        psi_list.append(sympy.expand(sum(dx[i] * x_dot[i, 0] for i in range(len(xs)))
                                     + _alpha(design, "alpha_x") * h_x))
        names.append("h_x")
    de = [sympy.diff(h_e, s) for s in es]
    a_list.append(sympy.expand(sum(de[i] * g[i, 0] for i in range(len(es)))))
    psi_list.append(sympy.expand(sum(de[i] * e_dot[i, 0] for i in range(len(es))) + alpha_e * h_e))
    names.append("h_e")
    free = set(h_e.free_symbols)
    for ex in a_list + psi_list + ([h_x] if h_x is not None else []):
        free |= ex.free_symbols
    inv = q_e.inv()
    vlo, vhi = _bounds(*exact_set(design, "sets.V"), design.d)
    ulo, uhi = _bounds(*exact_set(design, "sets.U"), design.d)
    dom_lo = exact_number(design, "verification.domain.lower")
    dom_hi = exact_number(design, "verification.domain.upper")
    if len(dom_lo) != design.n or len(dom_hi) != design.n:
        raise ValueError("verification.domain: expected one bound per state")
    keep_names, keep_syms, lower, upper, half_sq = [], [], [], [], []
    # On S_e, |e_i| <= sqrt((Q_e^-1)_ii): the square of the half width is kept, and a
    # root box's side r must satisfy r^2 >= it.
    items = [(s, dom_lo[i], dom_hi[i], None) for i, s in enumerate(xs)]
    items += [(s, None, None, _fr(inv[i, i])) for i, s in enumerate(es)]
    items += [(s, vlo[j], vhi[j], None) for j, s in enumerate(vs)]
    for s, lo, hi, sq in items:
        if s not in free:
            continue
        if sq is None and (lo is None or hi is None):
            raise ValueError(f"an unbounded range for {s.name}")
        keep_names.append(s.name)
        keep_syms.append(s)
        lower.append(lo)
        upper.append(hi)
        half_sq.append(sq)
    u_sym = sympy.Symbol("u_" + design.inputs[0], real=True)
    x_dot = f + g * (sympy.Matrix([u_sym]) + w)
    flow = {xs[i].name: sympy.expand(x_dot[i, 0]) for i in range(len(xs))}
    e_flow = x_dot - A * (sympy.Matrix(xs) - sympy.Matrix(es)) - B * w
    flow.update({es[i].name: sympy.expand(e_flow[i, 0]) for i in range(len(es))})
    domain = {s.name: (lo, hi) for s, lo, hi, sq in items if sq is None}
    return Derived(tuple(keep_names), tuple(keep_syms), tuple(lower), tuple(upper), tuple(half_sq),
                   tuple(names), tuple(a_list), tuple(psi_list), h_e, h_x, ulo[0], uhi[0], q_e, flow,
                   domain, exact_number(design, "timing.low_level_period"))
