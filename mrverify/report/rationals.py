"""The certificate's exact rationals, read as floats for drawing only.

Nothing here decides a verdict: the checker (:mod:`mrverify.check`) verifies
the rationals exactly; a figure only needs them to a pixel.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

__all__ = ["to_float", "vector", "matrix", "polytope", "short"]


def to_float(q) -> float:
    """A rational string (``"-7399/1000"``) or ``None`` as a float (``nan`` for ``None``).

    Examples
    --------
    >>> to_float("-1/4"), to_float("3")
    (-0.25, 3.0)
    """
    if q is None:
        return float("nan")
    return float(Fraction(q))


def vector(v) -> np.ndarray:
    """A list of rational strings as a float array."""
    return np.array([to_float(q) for q in v], dtype=float)


def matrix(m) -> np.ndarray:
    """A list of rows of rational strings as a 2-D float array (``(0, 0)`` when empty)."""
    if not m:
        return np.zeros((0, 0))
    return np.array([[to_float(q) for q in row] for row in m], dtype=float)


def polytope(p: dict | None, n: int) -> tuple[np.ndarray, np.ndarray] | None:
    """``{"A", "b"}`` of the certificate as float arrays ``(A (m, n), b (m,))``, or ``None``."""
    if p is None:
        return None
    a = matrix(p["A"]) if p["A"] else np.zeros((0, n))
    return a.reshape(-1, n), vector(p["b"])


def short(q, digits: int = 6) -> str:
    """A rational as a short decimal for tables (``"1/3"`` -> ``"0.333333"``).

    Examples
    --------
    >>> short("1/3"), short(None)
    ('0.333333', '—')
    """
    if q is None:
        return "—"
    return f"{to_float(q):.{digits}g}"
