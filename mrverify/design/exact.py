"""Exact rational linear algebra on the design file's own numbers.

The design floor decides what it refuses (a weight that is not positive
definite, an S_e_outer that does not contain S_e) exactly, in
:class:`fractions.Fraction`, on the decimal values the user wrote
(:attr:`mrverify.design.Design.exact`), with no float tolerance.

This is the design reader's own minimal copy of exact algebra; why it is not
:mod:`mrverify.exact` (the generator's one home of it) is said there.

Examples
--------
>>> from fractions import Fraction as F
>>> inverse_pd([[F(4), F(0)], [F(0), F(1, 2)]])
((Fraction(1, 4), Fraction(0, 1)), (Fraction(0, 1), Fraction(2, 1)))
>>> is_psd([[F(1), F(1)], [F(1), F(1)]]), is_psd([[F(0), F(1)], [F(1), F(0)]])
(True, False)
"""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction

import sympy

__all__ = ["inverse_pd", "is_psd", "is_symmetric", "dot", "quad", "to_sympy"]

Matrix = Sequence[Sequence[Fraction]]


def to_sympy(value: object) -> sympy.Rational:
    """A rational (a Fraction, an int, a decimal string) as a sympy Rational, exactly."""
    q = Fraction(value) if not isinstance(value, Fraction) else value
    return sympy.Rational(q.numerator, q.denominator)


def dot(a: Sequence[Fraction], b: Sequence[Fraction]) -> Fraction:
    """Exact inner product."""
    return sum((x * y for x, y in zip(a, b, strict=True)), Fraction(0))


def quad(M: Matrix, a: Sequence[Fraction]) -> Fraction:
    """Exact ``a' M a``."""
    return dot(a, [dot(row, a) for row in M])


def is_symmetric(M: Matrix) -> bool:
    """Whether ``M == M'`` exactly."""
    n = len(M)
    return all(M[i][j] == M[j][i] for i in range(n) for j in range(i + 1, n))


def inverse_pd(M: Matrix) -> tuple[tuple[Fraction, ...], ...] | None:
    """Exact inverse of a symmetric ``M``, or None when ``M`` is not positive definite.

    Gauss-Jordan without pivoting: for a symmetric matrix, every pivot
    positive is equivalent to positive definiteness.
    """
    n = len(M)
    W = [[Fraction(x) for x in M[i]] + [Fraction(int(i == j)) for j in range(n)] for i in range(n)]
    for k in range(n):
        piv = W[k][k]
        if piv <= 0:
            return None
        W[k] = [x / piv for x in W[k]]
        for i in range(n):
            if i != k and W[i][k] != 0:
                f = W[i][k]
                W[i] = [x - f * y for x, y in zip(W[i], W[k], strict=True)]
    return tuple(tuple(row[n:]) for row in W)


def is_psd(M: Matrix) -> bool:
    """Whether a symmetric ``M`` is positive semidefinite, exactly.

    Symmetric elimination: a negative pivot means indefinite; a zero pivot
    is allowed only with a zero row (a PSD matrix with a zero diagonal entry
    has that row and column zero).
    """
    S = [[Fraction(x) for x in row] for row in M]
    n = len(S)
    for k in range(n):
        piv = S[k][k]
        if piv < 0:
            return False
        if piv == 0:
            if any(S[k][j] != 0 for j in range(k + 1, n)):
                return False
            continue
        for i in range(k + 1, n):
            if S[i][k] != 0:
                f = S[i][k] / piv
                for j in range(k, n):
                    S[i][j] -= f * S[k][j]
    return True
