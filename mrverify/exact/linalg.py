"""Exact linear algebra on lists of Fractions, and elementwise rational balls.

One behaviour on zero pivots, everywhere: Gaussian elimination looks for a
non-zero pivot further down the column; when the whole column is zero, the
column is a free variable. :func:`solve_exact` then sets it to 0 (any solution
of a consistent system is returned; ``None`` only when the system is
inconsistent). The symmetric routines eliminate without pivoting (an LDL'):
:func:`is_pd` and :func:`inverse_pd` report "not positive definite" at the
first pivot ``<= 0``; :func:`is_psd` allows a zero pivot only when the rest of
its column (and row) is zero, as it is for a PSD matrix with a zero diagonal
entry. These routines take a symmetric matrix; :func:`inverse_pd` inverts the
symmetric part of what it is given.

A :class:`Ball` is a matrix of intervals ``[C - R, C + R]`` with rational
centre ``C`` and radius ``R >= 0``; products with rational vectors are exact
(``c' M`` lies in ``c'C ± |c|'R``).

Examples
--------
>>> from fractions import Fraction as F
>>> L, d = ldl([[F(4), F(2)], [F(2), F(3)]])
>>> L, d
([[Fraction(1, 1), Fraction(0, 1)], [Fraction(1, 2), Fraction(1, 1)]], [Fraction(4, 1), Fraction(2, 1)])
>>> inverse_pd([[F(4), F(0)], [F(0), F(1, 2)]])
[[Fraction(1, 4), Fraction(0, 1)], [Fraction(0, 1), Fraction(2, 1)]]
>>> is_psd([[F(1), F(1)], [F(1), F(1)]]), is_psd([[F(0), F(1)], [F(1), F(0)]])
(True, False)
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from fractions import Fraction
from functools import cached_property
from typing import Any

import numpy as np
from flint import fmpq, fmpq_mat

from .rationals import to_fraction, to_fractions

__all__ = ["ZERO", "Ball", "FracMatrix", "dot", "inverse", "inverse_pd", "is_pd", "is_psd",
           "is_symmetric", "ldl", "mat_abs", "mat_add", "mat_mul", "quad", "row_times",
           "solve_exact", "symmetric_part", "vec_abs"]

FracMatrix = list[list[Fraction]]
ZERO = Fraction(0)


def dot(a: Sequence, b: Sequence) -> Fraction:
    """Exact inner product."""
    return sum((x * y for x, y in zip(a, b, strict=True) if x and y), ZERO)


def quad(M: Sequence[Sequence], a: Sequence) -> Fraction:
    """Exact ``a' M a``."""
    return dot(a, [dot(row, a) for row in M])


def vec_abs(v: list) -> list:
    """Elementwise ``|v|``."""
    return [abs(x) for x in v]


def mat_abs(M: list) -> list:
    """Elementwise ``|M|``."""
    return [[abs(x) for x in row] for row in M]


def mat_add(P: list, Q: list) -> list:
    """Exact ``P + Q``."""
    return [[a + b for a, b in zip(r, s, strict=True)] for r, s in zip(P, Q, strict=True)]


def mat_mul(P: list, Q: list) -> list:
    """Exact ``P Q``."""
    cols = list(zip(*Q, strict=True))
    return [[dot(row, list(c)) for c in cols] for row in P]


def row_times(v: list, M: list) -> list:
    """Exact ``v' M``."""
    out = [ZERO] * len(M[0])
    for x, row in zip(v, M, strict=True):
        if x:
            for j, y in enumerate(row):
                if y:
                    out[j] += x * y
    return out


def is_symmetric(M: Sequence[Sequence]) -> bool:
    """Whether ``M == M'`` exactly."""
    n = len(M)
    return all(M[i][j] == M[j][i] for i in range(n) for j in range(i + 1, n))


def _as_fractions(M: Any) -> FracMatrix:
    if isinstance(M, np.ndarray):
        return to_fractions(M)
    return [[to_fraction(x) for x in row] for row in M]


def symmetric_part(M: Any) -> FracMatrix:
    """Exact ``(M + M') / 2`` of a rational (or float) square matrix."""
    F = _as_fractions(M)
    n = len(F)
    return [[(F[i][j] + F[j][i]) / 2 for j in range(n)] for i in range(n)]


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


def _pivots(M: Sequence[Sequence], L: FracMatrix | None = None) -> Iterator[Fraction | None]:
    """The LDL' pivots of a symmetric ``M`` in order (elimination without pivoting).

    A zero pivot whose column (or row) below / right of it is not zero has no LDL'
    without pivoting (``M`` is then indefinite): it yields ``None`` and stops. A zero
    pivot with a zero column is skipped (its column of ``L`` is the unit vector). When
    ``L`` is given (an identity of the size of ``M``), its multipliers are filled in.
    """
    A = [[Fraction(x) for x in row] for row in M]
    n = len(A)
    for k in range(n):
        piv = A[k][k]
        if piv == 0:
            if any(A[i][k] != 0 or A[k][i] != 0 for i in range(k + 1, n)):
                yield None
                return
            yield piv
            continue
        yield piv
        for i in range(k + 1, n):
            f = A[i][k] / piv
            if f:
                if L is not None:
                    L[i][k] = f
                Ai, Ak = A[i], A[k]
                for j in range(k + 1, n):
                    if Ak[j]:
                        Ai[j] -= f * Ak[j]


