"""Assumption 2 as an exact condition, derived once from the design with sympy.

The low level (:mod:`mrverify.control.low_level.lie`) works in ``z = (x, x_bar)``. With
``e = x - x_bar`` (so ``x_bar = x - e``) the flow is

    e_dot = f(x) + g(x) (u + v) - A (x - e) - B v

and every CBF row of the QP is affine in u, written here as ``psi + a . u >= 0``:

* ``h_e``: ``a = grad h_e(e) g(x)``, ``psi = grad h_e(e) (f(x) + g(x) v - A (x - e) - B v) + alpha_e h_e(e)``;
* ``h_x`` (when the design has one): ``a = grad h_x g(x)``, ``psi = grad h_x (f(x) + g(x) v) + alpha_x h_x``.

The CLF row is always satisfiable through its slack, so Assumption 2 holds iff
for every ``(x, e, v)`` with ``x`` in the verification domain D, ``h_e(e) >= 0``,
``h_x(x) >= 0`` and ``v`` in V, some ``u`` in U satisfies every CBF row.

Every number is exact: sympy Floats of the design become the rationals of their
shortest decimal text (``9.8 -> 49/5``, the number the user wrote), and a
linearised planning model is re-linearised exactly. Variables that appear in no
row and in neither barrier are dropped (the Segway's position, for example).
"""

from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass
from fractions import Fraction

import sympy

from mrverify.certify.context import halfspaces
from mrverify.certify.exact import design_array, design_number
from mrverify.certify.model import planning_AB
from mrverify.design.schema import Design
from mrverify.errors import UnsupportedDesign
from mrverify.exact import from_sympy, inverse_pd, shortest_decimal, to_sympy

__all__ = ["Condition", "Row", "derive_condition", "rationalize"]

#: The side condition every claim restricted to the verification domain D takes on trust.
STAYS_IN_DOMAIN = ("the closed loop keeps x in the verification domain D (the claim covers I within D "
                   "only; D is not implied by S_x and its rows are not CBF rows of the QP)")

log = logging.getLogger(__name__)


def rationalize(expr: sympy.Expr) -> sympy.Expr:
    """``expr`` with every sympy Float replaced by the rational of its decimal text.

    Examples
    --------
    >>> rationalize(sympy.Float(9.8) * sympy.Symbol("x"))
    49*x/5
    """
    expr = sympy.sympify(expr)
    floats = expr.atoms(sympy.Float)
    return expr.xreplace({fl: to_sympy(shortest_decimal(fl)) for fl in floats})


@dataclass(frozen=True)
class Row:
    """One CBF row ``psi + a . u >= 0`` (a has one entry per input)."""

    name: str
    a: tuple[sympy.Expr, ...]
    psi: sympy.Expr


@dataclass(frozen=True)
class Condition:
    """Assumption 2 of one design over a box of the kept variables.

    Attributes
    ----------
    names : tuple of str
        Kept variables: ``x_<state>``, ``e_<state>``, ``v_<input>``.
    symbols : tuple of sympy.Symbol
        The same, as real symbols.
    lower, upper : tuple of Fraction
        The search box: D on x, the bounding box of S_e on e, V on v.
    rows : tuple of Row
    h_e, h_x : sympy.Expr (h_x may be None)
        The barriers in the kept variables (``I`` is ``h_e >= 0, h_x >= 0``).
    u_lower, u_upper : tuple of (Fraction or None)
        U as a box; None is an unbounded side.
    dropped : tuple of str
        Variables the condition provably does not depend on.
    flow : dict
        ``name -> d/dt`` of every x and e variable (in the symbols, ``u_<input>`` and ``v_<input>``).
    domain : dict
        ``name -> (lo, hi)`` of every x variable (D) and v variable (V), dropped or not.
    """

    names: tuple[str, ...]
    symbols: tuple[sympy.Symbol, ...]
    lower: tuple[Fraction, ...]
    upper: tuple[Fraction, ...]
    rows: tuple[Row, ...]
    h_e: sympy.Expr
    h_x: sympy.Expr | None
    u_lower: tuple[Fraction | None, ...]
    u_upper: tuple[Fraction | None, ...]
    dropped: tuple[str, ...]
    alpha_e: Fraction = Fraction(0)
    flow: dict = dataclasses.field(default_factory=dict, compare=False)
    domain: dict = dataclasses.field(default_factory=dict, compare=False)

    @property
    def dim(self) -> int:
        return len(self.names)

    @property
    def u_unbounded(self) -> bool:
        return all(b is None for b in self.u_lower + self.u_upper)


