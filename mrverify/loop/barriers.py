"""Vectorised h_e, h_x and half-space margins for logging and monitoring."""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np
import sympy

from mrverify.design.schema import Design, HalfSpaces
from mrverify.design.symbolic import make_symbols

__all__ = ["h_e_function", "h_x_function", "halfspace_margins"]

ArrayFn = Callable[[np.ndarray], np.ndarray]


@functools.lru_cache(maxsize=64)
def _vectorise(expr: sympy.Expr, syms: tuple[sympy.Symbol, ...]) -> ArrayFn:
    """Compiled once per (expression, symbols)."""
    fn = sympy.lambdify(list(syms), expr, modules="numpy", cse=True)

    def evaluate(points: np.ndarray) -> np.ndarray:
        P = np.atleast_2d(np.asarray(points, dtype=float))
        with np.errstate(all="ignore"):   # non-finite states are reported as events, not warnings
            values = np.asarray(fn(*P.T), dtype=float)
        return np.broadcast_to(values, P.shape[:1]).copy()

    return evaluate


def h_e_function(design: Design) -> ArrayFn:
    """``E (M, n) -> h_e(E) (M,)`` for errors ``e = x - x_bar``.

    Examples
    --------
    >>> from mrverify.design import load_embedded
    >>> h_e_function(load_embedded())(np.zeros((2, 4))).tolist()
    [1.0, 1.0]
    """
    return _vectorise(design.S_e.h_e, make_symbols([f"e_{s}" for s in design.states]))


def h_x_function(design: Design) -> ArrayFn | None:
    """``X (M, n) -> h_x(X) (M,)``, or None when the design has no h_x.

    Examples
    --------
    >>> from mrverify.design import load_embedded
    >>> h_x_function(load_embedded()) is None
    True
    """
    if design.h_x is None:
        return None
    return _vectorise(design.h_x, make_symbols(design.states))


def halfspace_margins(H: HalfSpaces, points: np.ndarray) -> np.ndarray:
    """Signed distances ``(b_i - a_i . p) / |a_i|`` of points to each facet, shape (M, rows).

    Non-negative everywhere means the point is in the set.

    Examples
    --------
    >>> H = HalfSpaces.from_box(np.array([-1.0]), np.array([2.0]))
    >>> halfspace_margins(H, np.array([[0.0], [3.0]])).tolist()
    [[2.0, 1.0], [-1.0, 4.0]]
    """
    P = np.atleast_2d(np.asarray(points, dtype=float))
    if H.is_universe:
        return np.zeros((P.shape[0], 0))
    norms = np.linalg.norm(H.A, axis=1)
    with np.errstate(all="ignore"):
        return (H.b[None, :] - P @ H.A.T) / norms[None, :]
