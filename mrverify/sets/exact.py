"""Exact rational re-checks of set claims.

A float is an exact rational (``fractions.Fraction(0.1)`` is the binary value
actually stored), so a claim about float data — "every vertex satisfies every
row", "the ellipsoid lies in every half-space" — can be decided exactly, with
no rounding at all.  These checks are slow (pure Python) but independent of
numpy, LAPACK and cdd: use them to certify results, and in tests.

Examples
--------
>>> import numpy as np
>>> from mrverify.sets.exact import points_in_hrep_exact
>>> points_in_hrep_exact(np.array([[0.1, 0.2]]), np.array([[1.0, 1.0]]), np.array([0.3]))
False
>>> 0.1 + 0.2 <= 0.3  # float rounding says the opposite of the exact answer
False
>>> points_in_hrep_exact(np.array([[0.1, 0.2]]), np.array([[1.0, 1.0]]), np.array([0.30000000000000004]))
True
"""

from __future__ import annotations

from fractions import Fraction
from typing import TYPE_CHECKING

import numpy as np

from mrverify.exact import FracMatrix, dot, solve_exact, to_fractions
from mrverify.exact import inverse_pd as exact_inverse
from mrverify.exact import is_pd as is_pd_exact

from ._validate import SetError, as_matrix, as_vector

if TYPE_CHECKING:
    from .polytope import Polytope

__all__ = [
    "points_in_hrep_exact",
    "polytope_contains_exact",
    "ellipsoid_in_halfspaces_exact",
    "exact_inverse",
    "halfspace_rows_exact",
    "support_lower_rows_exact",
    "is_pd_exact",
    "image_in_ellipsoid_exact",
    "point_in_hull_exact",
]
# exact_inverse and is_pd_exact are mrverify.exact's inverse_pd and is_pd (the one home of exact algebra)

_fr = to_fractions
_dot = dot


def points_in_hrep_exact(V: np.ndarray, A: np.ndarray, b: np.ndarray) -> bool:
    """Whether every row of ``V`` satisfies ``A v <= b`` exactly.

    Parameters
    ----------
    V : (k, n) array of points.
    A : (m, n) array.
    b : (m,) array.

    Returns
    -------
    bool

    Examples
    --------
    >>> import numpy as np
    >>> A = np.vstack([np.eye(2), -np.eye(2)]); b = np.ones(4)
    >>> points_in_hrep_exact(np.array([[1.0, -1.0], [0.5, 0.0]]), A, b)
    True
    >>> points_in_hrep_exact(np.array([[1.0 + 2**-52, 0.0]]), A, b)
    False
    """
    A = as_matrix(A, "A")
    n = A.shape[1]
    V = as_matrix(V, "V", expected=f"(k, {n})", cols=n)
    b = as_vector(b, "b", expected=f"({A.shape[0]},)", size=A.shape[0], allow_inf=True)
    rows = list(zip(_fr(A) if A.shape[0] else [], b.tolist(), strict=True))
    for v in _fr(V) if V.shape[0] else []:
        for a, bi in rows:
            if bi == np.inf:
                continue
            if bi == -np.inf or _dot(a, v) > Fraction(bi):
                return False
    return True


def polytope_contains_exact(outer: Polytope, inner_vertices: np.ndarray) -> bool:
    """Whether every point of ``inner_vertices`` satisfies the H-rows of ``outer`` exactly.

    Uses ``outer.A`` and ``outer.b`` (for a polytope built from vertices these
    are its outer H-representation).

    Examples
    --------
    >>> import numpy as np
    >>> from mrverify.sets import Polytope
    >>> P = Polytope.from_box(lower=[-1, -1], upper=[1, 1])
    >>> polytope_contains_exact(P, np.array([[1.0, 1.0], [-1.0, 0.0]]))
    True
    """
    return points_in_hrep_exact(inner_vertices, outer.A, outer.b)


def halfspace_rows_exact(
    Qinv: FracMatrix, center: np.ndarray, A: np.ndarray, b: np.ndarray
) -> np.ndarray:
    """Per row ``i``: whether ``{x : (x-c)' Q (x-c) <= 1} subset {a_i x <= b_i}`` exactly.

    The ellipsoid's support in direction ``a`` is ``a'c + sqrt(a' Q^{-1} a)``;
    the row holds iff ``b_i - a'c >= 0`` and ``(b_i - a'c)^2 >= a' Q^{-1} a``.
    """
    c = [Fraction(float(x)) for x in center]
    out = np.zeros(A.shape[0], dtype=bool)
    for i, (a, bi) in enumerate(zip(_fr(A) if A.shape[0] else [], b.tolist(), strict=True)):
        if bi == np.inf:
            out[i] = True
            continue
        if not np.isfinite(bi):
            continue
        gap = Fraction(bi) - _dot(a, c)
        if gap < 0:
            continue
        qa = [_dot(row, a) for row in Qinv]
        out[i] = gap * gap >= _dot(a, qa)
    return out


def support_lower_rows_exact(
    Qinv: FracMatrix, center: np.ndarray, A: np.ndarray, lo: np.ndarray
) -> np.ndarray:
    """Per row ``i``: whether ``lo_i <= a_i'c + sqrt(a_i' Q^{-1} a_i)`` (the support), exactly."""
    c = [Fraction(float(x)) for x in center]
    out = np.zeros(A.shape[0], dtype=bool)
    for i, (a, li) in enumerate(zip(_fr(A) if A.shape[0] else [], lo.tolist(), strict=True)):
        if li == -np.inf:
            out[i] = True
            continue
        if not np.isfinite(li):
            continue
        gap = Fraction(li) - _dot(a, c)
        out[i] = gap <= 0 or gap * gap <= _dot(a, [_dot(row, a) for row in Qinv])
    return out


def ellipsoid_in_halfspaces_exact(
    Q: np.ndarray, center: np.ndarray, A: np.ndarray, b: np.ndarray
) -> bool:
    """Whether ``{x : (x-c)' Q (x-c) <= 1}`` lies in every half-space ``a_i x <= b_i``, exactly.

    ``Q^{-1}`` is computed exactly in rationals from the float entries of
    ``Q`` (its symmetric part); returns ``False`` if ``Q`` is not positive
    definite.

    Parameters
    ----------
    Q : (n, n) array, the ellipsoid's (positive definite) matrix.
    center : (n,) array.
    A : (m, n) array.
    b : (m,) array.

    Examples
    --------
    >>> import numpy as np
    >>> Q = np.diag([1.0, 4.0])  # semi-axes 1 and 0.5
    >>> A = np.array([[1.0, 0.0], [0.0, 1.0]])
    >>> ellipsoid_in_halfspaces_exact(Q, np.zeros(2), A, np.array([1.0, 0.5]))
    True
    >>> ellipsoid_in_halfspaces_exact(Q, np.zeros(2), A, np.array([1.0, 0.4999]))
    False
    """
    Q = as_matrix(Q, "Q", expected="(n, n)")
    n = Q.shape[0]
    if Q.shape != (n, n):
        raise SetError(f"Q must be a square array of shape (n, n); got shape {Q.shape}")
    center = as_vector(center, "center", expected=f"({n},)", size=n)
    A = as_matrix(A, "A", expected=f"(m, {n})", cols=n)
    b = as_vector(b, "b", expected=f"({A.shape[0]},)", size=A.shape[0], allow_inf=True)
    Qinv = exact_inverse(Q)
    if Qinv is None:
        return False
    return bool(np.all(halfspace_rows_exact(Qinv, center, A, b)))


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
    lam = solve_exact(M, rhs)
    return lam is not None and all(x >= 0 for x in lam)
