"""The ``[sets]`` table: constraint sets, S_e and its polytopic outer bound.

Sets a design states must not contradict it: U, V, X_c, X_d and a given
S_e_outer must be nonempty, a given S_e_outer bounded and containing S_e.
Containment of S_e (an ellipsoid, or a quadratic ``h``) in S_e_outer is
decided EXACTLY, in rationals, on the decimal values the file states: row by
row, ``a'c + sqrt(rho a' P^{-1} a) <= b`` as ``b - a'c >= 0`` and
``(b - a'c)^2 >= rho a' P^{-1} a``.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np
import sympy

from mrverify.design.exact import dot, inverse_pd, quad
from mrverify.design.limits import LIMITS
from mrverify.design.reader import Table, exact_of
from mrverify.design.schema import ErrorSetSpec, HalfSpaces, OuterBoundSpec, frozen_array
from mrverify.design.symbolic import ExpressionError, make_symbols, parse
from mrverify.errors import UnsupportedDesign

__all__ = ["ExactHalfSpaces", "read_set", "read_error_sets"]


@dataclass(frozen=True)
class ExactHalfSpaces:
    """Rows ``a x <= b`` with the file's exact numbers (infinite bounds give no row)."""

    A: tuple[tuple[Fraction, ...], ...]
    b: tuple[Fraction, ...]


def read_set(t: Table, name: str, names: tuple[str, ...], default=None
             ) -> tuple[HalfSpaces, ExactHalfSpaces]:
    """'unbounded', {lower, upper}, {bounds = {name = [lo, hi]}} or {A, b}; nonempty."""
    n = len(names)
    value = t.raw(name, default) if default is not None else t.raw(name)
    err = t.error_for(name)
    if value == "unbounded":
        return HalfSpaces.universe(n), ExactHalfSpaces((), ())
    if not isinstance(value, dict):
        raise err("expected \"unbounded\" or a table with lower/upper, bounds, or A/b; got "
                  f"{_show(value)}")
    sub = Table(value, t.file, t.key(name))
    if sub.has("file"):
        from mrverify.design.set_file import read_set_file

        A, b, exact_A, exact_b = read_set_file(sub, n)
        sub.finish()
        hs = HalfSpaces(frozen_array(A), frozen_array(b))
        if hs.A.shape[0] and hs.to_polytope().is_empty():
            raise err(f"{name} is empty: no point satisfies A x <= b (an LP finds none; {len(b)} rows)")
        return hs, ExactHalfSpaces(exact_A, exact_b)
    if sub.has("A") or sub.has("b"):
        A = sub.matrix("A", (-1, n))
        b = sub.vector("b", A.shape[0])
        sub.finish()
        if A.shape[0] and np.any(np.all(A == 0, axis=1)):
            raise sub.error("A", "has an all-zero row")
        hs = HalfSpaces(frozen_array(A), frozen_array(b))
        exact = ExactHalfSpaces(tuple(tuple(exact_of(x) for x in row) for row in value["A"]),
                                tuple(exact_of(x) for x in value["b"]))
        if hs.A.shape[0] and hs.to_polytope().is_empty():
            raise err(f"{name} is empty: no point satisfies A x <= b (an LP finds none; {len(b)} rows)")
        return hs, exact
    lower = [float("-inf")] * n
    upper = [float("inf")] * n
    if sub.has("bounds"):
        bounds = sub.table("bounds")
        for s in list(bounds.data):
            if s not in names:
                raise bounds.error(s, f"unknown name; expected one of {', '.join(names)}")
            bounds.vector(s, 2, allow_inf=True)
            lower[names.index(s)], upper[names.index(s)] = bounds.data[s]
        bounds.finish()
    else:
        sub.vector("lower", n, allow_inf=True)
        sub.vector("upper", n, allow_inf=True)
        lower, upper = list(value["lower"]), list(value["upper"])
    sub.finish()
    for i in range(n):
        if lower[i] == float("inf") or upper[i] == float("-inf"):
            raise err(f"bounds of {names[i]!r} are [{lower[i]}, {upper[i]}]: a lower bound of +inf "
                      "or an upper bound of -inf leaves no point (use -inf / +inf for no bound)")
        if exact_of(lower[i]) > exact_of(upper[i]):
            raise err(f"lower bound {lower[i]} exceeds upper bound {upper[i]} for {names[i]!r}")
    hs = HalfSpaces.from_box(np.array(lower, dtype=float), np.array(upper, dtype=float))
    rows, rhs = [], []
    for i in range(n):
        for sign, bound in ((1, upper[i]), (-1, lower[i])):
            if abs(float(bound)) != float("inf"):
                rows.append(tuple(Fraction(sign if j == i else 0) for j in range(n)))
                rhs.append(sign * exact_of(bound))
    return hs, ExactHalfSpaces(tuple(rows), tuple(rhs))


def _show(value) -> str:
    from mrverify.errors import excerpt

    return excerpt(value)