def ldl(M: Sequence[Sequence]) -> tuple[FracMatrix, list[Fraction]] | None:
    """``(L, d)`` with ``M = L diag(d) L'`` (``L`` unit lower triangular), exactly.

    ``M`` is symmetric. ``None`` when elimination without pivoting meets a zero
    pivot with a non-zero entry below it (then ``M`` is indefinite).
    """
    n = len(M)
    L = [[Fraction(int(i == j)) for j in range(n)] for i in range(n)]
    d = []
    for piv in _pivots(M, L):
        if piv is None:
            return None
        d.append(piv)
    return L, d


def is_pd(M: Sequence[Sequence]) -> bool:
    """Whether the symmetric rational ``M`` is positive definite (every LDL' pivot > 0).

    Examples
    --------
    >>> F = Fraction
    >>> is_pd([[F(2), F(1)], [F(1), F(1)]]), is_pd([[F(1), F(2)], [F(2), F(1)]])
    (True, False)
    """
    for piv in _pivots(M):
        if piv is None or piv <= 0:
            return False
    return True


def is_psd(M: Sequence[Sequence]) -> bool:
    """Whether the symmetric rational ``M`` is positive semidefinite (LDL' pivots >= 0).

    A zero pivot is allowed only with a zero column (a PSD matrix with a zero
    diagonal entry has that row and column zero).
    """
    for piv in _pivots(M):
        if piv is None or piv < 0:
            return False
    return True


def inverse_pd(M: Any) -> FracMatrix | None:
    """Exact inverse of the symmetric part of ``M``, or ``None`` if it is not positive definite.

    ``M`` holds Fractions (or floats, taken exactly). Gauss-Jordan without
    pivoting: for a symmetric matrix, every pivot positive is equivalent to
    positive definiteness.

    Examples
    --------
    >>> import numpy as np
    >>> inverse_pd(np.array([[4.0, 0.0], [0.0, 0.5]]))
    [[Fraction(1, 4), Fraction(0, 1)], [Fraction(0, 1), Fraction(2, 1)]]
    >>> inverse_pd(np.array([[1.0, 2.0], [2.0, 1.0]])) is None
    True
    """
    S = symmetric_part(M)
    return inverse(S) if is_pd(S) else None


def inverse(M: Any) -> FracMatrix:
    """Exact inverse of a non-singular square rational matrix (Gauss-Jordan, row pivoting).

    Raises
    ------
    ZeroDivisionError
        ``M`` is singular.

    Examples
    --------
    >>> F = Fraction
    >>> inverse([[F(0), F(1)], [F(2), F(0)]])
    [[Fraction(0, 1), Fraction(1, 2)], [Fraction(1, 1), Fraction(0, 1)]]
    """
    F = _as_fractions(M)
    n = len(F)
    W = [F[i] + [Fraction(int(i == j)) for j in range(n)] for i in range(n)]
    for k in range(n):
        p = next((i for i in range(k, n) if W[i][k] != 0), None)
        if p is None:
            raise ZeroDivisionError(f"inverse: the {n}x{n} matrix is singular (column {k})")
        W[k], W[p] = W[p], W[k]
        piv = W[k][k]
        W[k] = [x / piv for x in W[k]]
        for i in range(n):
            if i != k and W[i][k] != 0:
                f = W[i][k]
                W[i] = [x - f * y for x, y in zip(W[i], W[k], strict=True)]
    return [row[n:] for row in W]


def _fmpq_mat(M: list) -> fmpq_mat:
    return fmpq_mat(len(M), len(M[0]), [fmpq(x.numerator, x.denominator) for row in M for x in row])


def _fmpq_row(v: list, n: int) -> fmpq_mat:
    return fmpq_mat(1, n, [fmpq(Fraction(x).numerator, Fraction(x).denominator) for x in v])


def _from_fmpq_row(M: fmpq_mat) -> list:
    return [Fraction(int(x.p), int(x.q)) for x in M.entries()]


@dataclass(frozen=True)
class Ball:
    """Elementwise ball ``{M : |M - centre| <= radius}`` of rational matrices."""

    centre: list
    radius: list

    def float_centre(self) -> np.ndarray:
        return np.array([[float(x) for x in row] for row in self.centre])

    def row_image(self, mid: list, rad: list) -> tuple[list, list]:
        """Ball of ``v' M`` over ``v ∈ mid ± rad`` and ``M`` in this ball (exact, outer).

        The same rationals as :func:`row_times` gives, computed in python-flint's ``fmpq_mat``
        (the centre and radius converted once per ball): an iteration calls this at every step.
        """
        C, absC, R = self._flint
        n = len(mid)
        m = _fmpq_row(mid, n) * C
        r = _fmpq_row(vec_abs(mid), n) * R
        if any(rad):
            rq = _fmpq_row(rad, n)
            r = r + rq * absC + rq * R
        return _from_fmpq_row(m), _from_fmpq_row(r)

    @cached_property
    def _flint(self) -> tuple:
        return (_fmpq_mat(self.centre), _fmpq_mat(mat_abs(self.centre)), _fmpq_mat(self.radius))

    def col_image(self, mid: list, rad: list) -> tuple[list, list]:
        """Ball of ``M v`` over ``v ∈ mid ± rad`` and ``M`` in this ball."""
        m = [dot(row, mid) for row in self.centre]
        r = [dot(row, vec_abs(mid)) for row in self.radius]
        if any(rad):
            r = [a + dot(row_c, rad) + dot(row_r, rad)
                 for a, row_c, row_r in zip(r, mat_abs(self.centre), self.radius, strict=True)]
        return m, r
