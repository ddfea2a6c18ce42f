"""Vectorised h_e, h_x and half-space margins for logging and monitoring."""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np
import sympy

from mrverify.design.schema import Design, HalfSpaces
from mrverify.design.symbolic import make_symbols

__all__ = ["constraint_labels", "h_e_function", "h_x_function", "halfspace_margins",
           "point_functions"]

ArrayFn = Callable[[np.ndarray], np.ndarray]


@functools.lru_cache(maxsize=64)
def _lambdified(expr: sympy.Expr, syms: tuple[sympy.Symbol, ...]) -> Callable:
    """``expr`` as a numpy function of ``syms``, compiled once per (expression, symbols)."""
    return sympy.lambdify(list(syms), expr, modules="numpy", cse=True)


@functools.lru_cache(maxsize=64)
def _vectorise(expr: sympy.Expr, syms: tuple[sympy.Symbol, ...]) -> ArrayFn:
    """Compiled once per (expression, symbols)."""
    fn = _lambdified(expr, syms)

    def evaluate(points: np.ndarray) -> np.ndarray:
        P = np.atleast_2d(np.asarray(points, dtype=float))
        with np.errstate(all="ignore"):   # non-finite states are reported as events, not warnings
            values = np.asarray(fn(*P.T), dtype=float)
        return np.broadcast_to(values, P.shape[:1]).copy()

    return evaluate


#: (h_e, h_x) per design object (designs are immutable); the sympy lookups behind
#: them cost tens of microseconds, which a campaign pays several times per trial
_BY_DESIGN: dict[int, tuple] = {}


def _functions(design: Design) -> tuple[ArrayFn, ArrayFn | None]:
    hit = _BY_DESIGN.get(id(design))
    if hit is None or hit[0] is not design:
        h_e = _vectorise(design.S_e.h_e, make_symbols([f"e_{s}" for s in design.states]))
        h_x = None if design.h_x is None else _vectorise(design.h_x, make_symbols(design.states))
        if len(_BY_DESIGN) >= 64:
            _BY_DESIGN.clear()
        hit = _BY_DESIGN[id(design)] = (design, h_e, h_x)
    return hit[1], hit[2]


def h_e_function(design: Design) -> ArrayFn:
    """``E (M, n) -> h_e(E) (M,)`` for errors ``e = x - x_bar``.

    Examples
    --------
    >>> from mrverify.design import load_embedded
    >>> h_e_function(load_embedded())(np.zeros((2, 4))).tolist()
    [1.0, 1.0]
    """
    return _functions(design)[0]


def h_x_function(design: Design) -> ArrayFn | None:
    """``X (M, n) -> h_x(X) (M,)``, or None when the design has no h_x.

    Examples
    --------
    >>> from mrverify.design import load_embedded
    >>> h_x_function(load_embedded()) is None
    True
    """
    return _functions(design)[1]


def point_functions(design: Design) -> tuple[Callable[[np.ndarray], float],
                                             Callable[[np.ndarray], float] | None]:
    """``(h_e, h_x)`` at one point: ``x (n,) -> float`` (``h_x`` None when the design has none).

    The same compiled expressions as :func:`h_e_function` and :func:`h_x_function`, called
    on the point's entries without the array handling (for loops over single points, such
    as a bisection); values of non-finite points are not defined.

    Examples
    --------
    >>> from mrverify.design import load_embedded
    >>> h_e, h_x = point_functions(load_embedded())
    >>> h_e(np.zeros(4)), h_x
    (1.0, None)
    """
    fe = _lambdified(design.S_e.h_e, make_symbols([f"e_{s}" for s in design.states]))
    fx = None if design.h_x is None else _lambdified(design.h_x, make_symbols(design.states))

    def h_e(e: np.ndarray) -> float:
        return float(fe(*e))

    def h_x(x: np.ndarray) -> float:
        return float(fx(*x))

    return h_e, (None if fx is None else h_x)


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


def _num(value: float) -> str:
    return f"{value:.6g}"


def constraint_labels(H: HalfSpaces, names) -> tuple[str, ...]:
    """Each row ``a . p <= b`` of ``H`` in the variables ``names``, as a readable inequality.

    A row on one variable reads ``theta <= 0.78`` or ``theta >= -0.78``; any other
    row reads ``0.5*p_x - theta <= 1``.

    Examples
    --------
    >>> H = HalfSpaces.from_box(np.array([-0.78]), np.array([0.78]))
    >>> constraint_labels(H, ["theta"])
    ('theta <= 0.78', 'theta >= -0.78')
    >>> constraint_labels(HalfSpaces(np.array([[0.5, -1.0]]), np.array([1.0])), ["p_x", "theta"])
    ('0.5*p_x - theta <= 1',)
    """
    key = (id(H), tuple(names))
    hit = _LABELS.get(key)
    if hit is not None and hit[0] is H:
        return hit[1]
    labels = _labels(H, list(names))
    if len(_LABELS) >= 256:
        _LABELS.clear()
    _LABELS[key] = (H, labels)
    return labels


#: constraint_labels per (set object, names): sets are immutable
_LABELS: dict[tuple, tuple] = {}


def _labels(H: HalfSpaces, names: list) -> tuple[str, ...]:
    if len(names) != H.dim:
        raise ValueError(f"names must have one entry per column of the set ({H.dim}); "
                         f"got {len(names)}: {names}")
    labels = []
    for a, b in zip(np.asarray(H.A, dtype=float), np.asarray(H.b, dtype=float), strict=True):
        nz = np.flatnonzero(a)
        if len(nz) == 1:
            i = int(nz[0])
            sign = "<=" if a[i] > 0 else ">="
            labels.append(f"{names[i]} {sign} {_num(b / a[i] + 0.0)}")
            continue
        terms = []
        for i in nz:
            c = float(a[i])
            mag = "" if abs(c) == 1.0 else f"{_num(abs(c))}*"
            op = ("-" if c < 0 else "") if not terms else (" - " if c < 0 else " + ")
            terms.append(f"{op}{mag}{names[i]}")
        labels.append(f"{''.join(terms) or '0'} <= {_num(b + 0.0)}")
    return tuple(labels)
