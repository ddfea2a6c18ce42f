"""Lie derivatives of the CLF-CBF QP, derived once with sympy and compiled once.

The augmented state is ``z = (x, x_bar)`` with (paper eq. augControlAffine)

    x_dot     = f(x) + g(x) (u + v)
    x_bar_dot = A x_bar + B v          (u does not enter the planning model)

so ``z_dot = F(z, v) + G(z) u`` with ``F = (f + g v, A x_bar + B v)`` and
``G = (g, 0)``. For a scalar function ``h(z)`` the derivative along the flow is
affine in u: ``h_dot = dh/dz F + (dh/dz G) u``. Every row of the QP is written
as ``a(z, v) . u <= b(z, v)``:

* CLF (soft, slack gamma): ``V = e' Q_v e`` with ``e = x - x_bar``;
  ``V_dot <= -c2 V + gamma`` reads ``a_V . u - gamma <= b_V`` with
  ``a_V = dV/dz G`` and ``b_V = -c2 V - dV/dz F``.
* CBF on S_x (when the design has h_x): ``h_x_dot >= -alpha_x h_x`` reads
  ``-dh_x/dx g . u <= dh_x/dx (f + g v) + alpha_x h_x``.
* CBF on S_e: ``h_e(x - x_bar)``, so ``dh_e/dx = grad h_e(e)`` and
  ``dh_e/dx_bar = -grad h_e(e)``; ``h_e_dot >= -alpha_e h_e`` reads
  ``-dh_e/dz G . u <= dh_e/dz F + alpha_e h_e``.
* Sampled data: every CBF row is tightened by the margin nu of
  the zero-order hold, ``L_f h + L_g h u + alpha h >= nu``, i.e. ``nu`` is
  subtracted from the row's right-hand side (here, the one place the offsets are
  set; nu = 0 is the paper's continuous-time QP).

:func:`compile_rows` turns the rows into one plain-Python function of scalars
(``math`` module, common subexpressions eliminated) returning a flat tuple.
For n = 4 such code runs in about a microsecond, several times faster than the
same expressions evaluated with numpy arrays. :func:`vectorise_scalar_code` re-binds
such code to numpy, so that the batched simulator runs the same text over arrays.
"""

from __future__ import annotations

import functools
import math
import types
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import sympy
from sympy.printing.pycode import PythonCodePrinter

from mrverify.design.schema import Design
from mrverify.design.symbolic import make_symbols

__all__ = ["QpRows", "ScalarPrinter", "compile_rows", "compile_scalars", "derive_rows", "lie_derivative",
           "vectorise_scalar_code"]


def lie_derivative(h: sympy.Expr, syms: Sequence[sympy.Symbol], field: sympy.Matrix) -> sympy.Expr:
    """``dh/dz . field`` for a column ``field`` with one entry per symbol.

    Examples
    --------
    >>> x, y = sympy.symbols("x y")
    >>> lie_derivative(x**2 + y, [x, y], sympy.Matrix([y, 1]))
    2*x*y + 1
    """
    if len(syms) != field.shape[0]:
        raise ValueError(f"field must have {len(syms)} rows (one per symbol), got {field.shape[0]}")
    return sum((sympy.diff(h, s) * field[i, 0] for i, s in enumerate(syms)), sympy.Integer(0))


@dataclass(frozen=True)
class QpRows:
    """The CLF-CBF QP of one design as symbolic rows affine in u.

    Attributes
    ----------
    x, xbar, v : tuple of sympy.Symbol
        Arguments, in this order, of the compiled evaluator.
    clf_a : tuple of sympy.Expr, length d
    clf_b : sympy.Expr
        The CLF row ``clf_a . u - gamma <= clf_b``.
    names : tuple of str
        Names of the hard (CBF) rows, ``"h_x"`` (if any) then ``"h_e"``.
    hard_a : tuple of tuple of sympy.Expr, shape (m, d)
    hard_b : tuple of sympy.Expr, length m
        Hard rows ``hard_a[i] . u <= hard_b[i]``.
    V, h_e : sympy.Expr
        The CLF and the error barrier ``h_e(x - x_bar)``.
    h_x : sympy.Expr or None
    margin : float
        The sampled-data margin nu already subtracted from every ``hard_b``.
    """

    x: tuple[sympy.Symbol, ...]
    xbar: tuple[sympy.Symbol, ...]
    v: tuple[sympy.Symbol, ...]
    clf_a: tuple[sympy.Expr, ...]
    clf_b: sympy.Expr
    names: tuple[str, ...]
    hard_a: tuple[tuple[sympy.Expr, ...], ...]
    hard_b: tuple[sympy.Expr, ...]
    V: sympy.Expr
    h_e: sympy.Expr
    h_x: sympy.Expr | None
    margin: float = 0.0

    @property
    def layout(self) -> tuple[str, ...]:
        """Names of the entries returned by the compiled evaluator, in order."""
        d = len(self.v)
        out = [f"clf_a[{j}]" for j in range(d)] + ["clf_b"]
        for name in self.names:
            out += [f"{name}.a[{j}]" for j in range(d)] + [f"{name}.b"]
        out += ["V", "h_e"] + (["h_x"] if self.h_x is not None else [])
        return tuple(out)


