"""Are a design's expressions real, finite and smooth where they are used?

Two checks, both refusals of bad input (a design that passes them is not
thereby proved anything):

- :func:`singularity_at`: at one exact rational point (the linearisation
  point), walk the expression tree and find a sub-expression that is not
  real, not finite or not differentiable there: a division by zero, ``log``
  or a fractional power of a non-positive number, ``abs``/``sign`` of zero,
  ``Min``/``Max`` of equal arguments, ``tan`` at a pole, ``asin``/``acos`` at
  or beyond +-1, ``atan2`` on its cut. Signs are decided exactly by sympy
  where it can; otherwise by a 30-digit evaluation, and a value within
  1e-20 of the boundary is refused too.
- :func:`nonfinite_on_box`: evaluate the compiled expressions on a grid of
  the box (corners, centre, mid-edges and seeded random points) and report
  the first point where a value is NaN or infinite.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import sympy

__all__ = ["singularity_at", "nonfinite_on_box", "sample_box"]

_NEAR = sympy.Float("1e-20")


def _sign(value: sympy.Expr) -> int | None:
    """-1, 0 or +1 for a numeric expression (0 also when within 1e-20); None when undecided."""
    try:
        if value.is_zero:
            return 0
        if value.is_positive:
            return 1
        if value.is_negative:
            return -1
        v = value.evalf(30)
        if not v.is_real or not v.is_finite:
            return None
        return 0 if abs(v) <= _NEAR else (1 if v > 0 else -1)
    except (TypeError, ValueError, ArithmeticError, RecursionError):
        return None


def _problem(node: sympy.Expr, point: dict) -> str | None:
    def at(e: sympy.Expr) -> sympy.Expr:
        return e.xreplace(point)

    if isinstance(node, sympy.Pow):
        base, exponent = node.args
        if exponent.is_number and not exponent.is_integer:
            if _sign(at(base)) != 1:
                return f"{node} needs {base} > 0 (a fractional power)"
        elif exponent.is_number and exponent.is_negative and _sign(at(base)) in (0, None):
            return f"{node} divides by {base} = 0"
    elif isinstance(node, sympy.log):
        if _sign(at(node.args[0])) != 1:
            return f"{node} needs {node.args[0]} > 0"
    elif isinstance(node, (sympy.Abs, sympy.sign)):
        if _sign(at(node.args[0])) in (0, None):
            return f"{node} is not differentiable where {node.args[0]} = 0"
    elif isinstance(node, (sympy.Min, sympy.Max)):
        a, b = node.args[:2]
        if _sign(at(a - b)) in (0, None):
            return f"{node} is not differentiable where {a} = {b}"
    elif isinstance(node, sympy.tan):
        if _sign(at(sympy.cos(node.args[0]))) in (0, None):
            return f"{node} has a pole (cos({node.args[0]}) = 0)"
    elif isinstance(node, sympy.cot):  # sympy writes tan(x + pi/2) as -cot(x)
        if _sign(at(sympy.sin(node.args[0]))) in (0, None):
            return f"{node} has a pole (sin({node.args[0]}) = 0)"
    elif isinstance(node, (sympy.asin, sympy.acos)):
        if _sign(at(1 - node.args[0] ** 2)) != 1:
            return f"{node} needs -1 < {node.args[0]} < 1"
    elif isinstance(node, sympy.atan2):
        y, x = node.args
        if _sign(at(y)) in (0, None) and _sign(at(x)) != 1:
            return f"{node} is not differentiable where {y} = 0 and {x} <= 0"
    return None


def singularity_at(expr: sympy.Expr, point: dict[sympy.Symbol, sympy.Rational]) -> str | None:
    """Why ``expr`` is not real, finite and differentiable at ``point`` (None when it is).

    Examples
    --------
    >>> th = sympy.Symbol("theta", real=True)
    >>> singularity_at(sympy.sin(th) / th, {th: sympy.Integer(0)})
    '1/theta divides by theta = 0'
    >>> singularity_at(sympy.cos(th), {th: sympy.Integer(0)}) is None
    True
    """
    nodes = [expr] + [d for s in expr.free_symbols for d in [sympy.diff(expr, s)]]
    for root in nodes:
        for node in sympy.preorder_traversal(root):
            if isinstance(node, sympy.Basic) and not node.is_Atom:
                why = _problem(node, point)
                if why is not None:
                    return why
    for root in nodes:
        value = root.xreplace(point)
        try:
            v = complex(value.evalf(30))
        except (TypeError, ValueError, ArithmeticError):
            return f"{root} has no finite real value there"
        if not (np.isfinite(v.real) and abs(v.imag) <= 1e-20):
            return f"{root} has no finite real value there ({value})"
    return None


def sample_box(lower: np.ndarray, upper: np.ndarray, *, random: int = 64, seed: int = 0) -> np.ndarray:
    """Points of the box: centre, corners (up to 256), mid-faces and seeded random points."""
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    n = lower.size
    mid = (lower + upper) / 2
    pts = [mid, np.zeros(n).clip(lower, upper)]
    corners = min(2**n, 256)
    for k in range(corners):
        pts.append(np.where([(k >> i) & 1 for i in range(n)], upper, lower))
    for i in range(n):
        for side in (lower[i], upper[i]):
            p = mid.copy()
            p[i] = side
            pts.append(p)
    rng = np.random.default_rng(seed)
    pts.extend(lower + (upper - lower) * rng.random((random, n)))
    return np.array(pts)


def nonfinite_on_box(exprs: Sequence[sympy.Expr], symbols: Sequence[sympy.Symbol],
                     lower: np.ndarray, upper: np.ndarray) -> tuple[int, np.ndarray] | None:
    """``(index, point)`` of the first expression with a NaN/infinite value on the sample, or None."""
    pts = sample_box(lower, upper)
    exprs = list(exprs)
    if not any(e.free_symbols for e in exprs):
        return None
    fn = sympy.lambdify([list(symbols)], exprs, modules="numpy")
    with np.errstate(all="ignore"):
        try:
            raw = fn(pts.T)
        except (TypeError, ValueError, ArithmeticError):
            return 0, pts[0]
    for i, v in enumerate(raw):
        vals = np.broadcast_to(np.asarray(v, dtype=complex), (pts.shape[0],))
        bad = ~(np.isfinite(vals.real) & (vals.imag == 0))
        if bad.any():
            return i, pts[int(np.argmax(bad))]
    return None