def _ellipsoid(se: Table, n: int):
    """(Q_e float, P exact, P^{-1} exact) of ``[sets.S_e.ellipsoid]``."""
    from mrverify.design.load_weights import weight

    el = se.table("ellipsoid")
    if el.has("semi_axes") == el.has("Q"):
        raise el.error("semi_axes", "give exactly one of semi_axes or Q")
    if el.has("semi_axes"):
        axes = el.vector("semi_axes", n)
        exact = [exact_of(a) for a in el.data["semi_axes"]]
        lo, hi = LIMITS["semi_axes"]
        if not all(lo <= a <= hi for a in exact):
            raise el.error("semi_axes", f"expected positive semi-axes in [{float(lo):g}, {float(hi):g}], got "
                                        f"{axes.tolist()}")
        P = tuple(tuple(1 / exact[i] ** 2 if i == j else Fraction(0) for j in range(n)) for i in range(n))
        Pinv = tuple(tuple(exact[i] ** 2 if i == j else Fraction(0) for j in range(n)) for i in range(n))
        Q_e = frozen_array(np.diag(1.0 / axes**2))
    else:
        Q_e, P = weight(el, "Q", n, definite=True)
        Pinv = inverse_pd(P)
    el.finish()
    return Q_e, P, Pinv


def _quadratic(h: sympy.Expr, e_syms) -> tuple | None:
    """``h = r + q'e - e'Pe`` exactly: (P, q, r) with Fractions, or None."""
    try:
        poly = sympy.Poly(h, *e_syms)
    except sympy.PolynomialError:
        return None
    if poly.total_degree() > 2 or not all(isinstance(c, sympy.Rational) for c in poly.coeffs()):
        return None
    n = len(e_syms)
    F = lambda c: Fraction(int(c.p), int(c.q))  # noqa: E731
    P = [[Fraction(0)] * n for _ in range(n)]
    q = [Fraction(0)] * n
    r = Fraction(0)
    for monom, c in poly.terms():
        idx = [i for i, k in enumerate(monom) for _ in range(k)]
        if not idx:
            r = F(c)
        elif len(idx) == 1:
            q[idx[0]] = F(c)
        elif idx[0] == idx[1]:
            P[idx[0]][idx[0]] = -F(c)
        else:
            P[idx[0]][idx[1]] = P[idx[1]][idx[0]] = -F(c) / 2
    return P, q, r


def _contains(outer: ExactHalfSpaces, Pinv, center, rho: Fraction) -> int | None:
    """Index of the first row of ``outer`` not containing {(e-c)'P(e-c) <= rho}, or None."""
    for i, (a, b) in enumerate(zip(outer.A, outer.b, strict=True)):
        gap = b - dot(a, center)
        if gap < 0 or gap * gap < rho * quad(Pinv, a):
            return i
    return None


def read_error_sets(st: Table, states: tuple[str, ...]) -> tuple[ErrorSetSpec, OuterBoundSpec]:
    """``[sets.S_e]`` and ``[sets.S_e_outer]``, with the given outer bound checked exactly."""
    n = len(states)
    se = st.table("S_e")
    e_syms = make_symbols([f"e_{s}" for s in states])
    if se.has("ellipsoid") == se.has("h"):
        raise se.error("ellipsoid", "give exactly one of 'ellipsoid' (semi_axes or Q) or 'h' (expression)")
    if se.has("ellipsoid"):
        Q_e, P, Pinv = _ellipsoid(se, n)
        e_vec = sympy.Matrix(e_syms)
        P_rat = sympy.Matrix(n, n, lambda i, j: sympy.Rational(P[i][j].numerator, P[i][j].denominator))
        h_e = sympy.expand(sympy.Integer(1) - (e_vec.T * P_rat * e_vec)[0, 0])
        S_e = ErrorSetSpec("ellipsoid", h_e, Q_e, tuple(tuple(row) for row in P))
        center, rho = [Fraction(0)] * n, Fraction(1)
    else:
        try:
            h_e = parse(se.raw("h"), e_syms)
        except ExpressionError as exc:
            raise se.error("h", str(exc)) from None
        S_e = ErrorSetSpec("expression", h_e)
        quadratic = _quadratic(h_e, e_syms)
        Pinv = inverse_pd(quadratic[0]) if quadratic is not None else None
        if Pinv is None:
            raise UnsupportedDesign("sets.S_e.h", "S_e_outer's containment of S_e can be verified only "
                                    "for a quadratic h = r + q'e - e'Pe with P positive definite; use "
                                    "'ellipsoid' or such an h")
        P, q, r = quadratic
        center = [dot(row, q) / 2 for row in Pinv]
        rho = r + quad(P, center)
        if r <= 0:
            raise se.error("h", f"S_e must contain the origin in its interior: h(0) = {r} <= 0")
    se.finish()
    so = st.table("S_e_outer")
    kind = so.string("kind", choices=("box", "polytope", "given", "exact"))
    facets, given = None, None
    if kind == "polytope":
        facets = so.integer("facets", minimum=2 * n, maximum=LIMITS["facets"])
        if facets % 2:
            raise so.error("facets", f"expected an even number (± pairs), got {facets}")
    elif kind == "given":
        given, exact = read_set(so, "set", states)
        if given.is_universe or not given.to_polytope().is_bounded():
            raise so.error("set", "S_e_outer must be a bounded polytope; this one is unbounded")
        bad = _contains(exact, Pinv, center, rho)
        if bad is not None:
            raise so.error("set", f"does not contain S_e: row {bad} (a'e <= {float(exact.b[bad]):g}) cuts "
                                  "S_e off (checked exactly in rationals)")
    if kind != "given" and S_e.kind != "ellipsoid":
        raise so.error("kind", "an S_e given by an expression needs kind = \"given\" with its outer polytope")
    so.finish()
    return S_e, OuterBoundSpec(kind, facets, given)