def derive_rows(design: Design, margin: float = 0.0) -> QpRows:
    """Derive the CLF-CBF QP rows of ``design`` symbolically.

    ``margin`` (>= 0) is the sampled-data margin nu every CBF row is tightened by.

    Examples
    --------
    >>> from mrverify.design import load_embedded
    >>> rows = derive_rows(load_embedded())
    >>> rows.names, len(rows.layout)
    (('h_e',), 6)
    """
    if not (margin >= 0.0 and margin < float("inf")):
        raise ValueError(f"margin must be a finite number >= 0, got {margin!r}")
    nu = sympy.Float(float(margin))
    n, d = design.n, design.d
    x = make_symbols(design.states)
    xbar = tuple(sympy.Dummy(f"xbar_{s}", real=True) for s in design.states)
    v = tuple(sympy.Dummy(f"v_{s}", real=True) for s in design.inputs)
    xv, xbv, vv = sympy.Matrix(x), sympy.Matrix(xbar), sympy.Matrix(v)
    A = sympy.Matrix(design.A.tolist())
    B = sympy.Matrix(design.B.tolist())
    z = x + xbar
    drift = sympy.Matrix.vstack(design.f + design.g * vv, A * xbv + B * vv)
    gu = sympy.Matrix.vstack(design.g, sympy.zeros(n, d))

    def along(h: sympy.Expr) -> tuple[tuple[sympy.Expr, ...], sympy.Expr]:
        a = tuple(lie_derivative(h, z, gu[:, j]) for j in range(d))
        return a, lie_derivative(h, z, drift)

    ll = design.low_level
    e = xv - xbv
    Qv = sympy.Matrix(design.low_level.Q_v.tolist())
    V = (e.T * Qv * e)[0, 0]
    aV, LfV = along(V)
    clf_b = -sympy.Float(ll.c2) * V - LfV

    names: list[str] = []
    hard_a: list[tuple[sympy.Expr, ...]] = []
    hard_b: list[sympy.Expr] = []
    if design.h_x is not None:
        ax, Lfx = along(design.h_x)
        names.append("h_x")
        hard_a.append(tuple(-a for a in ax))
        hard_b.append(Lfx + sympy.Float(ll.alpha_x) * design.h_x - nu)
    e_syms = make_symbols([f"e_{s}" for s in design.states])
    h_e = design.S_e.h_e.subs(dict(zip(e_syms, list(e), strict=True)), simultaneous=True)
    ae, Lfe = along(h_e)
    names.append("h_e")
    hard_a.append(tuple(-a for a in ae))
    hard_b.append(Lfe + sympy.Float(ll.alpha_e) * h_e - nu)
    return QpRows(x=x, xbar=xbar, v=v, clf_a=aV, clf_b=clf_b, names=tuple(names),
                  hard_a=tuple(hard_a), hard_b=tuple(hard_b), V=V, h_e=h_e, h_x=design.h_x,
                  margin=float(margin))


class ScalarPrinter(PythonCodePrinter):
    """Python code for the ``math`` namespace; floats printed with full (repr) precision."""

    def __init__(self, settings: dict | None = None) -> None:
        super().__init__({"fully_qualified_modules": False, **(settings or {})})

    def _print_Float(self, expr: sympy.Float) -> str:
        return repr(float(expr))


def _cse(exprs):
    return sympy.cse(exprs, symbols=sympy.numbered_symbols("_c"))


def compile_scalars(args: Sequence[sympy.Symbol], exprs: Sequence[sympy.Expr]) -> Callable[..., tuple]:
    """Compile expressions into ``f(*floats) -> tuple of floats`` (``math`` module, cse).

    Examples
    --------
    >>> x, y = sympy.symbols("x y")
    >>> compile_scalars([x, y], [x * y, sympy.sin(x) ** 2])(2.0, 3.0)[0]
    6.0
    """
    return sympy.lambdify(list(args), tuple(exprs), modules="math", printer=ScalarPrinter,
                          cse=_cse, docstring_limit=0)


@functools.lru_cache(maxsize=1)
def _numpy_namespace() -> dict:
    ns: dict = {}
    for name in dir(math):
        if not name.startswith("_"):
            ns[name] = getattr(np, name, getattr(math, name))
    ns.update(abs=np.abs, range=range,
              min=lambda *a: functools.reduce(np.minimum, a),
              max=lambda *a: functools.reduce(np.maximum, a))
    return ns


def vectorise_scalar_code(fn: Callable) -> Callable:
    """The same generated code as ``fn`` (a ``math``-module function), with numpy globals.

    Examples
    --------
    >>> import types
    >>> def f(x):
    ...     return sin(x) + 1.0
    >>> g = vectorise_scalar_code(types.FunctionType(f.__code__, vars(math)))
    >>> g(np.zeros(2)).tolist()
    [1.0, 1.0]
    """
    return types.FunctionType(fn.__code__, _numpy_namespace(), fn.__name__, fn.__defaults__)


def compile_rows(rows: QpRows) -> Callable[..., tuple]:
    """One evaluator ``(*x, *x_bar, *v) -> tuple`` laid out as :attr:`QpRows.layout`.

    Examples
    --------
    >>> from mrverify.design import load_embedded
    >>> rows = derive_rows(load_embedded())
    >>> vals = compile_rows(rows)(*[0.0] * 4, *[0.0] * 4, 0.0)
    >>> dict(zip(rows.layout, vals))["h_e"]
    1.0
    """
    exprs: list[sympy.Expr] = list(rows.clf_a) + [rows.clf_b]
    for a, b in zip(rows.hard_a, rows.hard_b, strict=True):
        exprs += list(a) + [b]
    exprs += [rows.V, rows.h_e] + ([rows.h_x] if rows.h_x is not None else [])
    return compile_scalars(rows.x + rows.xbar + rows.v, exprs)
