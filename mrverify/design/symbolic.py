"""Symbolic side of a design: parsing expressions, linearising, compiling.

Expressions are parsed by :mod:`mrverify.design.expr` (a whitelist over
``ast``, never ``eval``) with the design's own symbols only, so a typo in a
design file is an error naming the symbol rather than a silently created free
symbol; numeric literals are exact rationals. Compiled evaluators are plain numpy
functions built once by :func:`sympy.lambdify`; nothing calls sympy per step.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from fractions import Fraction

import numpy as np
import sympy

from mrverify.design.exact import to_sympy
from mrverify.design.expr import ExpressionError, parse_expression


def make_symbols(names: Sequence[str]) -> tuple[sympy.Symbol, ...]:
    """Real sympy symbols for the given names."""
    return tuple(sympy.Symbol(name, real=True) for name in names)


def parse(text: object, symbols: Sequence[sympy.Symbol]) -> sympy.Expr:
    """Parse ``text`` allowing only ``symbols``, whitelisted functions and constants.

    See :func:`mrverify.design.expr.parse_expression` (never ``eval``);
    numeric literals become exact rationals.

    Examples
    --------
    >>> x, = make_symbols(["x"])
    >>> parse("2*sin(x) + 0.5", [x])
    2*sin(x) + 1/2
    """
    return parse_expression(text, symbols)


def affine_form(expr: sympy.Expr, symbols: Sequence[sympy.Symbol]
                ) -> tuple[tuple[Fraction, ...], Fraction] | None:
    """``(c, c0)`` with ``expr = c' x + c0`` exactly, or None when ``expr`` is not affine.

    Examples
    --------
    >>> x, y = make_symbols(["x", "y"])
    >>> affine_form(parse("0.78 - 2*y", [x, y]), [x, y])
    ((Fraction(0, 1), Fraction(-2, 1)), Fraction(39, 50))
    >>> affine_form(parse("0", [x, y]), [x, y])
    ((Fraction(0, 1), Fraction(0, 1)), Fraction(0, 1))
    >>> affine_form(parse("exp(x)", [x, y]), [x, y]) is None
    True
    """
    expr = sympy.expand(expr)
    coeffs = []
    for s in symbols:
        c = sympy.diff(expr, s)
        if not isinstance(c, sympy.Rational):
            return None
        coeffs.append(Fraction(int(c.p), int(c.q)))
    c0 = expr.subs({s: 0 for s in symbols})
    if not isinstance(c0, sympy.Rational):
        return None
    return tuple(coeffs), Fraction(int(c0.p), int(c0.q))


def compile_vector(exprs: sympy.Matrix, symbols: Sequence[sympy.Symbol]) -> Callable[[np.ndarray], np.ndarray]:
    """Compile a column of expressions into ``x -> ndarray`` of the same shape."""
    shape = exprs.shape
    fn = sympy.lambdify([list(symbols)], exprs, modules="numpy", cse=True)

    def evaluate(x: np.ndarray) -> np.ndarray:
        return np.asarray(fn(x), dtype=float).reshape(shape)

    return evaluate


def compile_scalar(expr: sympy.Expr, symbols: Sequence[sympy.Symbol]) -> Callable[[np.ndarray], float]:
    """Compile a scalar expression into ``x -> float``."""
    fn = sympy.lambdify([list(symbols)], expr, modules="numpy", cse=True)

    def evaluate(x: np.ndarray) -> float:
        return float(fn(x))

    return evaluate


def linearize(f: sympy.Matrix, g: sympy.Matrix, x_syms: Sequence[sympy.Symbol],
              x0: np.ndarray, u0: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Jacobians of ``f(x) + g(x) u`` at ``(x0, u0)``.

    Returns
    -------
    A, B, residual : ndarray
        ``A = d(f + g u)/dx``, ``B = g(x0)`` and ``f(x0) + g(x0) u0`` (zero at
        an equilibrium).
    """
    A, B, residual = linearize_exact(f, g, x_syms, x0, u0)
    return (np.array(A.evalf(), dtype=float), np.array(B.evalf(), dtype=float),
            np.array(residual.evalf(), dtype=float).reshape(-1))


def linearize_exact(f: sympy.Matrix, g: sympy.Matrix, x_syms: Sequence[sympy.Symbol],
                    x0: Sequence, u0: Sequence) -> tuple[sympy.Matrix, sympy.Matrix, sympy.Matrix]:
    """:func:`linearize` as exact sympy matrices, at the rational point ``(x0, u0)``.

    Entries of ``x0`` and ``u0`` may be Fractions (the design file's exact
    decimals) or floats (their exact binary values).
    """
    x_syms = list(x_syms)
    subs = dict(zip(x_syms, [to_sympy(v) for v in x0], strict=True))
    u_col = sympy.Matrix([to_sympy(v) for v in u0])
    rhs = f + g * u_col
    return rhs.jacobian(x_syms).subs(subs), g.subs(subs), rhs.subs(subs)


__all__ = ["ExpressionError", "affine_form", "compile_scalar", "compile_vector", "linearize",
           "linearize_exact", "make_symbols", "parse"]
