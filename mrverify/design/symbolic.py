"""Symbolic side of a design: parsing expressions, linearising, compiling.

Expressions are parsed by sympy with a whitelist of functions and the design's
own symbols only, so a typo in a design file is an error naming the symbol
rather than a silently created free symbol. Compiled evaluators are plain numpy
functions built once by :func:`sympy.lambdify`; nothing calls sympy per step.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import sympy
from sympy.parsing.sympy_parser import parse_expr, standard_transformations

_FUNCTIONS = {
    name: getattr(sympy, name)
    for name in (
        "sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh",
        "exp", "log", "sqrt", "Abs", "sign", "Min", "Max",
    )
}
_FUNCTIONS["abs"] = sympy.Abs
_CONSTANTS = {"pi": sympy.pi, "E": sympy.E}


class ExpressionError(ValueError):
    """An expression could not be parsed or uses unknown symbols."""


def make_symbols(names: Sequence[str]) -> tuple[sympy.Symbol, ...]:
    """Real sympy symbols for the given names."""
    return tuple(sympy.Symbol(name, real=True) for name in names)


def parse(text: object, symbols: Sequence[sympy.Symbol]) -> sympy.Expr:
    """Parse ``text`` allowing only ``symbols``, whitelisted functions and constants.

    Examples
    --------
    >>> x, = make_symbols(["x"])
    >>> parse("2*sin(x)", [x])
    2*sin(x)
    """
    if isinstance(text, bool) or not isinstance(text, (str, int, float)):
        raise ExpressionError(f"expected an expression string or a number, got {type(text).__name__}")
    if isinstance(text, (int, float)):
        if not np.isfinite(text):
            raise ExpressionError(f"expected a finite number, got {text}")
        return sympy.Float(text) if isinstance(text, float) else sympy.Integer(text)
    local = {s.name: s for s in symbols}
    local.update(_FUNCTIONS)
    local.update(_CONSTANTS)
    try:
        expr = parse_expr(text, local_dict=local, global_dict={"__builtins__": {}, **_builtins()},
                          transformations=standard_transformations, evaluate=True)
    except Exception as exc:  # sympy raises many types on bad syntax
        raise ExpressionError(f"cannot parse {text!r}: {exc}") from None
    if not isinstance(expr, sympy.Expr):
        raise ExpressionError(f"{text!r} is not a scalar expression")
    allowed = set(symbols)
    unknown = sorted(str(s) for s in expr.free_symbols if s not in allowed)
    if unknown:
        names = ", ".join(s.name for s in symbols) or "none"
        raise ExpressionError(f"{text!r} uses unknown symbol(s) {', '.join(unknown)}; allowed: {names}")
    if expr.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo):
        raise ExpressionError(f"{text!r} is not finite")
    return expr


def _builtins() -> dict:
    return {"Integer": sympy.Integer, "Float": sympy.Float, "Rational": sympy.Rational,
            "Symbol": sympy.Symbol}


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
    x_syms = list(x_syms)
    subs = dict(zip(x_syms, [sympy.Float(v) for v in x0], strict=True))
    u_col = sympy.Matrix([sympy.Float(v) for v in u0])
    rhs = f + g * u_col
    A = np.array(rhs.jacobian(x_syms).subs(subs).evalf(), dtype=float)
    B = np.array(g.subs(subs).evalf(), dtype=float)
    residual = np.array(rhs.subs(subs).evalf(), dtype=float).reshape(-1)
    return A, B, residual