def _box(design: Design, what: str) -> tuple[list[Fraction | None], list[Fraction | None]]:
    """Bounds of an axis-aligned set of the design (None = unbounded side), from the exact rows."""
    hs = getattr(design, what)
    P = halfspaces(hs, design, f"sets.{what}", design.inputs)
    n = hs.dim
    lo: list[Fraction | None] = [None] * n
    hi: list[Fraction | None] = [None] * n
    for row, rhs in zip(P.H, P.b, strict=True):
        nz = [i for i, c in enumerate(row) if c != 0]
        if len(nz) != 1:
            raise UnsupportedDesign(f"sets.{what}", "an axis-aligned box for Assumption 2 (one variable per row)")
        i = nz[0]
        bound = Fraction(rhs) / Fraction(row[i])
        if row[i] > 0:
            hi[i] = bound if hi[i] is None else min(hi[i], bound)
        else:
            lo[i] = bound if lo[i] is None else max(lo[i], bound)
    return lo, hi


def _planning_model(design: Design) -> tuple[sympy.Matrix, sympy.Matrix]:
    """Exact A and B, as the certificate's ``data`` states them: the numbers the design file
    wrote, or the exact Jacobians at ``planning_model.linearize_at`` (never a float's decimal)."""
    A, B, _ = planning_AB(design)
    return (sympy.Matrix([[to_sympy(c) for c in r] for r in A]),
            sympy.Matrix([[to_sympy(c) for c in r] for r in B]))


def _error_box(h_e: sympy.Expr, e: tuple[sympy.Symbol, ...]) -> tuple[list[Fraction], list[Fraction]]:
    """Rational bounding box of the ellipsoid ``1 - e' Q_e e >= 0`` (outward rounded)."""
    Q = -sympy.hessian(h_e, e) / 2
    quad = (sympy.Matrix(e).T * Q * sympy.Matrix(e))[0, 0]
    Qi = None
    if sympy.expand(h_e - (1 - quad)) == 0 and all(q.is_Rational for q in Q):
        Qi = inverse_pd([[from_sympy(Q[i, j]) for j in range(Q.cols)] for i in range(Q.rows)])
    if Qi is None:
        raise UnsupportedDesign("sets.S_e", "an ellipsoid 1 - e' Q_e e with Q_e positive definite")
    lo, hi = [], []
    for i in range(len(e)):
        r2 = Qi[i][i]      # half-width^2, exact
        # r = (isqrt(ceil(r2 * 10^12)) + 1) / 10^6 >= sqrt(r2): outward, six decimals
        r = Fraction(math.isqrt(math.ceil(r2 * 10**12)) + 1, 10**6)
        assert r * r >= r2
        hi.append(r)
        lo.append(-r)
    return lo, hi


