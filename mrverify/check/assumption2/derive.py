"""Checker: Assumption 2's rows re-derived from the design, on the checker's own.

Nothing here comes from the generator. From the design's f, g, planning model,
barriers and gains (every float read as the rational of its decimal text), the
CBF rows of the CLF-CBF QP are written in the variables (x, e = x - x_bar, v) as
``psi + a u >= 0``:

    h_e row:  a = dh_e/de . g(x)
              psi = dh_e/de . (f(x) + g(x) v - A (x - e) - B v) + alpha_e h_e(e)
    h_x row:  a = dh_x/dx . g(x),  psi = dh_x/dx . (f(x) + g(x) v) + alpha_x h_x(x)

The checker evaluates leaves and witnesses against these expressions only; the
certificate's own text of the condition is never parsed (it is compared as
text and a difference is reported).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from fractions import Fraction

import sympy

__all__ = ["Derived", "derive", "dec"]


def dec(value: float) -> Fraction:
    """A design float as the rational of its shortest decimal text."""
    return Fraction(repr(float(value)))


def _rat(expr):
    expr = sympy.sympify(expr)
    return expr.xreplace({fl: sympy.Rational(dec(float(fl))) for fl in expr.atoms(sympy.Float)})


def _sq(q: Fraction) -> sympy.Rational:
    return sympy.Rational(q.numerator, q.denominator)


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


def _bounds(A, b, k):
    lo: list = [None] * k
    hi: list = [None] * k
    for row, rhs in zip(A.tolist(), b.tolist(), strict=True):
        idx = [i for i, c in enumerate(row) if c != 0.0]
        if len(idx) != 1:
            raise ValueError("a set that is not an axis-aligned box")
        i = idx[0]
        val = dec(rhs) / dec(row[i])
        if row[i] > 0:
            hi[i] = val if hi[i] is None else min(hi[i], val)
        else:
            lo[i] = val if lo[i] is None else max(lo[i], val)
    return lo, hi


def _linear_model(design, f, g, xs):
    A = sympy.Matrix(design.A.shape[0], design.A.shape[1], lambda i, j: _sq(dec(design.A[i, j])))
    B = sympy.Matrix(design.B.shape[0], design.B.shape[1], lambda i, j: _sq(dec(design.B[i, j])))
    hit = re.fullmatch(r"linearised at x = \[(.*)\], u = \[(.*)\]", design.planning_model_source)
    if not hit:
        return A, B
    x0 = [_sq(dec(float(t))) for t in hit.group(1).split(",")]
    u0 = [_sq(dec(float(t))) for t in hit.group(2).split(",")]
    sub = dict(zip(xs, x0, strict=True))
    J = (f + g * sympy.Matrix(u0)).jacobian(sympy.Matrix(xs)).xreplace(sub)
    Jb = g.xreplace(sub)
    J = J.applyfunc(sympy.nsimplify)
    Jb = Jb.applyfunc(sympy.nsimplify)
    close = all(abs(float(J[i, j]) - float(design.A[i, j])) <= 1e-9 * (1 + abs(float(design.A[i, j])))
                for i in range(J.rows) for j in range(J.cols))
    return (J, Jb) if close else (A, B)


def derive(design) -> Derived:
    """Re-derive the condition of ``design`` (one input) and its search box."""
    if design.S_e.kind != "ellipsoid":
        raise ValueError("S_e is not an ellipsoid")
    if design.d != 1:
        raise ValueError("the checker's Assumption 2 core handles one input")
    xs = [sympy.Symbol("x_" + s, real=True) for s in design.states]
    es = [sympy.Symbol("e_" + s, real=True) for s in design.states]
    vs = [sympy.Symbol("v_" + s, real=True) for s in design.inputs]
    to_x = {sympy.Symbol(s, real=True): xi for s, xi in zip(design.states, xs, strict=True)}
    to_e = {sympy.Symbol("e_" + s, real=True): ei for s, ei in zip(design.states, es, strict=True)}
    f = _rat(design.f).xreplace(to_x)
    g = _rat(design.g).xreplace(to_x)
    A, B = _linear_model(design, f, g, xs)
    h_e = sympy.expand(_rat(design.S_e.h_e).xreplace(to_e))
    q_e = sympy.Matrix(len(es), len(es), lambda i, j: -sympy.diff(h_e, es[i], es[j]) / 2)
    quad = sympy.expand((sympy.Matrix(es).T * q_e * sympy.Matrix(es))[0, 0])
    if sympy.expand(h_e - 1 + quad) != 0:
        raise ValueError("h_e is not 1 - e' Q_e e")
    w = sympy.Matrix(vs)
    e_dot = f + g * w - A * (sympy.Matrix(xs) - sympy.Matrix(es)) - B * w
    alpha_e = _sq(dec(design.low_level.alpha_e))
    names, a_list, psi_list = [], [], []
    h_x = None
    if design.h_x is not None:
        h_x = sympy.expand(_rat(design.h_x).xreplace(to_x))
        dx = [sympy.diff(h_x, s) for s in xs]
        a_list.append(sympy.expand(sum(dx[i] * g[i, 0] for i in range(len(xs)))))
        x_dot = f + g * w
        psi_list.append(sympy.expand(sum(dx[i] * x_dot[i, 0] for i in range(len(xs)))
                                     + _sq(dec(design.low_level.alpha_x)) * h_x))
        names.append("h_x")
    de = [sympy.diff(h_e, s) for s in es]
    a_list.append(sympy.expand(sum(de[i] * g[i, 0] for i in range(len(es)))))
    psi_list.append(sympy.expand(sum(de[i] * e_dot[i, 0] for i in range(len(es))) + alpha_e * h_e))
    names.append("h_e")
    free = set(h_e.free_symbols)
    for ex in a_list + psi_list + ([h_x] if h_x is not None else []):
        free |= ex.free_symbols
    inv = q_e.inv()
    vlo, vhi = _bounds(design.V.A, design.V.b, design.d)
    ulo, uhi = _bounds(design.U.A, design.U.b, design.d)
    keep_names, keep_syms, lower, upper, half_sq = [], [], [], [], []
    # On S_e, |e_i| <= sqrt((Q_e^-1)_ii): the square of the half width is kept, and a
    # root box's side r must satisfy r^2 >= it.
    items = [(s, dec(design.domain_lower[i]), dec(design.domain_upper[i]), None) for i, s in enumerate(xs)]
    items += [(s, None, None, Fraction(str(inv[i, i]))) for i, s in enumerate(es)]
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
                   tuple(names), tuple(a_list), tuple(psi_list), h_e, h_x, ulo[0], uhi[0], q_e, flow, domain)
