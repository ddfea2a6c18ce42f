"""Exact rational linear algebra behind :mod:`mrverify.sets.exact` (PD tests, hull certificates)."""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from .exact import FracMatrix, _dot, _fr, exact_inverse

__all__ = ["is_pd_exact", "image_in_ellipsoid_exact", "point_in_hull_exact"]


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


def image_in_ellipsoid_exact(
    Q: np.ndarray, center: np.ndarray, M: np.ndarray, offset: np.ndarray,
    Q_out: np.ndarray, center_out: np.ndarray, eta: float,
) -> bool:
    """Sufficient exact test of ``M E(Q, center) + offset  subset  E(Q_out, center_out)``.

    With ``d = M center + offset - center_out`` (exact), it checks
    ``d' Q_out d <= eta^2`` and ``(1 - eta)^2 Q_out^{-1} - M Q^{-1} M'``
    positive definite; together these imply the inclusion (triangle
    inequality in the ``Q_out`` norm).

    Examples
    --------
    >>> import numpy as np
    >>> from mrverify.sets.exact import image_in_ellipsoid_exact
    >>> I = np.eye(2)
    >>> image_in_ellipsoid_exact(I, np.zeros(2), I, np.zeros(2), 0.9 * I, np.zeros(2), 0.01)
    True
    >>> image_in_ellipsoid_exact(I, np.zeros(2), I, np.zeros(2), 1.1 * I, np.zeros(2), 0.01)
    False
    """
    Qinv = exact_inverse(Q)
    S2 = exact_inverse(Q_out)
    if Qinv is None or S2 is None or not 0 < eta < 1:
        return False
    Mf = _fr(M)
    Qo = _fr(Q_out)
    c = [Fraction(float(x)) for x in center]
    d = [_dot(row, c) + Fraction(float(o)) - Fraction(float(co))
         for row, o, co in zip(Mf, offset, center_out, strict=True)]
    e = Fraction(eta)
    if _dot(d, [_dot(row, d) for row in Qo]) > e * e:
        return False
    MS = [[_dot(row, [Qinv[k][j] for k in range(len(Qinv))]) for j in range(len(Qinv))]
          for row in Mf]
    S1 = [[_dot(ms, mj) for mj in Mf] for ms in MS]
    w = (1 - e) ** 2
    D = [[w * S2[i][j] - S1[i][j] for j in range(len(S2))] for i in range(len(S2))]
    return is_pd_exact(D)


def _solve_exact(M: FracMatrix, rhs: list[Fraction]) -> list[Fraction] | None:
    """A solution of ``M y = rhs`` (rows may outnumber columns), or ``None`` if inconsistent."""
    rows, cols = len(M), len(M[0]) if M else 0
    T = [M[i][:] + [rhs[i]] for i in range(rows)]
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


def point_in_hull_exact(q: np.ndarray, V: np.ndarray, support: np.ndarray) -> bool:
    """Whether ``q`` is a convex combination of the rows ``V[support]``, decided exactly.

    ``support`` is a hint (e.g. the non-zero weights of an LP); the weights
    are recomputed exactly and must be non-negative and sum to one.

    Examples
    --------
    >>> import numpy as np
    >>> from mrverify.sets.exact import point_in_hull_exact
    >>> V = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    >>> point_in_hull_exact(np.array([0.25, 0.25]), V, np.arange(3))
    True
    >>> point_in_hull_exact(np.array([0.75, 0.5]), V, np.arange(3))
    False
    """
    S = _fr(V[np.asarray(support, dtype=int)])
    if not S:
        return False
    n = len(S[0])
    M = [[S[j][i] for j in range(len(S))] for i in range(n)] + [[Fraction(1)] * len(S)]
    rhs = [Fraction(float(x)) for x in q] + [Fraction(1)]
    lam = _solve_exact(M, rhs)
    return lam is not None and all(x >= 0 for x in lam)