def derive_condition(design: Design) -> Condition:
    """Assumption 2 of ``design`` as rows in (x, e, v) over a rational box.

    Examples
    --------
    >>> from mrverify.design import load_embedded
    >>> c = derive_condition(load_embedded())
    >>> c.dropped, c.dim, [r.name for r in c.rows]
    (('x_p_x',), 8, ['h_e'])
    """
    if design.S_e.kind != "ellipsoid":
        raise UnsupportedDesign("sets.S_e", "an ellipsoid (Assumption 2 needs a bounded error box)")
    d = design.d
    x = tuple(sympy.Symbol(f"x_{s}", real=True) for s in design.states)
    e = tuple(sympy.Symbol(f"e_{s}", real=True) for s in design.states)
    v = tuple(sympy.Symbol(f"v_{s}", real=True) for s in design.inputs)
    state_syms = {sympy.Symbol(s, real=True): xi for s, xi in zip(design.states, x, strict=True)}
    f = rationalize(design.f).xreplace(state_syms)
    g = rationalize(design.g).xreplace(state_syms)
    A, B = _planning_model(design)
    err_syms = {sympy.Symbol(f"e_{s}", real=True): ei for s, ei in zip(design.states, e, strict=True)}
    h_e = sympy.expand(rationalize(design.S_e.h_e).xreplace(err_syms))
    ll = design.low_level
    alpha_e = design_number(design, "low_level.alpha_e", ll.alpha_e)
    X, E, Vv = sympy.Matrix(x), sympy.Matrix(e), sympy.Matrix(v)
    grad_e = sympy.Matrix([[sympy.diff(h_e, s) for s in e]])
    drift_e = f + g * Vv - A * (X - E) - B * Vv
    rows = []
    h_x = None
    if design.h_x is not None:
        h_x = sympy.expand(rationalize(design.h_x).xreplace(state_syms))
        grad_x = sympy.Matrix([[sympy.diff(h_x, s) for s in x]])
        rows.append(Row("h_x", tuple(sympy.expand((grad_x * g)[0, j]) for j in range(d)),
                        sympy.expand((grad_x * (f + g * Vv))[0, 0] + to_sympy(design_number(design, "low_level.alpha_x", ll.alpha_x)) * h_x)))
    rows.append(Row("h_e", tuple(sympy.expand((grad_e * g)[0, j]) for j in range(d)),
                    sympy.expand((grad_e * drift_e)[0, 0] + to_sympy(alpha_e) * h_e)))
    used = set().union(*(r.psi.free_symbols | set().union(*(a.free_symbols for a in r.a)) for r in rows),
                       h_e.free_symbols, h_x.free_symbols if h_x is not None else set())
    elo, ehi = _error_box(h_e, e)
    ulo, uhi = _box(design, "U")
    vlo, vhi = _box(design, "V")
    dlo = design_array(design, "verification.domain.lower", design.domain_lower)
    dhi = design_array(design, "verification.domain.upper", design.domain_upper)
    names, syms, lower, upper, dropped = [], [], [], [], []
    cands = [(s, dlo[i], dhi[i]) for i, s in enumerate(x)]
    cands += [(s, elo[i], ehi[i]) for i, s in enumerate(e)]
    cands += [(s, vlo[j], vhi[j]) for j, s in enumerate(v)]
    for s, lo, hi in cands:
        if s not in used:
            dropped.append(s.name)
            continue
        if lo is None or hi is None:
            raise UnsupportedDesign("sets.V", f"a bounded V: the condition depends on {s.name}")
        names.append(s.name)
        syms.append(s)
        lower.append(lo)
        upper.append(hi)
    log.debug("Assumption 2: %d variables kept, dropped %s", len(names), dropped or "none")
    u = sympy.Matrix([sympy.Symbol(f"u_{s}", real=True) for s in design.inputs])
    x_dot = f + g * (u + Vv)
    e_dot = x_dot - A * (X - E) - B * Vv
    flow = {s.name: sympy.expand(x_dot[i, 0]) for i, s in enumerate(x)}
    flow.update({s.name: sympy.expand(e_dot[i, 0]) for i, s in enumerate(e)})
    dom = {s.name: (lo, hi) for s, lo, hi in cands if not s.name.startswith("e_")}
    return Condition(names=tuple(names), symbols=tuple(syms), lower=tuple(lower), upper=tuple(upper),
                     rows=tuple(rows), h_e=h_e, h_x=h_x, u_lower=tuple(ulo), u_upper=tuple(uhi),
                     dropped=tuple(dropped), alpha_e=alpha_e, flow=flow, domain=dom)
