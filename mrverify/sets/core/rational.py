"""Exact rational linear algebra: float data as Fractions, exact solves, definiteness.

A float is an exact rational, so converting with :func:`to_fraction` loses
nothing. Non-finite floats have no rational value: converting one raises
:class:`mrverify.errors.SetError` (never a NaN, never a bare ``ValueError``
from ``fractions``).

One behaviour on zero pivots, everywhere: Gaussian elimination looks for a
non-zero pivot further down the column; when the whole column is zero, the
column is a free variable. :func:`solve_exact` then sets it to 0 (any
solution of a consistent system is returned; ``None`` only when the system is
inconsistent), and the symmetric routines (:func:`is_pd_exact`,
:func:`exact_inverse`) report "not positive definite" (a zero pivot of a
symmetric matrix means a singular or indefinite matrix).
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

import numpy as np

from mrverify.errors import SetError

__all__ = ["FracMatrix", "to_fraction", "to_fractions", "dot", "solve_exact", "is_pd_exact",
           "exact_inverse"]

FracMatrix = list[list[Fraction]]


def to_fraction(x: Any) -> Fraction:
    """The exact rational value of the float ``x``.

    Examples
    --------
    >>> to_fraction(0.5)
    Fraction(1, 2)
    >>> to_fraction(float("inf"))
    Traceback (most recent call last):
    ...
    mrverify.errors.SetError: to_fraction: expected a finite number; got inf
    """
    f = float(x)
    if not math.isfinite(f):
        raise SetError(f"to_fraction: expected a finite number; got {f!r}")
    return Fraction(f)


def to_fractions(M: Any) -> FracMatrix:
    """A float matrix (or vector, as one row) as exact rationals, row by row."""
    A = np.atleast_2d(np.asarray(M, dtype=float))
    if not np.all(np.isfinite(A)):
        raise SetError(f"to_fractions: expected finite entries; got {int((~np.isfinite(A)).sum())} "
                       "NaN or infinite")
    return [[Fraction(x) for x in row] for row in A.tolist()]


def dot(a: list[Fraction], b: list[Fraction]) -> Fraction:
    """Exact ``a . b``."""
    return sum((x * y for x, y in zip(a, b, strict=True)), Fraction(0))


def solve_exact(M: FracMatrix, rhs: list[Fraction]) -> list[Fraction] | None:
    """A solution of ``M y = rhs`` (any shape), or ``None`` when it is inconsistent.

    Free variables (columns with no non-zero pivot) are set to 0.

    Examples
    --------
    >>> F = Fraction
    >>> solve_exact([[F(2), F(0)], [F(0), F(0)]], [F(1), F(0)])  # zero column: free, set to 0
    [Fraction(1, 2), Fraction(0, 1)]
    >>> solve_exact([[F(1)], [F(1)]], [F(1), F(2)]) is None  # inconsistent
    True
    """
    rows = len(M)
    cols = len(M[0]) if M else 0
    T = [list(M[i]) + [rhs[i]] for i in range(rows)]
    piv_cols: list[int] = []
    r = 0
    for c in range(cols):
        p = next((i for i in range(r, rows) if T[i][c] != 0), None)
        if p is None:
            continue
        T[r], T[p] = T[p], T[r]
        T[r] = [x / T[r][c] for x in T[r]]
        for i in range(rows):
            if i != r and T[i][c] != 0:
                f = T[i][c]
                T[i] = [x - f * y for x, y in zip(T[i], T[r], strict=True)]
        piv_cols.append(c)
        r += 1
    if any(T[i][cols] != 0 for i in range(r, rows)):
        return None
    y = [Fraction(0)] * cols
    for i, c in enumerate(piv_cols):
        y[c] = T[i][cols]
    return y


def is_pd_exact(M: FracMatrix) -> bool:
    """Whether the symmetric rational matrix ``M`` is positive definite (all LDL' pivots > 0)."""
    M = [row[:] for row in M]
    n = len(M)
    for k in range(n):
        piv = M[k][k]
        if piv <= 0:
            return False
        for i in range(k + 1, n):
            f = M[i][k] / piv
            if f:
                M[i] = [x - f * y for x, y in zip(M[i], M[k], strict=True)]
    return True


def exact_inverse(Q: np.ndarray) -> FracMatrix | None:
    """Exact inverse of the symmetric part of ``Q``, or ``None`` if it is not positive definite.

    Gaussian elimination in rationals without pivoting: for a symmetric
    matrix, all pivots positive is equivalent to positive definiteness.

    Examples
    --------
    >>> import numpy as np
    >>> exact_inverse(np.array([[4.0, 0.0], [0.0, 0.5]]))
    [[Fraction(1, 4), Fraction(0, 1)], [Fraction(0, 1), Fraction(2, 1)]]
    >>> exact_inverse(np.array([[1.0, 2.0], [2.0, 1.0]])) is None
    True
    """
    F = to_fractions(Q)
    n = len(F)
    M = [[(F[i][j] + F[j][i]) / 2 for j in range(n)] + [Fraction(int(i == j)) for j in range(n)]
         for i in range(n)]
    for k in range(n):
        piv = M[k][k]
        if piv <= 0:
            return None
        M[k] = [x / piv for x in M[k]]
        for i in range(n):
            if i != k and M[i][k] != 0:
                f = M[i][k]
                M[i] = [x - f * y for x, y in zip(M[i], M[k], strict=True)]
    return [row[n:] for row in M]
