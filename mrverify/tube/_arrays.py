"""Private helpers of :mod:`mrverify.tube`: argument checks, matrix powers with error bounds.

Soundness model: matrices given as floats are exact data. Directions
``c' A^j`` are computed in floats together with an elementwise bound on their
rounding error (``gamma_n |X||Y|`` model, doubled); every rounding that
decides a bound goes through the one soundness core,
:mod:`mrverify.sets.core`. Certified support bounds live in
:mod:`mrverify.tube._certify`.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np

from mrverify.errors import SetError
from mrverify.exact import to_fractions
from mrverify.sets import Polytope, _validate
from mrverify.sets.core import float_up, gamma

logger = logging.getLogger(__name__)


as_matrix = _validate.as_matrix   # one validation for sets and tube: SetError naming the argument
as_square = _validate.as_square
freeze = _validate.readonly


def inner_hrep(P: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(A, b_in)`` with ``{A x <= b_in} ⊆ P`` (:meth:`mrverify.sets.Polytope.inner_hrep`).

    Raises
    ------
    SetError
        When ``P`` is not a :class:`~mrverify.sets.Polytope` (no duck-typed fallback:
        the inner side is what makes a tightening sound).
    """
    if not isinstance(P, Polytope):
        raise SetError(f"expected a Polytope (its inner H-representation); got {type(P).__name__}")
    A, b_in = P.inner_hrep()
    return np.asarray(A, dtype=float), np.asarray(b_in, dtype=float)


def power_rows(A: np.ndarray, C: np.ndarray, N: int) -> tuple[np.ndarray, np.ndarray]:
    """``D[j] = C A^j`` for ``j < N`` (rows are ``(A^j)' c``) and error bounds ``E[j]``.

    ``|D[j] - C A^j| <= E[j]`` elementwise, in exact arithmetic.
    """
    n = A.shape[0]
    D = np.empty((N,) + C.shape)
    E = np.zeros((N,) + C.shape)
    absA = np.abs(A)
    g = 2.0 * gamma(n + 2)  # doubled: the bound is itself computed in floats
    if N == 0:
        return D, E
    D[0] = C
    for j in range(1, N):
        D[j] = D[j - 1] @ A
        E[j] = ((E[j - 1] + g * np.abs(D[j - 1])) @ absA) * (1.0 + g)
    return D, E


def product_error(H: np.ndarray, A: np.ndarray, C: np.ndarray) -> np.ndarray:
    """Exact ``|C - H A|`` elementwise (rationals), rounded up to floats."""
    Aq = to_fractions(A)
    Cq = to_fractions(C)
    out = np.zeros(C.shape)
    for i, hq in enumerate(to_fractions(H) if H.size else []):
        for j in range(A.shape[1]):
            exact = sum((hq[t] * Aq[t][j] for t in range(len(hq)) if hq[t]), 0)
            out[i, j] = float_up(abs(Cq[i][j] - exact))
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
        Q = Polytope.from_vertices(P).remove_redundancy()
        return np.asarray(Q.vertices, float), np.asarray(Q.A, float)
