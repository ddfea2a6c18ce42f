"""Private numerics for :mod:`mrverify.tube`: input checks, directed rounding, exact solves.

Soundness model: matrices given as floats are exact data.  Directions
``c' A^j`` are computed in floats together with an elementwise bound on their
rounding error (``gamma_n |X||Y|`` model, inflated); sums and differences are
rounded in the safe direction with the exact TwoSum error; a Fraction becomes a
float by explicit upward or downward rounding.  Certified support bounds live
in :mod:`mrverify.tube._certify`.
"""

from __future__ import annotations

import logging
from fractions import Fraction
from typing import Any

import numpy as np

logger = logging.getLogger(__name__)

U = np.finfo(float).eps / 2.0


def gamma(k: int) -> float:
    """Higham's ``gamma_k = k u / (1 - k u)``, inflated by 2 for the bound's own rounding."""
    return 2.0 * k * U / (1.0 - k * U)


def as_matrix(M: Any, name: str, *, rows: int | None = None, cols: int | None = None,
              vector_as_column: bool = False) -> np.ndarray:
    """Validate a finite 2-D float array, naming the argument in errors."""
    try:
        X = np.array(M, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a numeric matrix, got {type(M).__name__}") from None
    if X.ndim == 1 and vector_as_column:
        X = X.reshape(-1, 1)
    if X.ndim != 2:
        raise ValueError(f"{name} must be a 2-D matrix, got an array of shape {X.shape}")
    if rows is not None and X.shape[0] != rows:
        raise ValueError(f"{name} must have {rows} rows, got shape {X.shape}")
    if cols is not None and X.shape[1] != cols:
        raise ValueError(f"{name} must have {cols} columns, got shape {X.shape}")
    if not np.all(np.isfinite(X)):
        raise ValueError(f"{name} must have finite entries")
    return X


def as_square(M: Any, name: str) -> np.ndarray:
    X = as_matrix(M, name)
    if X.shape[0] != X.shape[1] or X.shape[0] == 0:
        raise ValueError(f"{name} must be a non-empty square matrix, got shape {X.shape}")
    return X


def freeze(X: np.ndarray) -> np.ndarray:
    Y = np.array(X, dtype=float, copy=True)
    Y.setflags(write=False)
    return Y


def _two_sum(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Knuth's TwoSum: ``s = fl(a + b)`` and the exact error ``a + b - s``."""
    with np.errstate(invalid="ignore"):
        s = a + b
        bb = s - a
        err = (a - (s - bb)) + (b - bb)
    return s, np.where(np.isfinite(s), err, 0.0)


def add_up(a: Any, b: Any) -> np.ndarray:
    """Smallest float ``>= a + b`` (exact), elementwise."""
    s, err = _two_sum(np.asarray(a, dtype=float), np.asarray(b, dtype=float))
    return np.where(err > 0, np.nextafter(s, np.inf), s)


def sub_down(a: Any, b: Any) -> np.ndarray:
    """Largest float ``<= a - b`` (exact), elementwise."""
    s, err = _two_sum(np.asarray(a, dtype=float), -np.asarray(b, dtype=float))
    return np.where(err < 0, np.nextafter(s, -np.inf), s)


def inner_hrep(P: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(A, b_in)`` with ``{A x <= b_in} ⊆ P``.

    :class:`mrverify.sets.Polytope` keeps a bracket ``{A x <= b_in} ⊆ P ⊆ {A x <= b}``;
    ``.b`` is the outer side, equal to ``b_in`` for polytopes given by inequalities.
    The bracket has no public accessor yet, hence the private ``_hbracket``.
    """
    if hasattr(P, "_hbracket"):
        A, b_in, _ = P._hbracket()
        return np.asarray(A, dtype=float), np.asarray(b_in, dtype=float)
    return np.asarray(P.A, dtype=float), np.asarray(P.b, dtype=float)


def power_rows(A: np.ndarray, C: np.ndarray, N: int) -> tuple[np.ndarray, np.ndarray]:
    """``D[j] = C A^j`` for ``j < N`` (rows are ``(A^j)' c``) and error bounds ``E[j]``.

    ``|D[j] - C A^j| <= E[j]`` elementwise, in exact arithmetic.
    """
    n = A.shape[0]
    D = np.empty((N,) + C.shape)
    E = np.zeros((N,) + C.shape)
    absA = np.abs(A)
    g = gamma(n + 2)
    if N == 0:
        return D, E
    D[0] = C
    for j in range(1, N):
        D[j] = D[j - 1] @ A
        E[j] = ((E[j - 1] + g * np.abs(D[j - 1])) @ absA) * (1.0 + g)
    return D, E


def product_error(H: np.ndarray, A: np.ndarray, C: np.ndarray) -> np.ndarray:
    """Exact ``|C - H A|`` elementwise (rationals), rounded up to floats."""
    Aq = [[Fraction(v) for v in row] for row in A]
    out = np.zeros(C.shape)
    for i, row in enumerate(H):
        hq = [Fraction(v) for v in row]
        for j in range(A.shape[1]):
            exact = sum((hq[t] * Aq[t][j] for t in range(len(hq)) if hq[t]), Fraction(0))
            out[i, j] = frac_up(abs(Fraction(C[i, j]) - exact))
    return out


def convex_hull(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Extreme points and unit facet normals of ``conv(points)`` (Qhull, floating point).

    Only a *hint*: callers recompute every right-hand side as a certified upper
    bound, so a normal that is slightly off or a lost facet costs tightness, not
    soundness.  Degenerate (lower-dimensional) point sets fall back to
    :mod:`mrverify.sets` (cdd).
    """
    from scipy.spatial import ConvexHull, QhullError

    P = np.unique(np.asarray(points, dtype=float), axis=0)
    n = P.shape[1]
    try:
        if n == 1:
            V = np.array([[P.min()], [P.max()]]) if P.shape[0] > 1 else P
            return np.unique(V, axis=0), np.array([[1.0], [-1.0]])
        hull = ConvexHull(P)
        normals = hull.equations[:, :n]
        normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
        _, idx = np.unique(np.round(normals, 12), axis=0, return_index=True)
        return P[np.sort(hull.vertices)], normals[np.sort(idx)]
    except (QhullError, ValueError):
        from mrverify.sets import Polytope
        Q = Polytope.from_vertices(P).remove_redundancy()
        return np.asarray(Q.vertices, float), np.asarray(Q.A, float)


def frac_up(q: Fraction) -> float:
    f = float(q)
    return float(np.nextafter(f, np.inf)) if Fraction(f) < q else f


def frac_down(q: Fraction) -> float:
    f = float(q)
    return float(np.nextafter(f, -np.inf)) if Fraction(f) > q else f


def solve_exact(M: list[list[Fraction]], rhs: list[Fraction]) -> list[Fraction] | None:
    """Solve the n x s system ``M y = rhs`` exactly (full column rank, consistent) or None."""
    n, s = len(M), len(M[0]) if M else 0
    aug = [row[:] + [r] for row, r in zip(M, rhs, strict=True)]
    piv_rows: list[int] = []
    r = 0
    for c in range(s):
        p = next((i for i in range(r, n) if aug[i][c] != 0), None)
        if p is None:
            return None
        aug[r], aug[p] = aug[p], aug[r]
        for i in range(n):
            if i != r and aug[i][c] != 0:
                f = aug[i][c] / aug[r][c]
                aug[i] = [a - f * b for a, b in zip(aug[i], aug[r], strict=True)]
        piv_rows.append(r)
        r += 1
    if any(aug[i][s] != 0 for i in range(r, n)):
        return None
    return [aug[i][s] / aug[i][i] for i in range(s)]
