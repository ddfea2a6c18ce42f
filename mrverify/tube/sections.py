"""Planar projections of the tube sets E_k from template directions (for figures).

The projection of E_k onto coordinates (i, j) has the support
``h(P_ij E_k, u) = h(E_k, u_1 e_i + u_2 e_j)``, so the polygon
``{y : u_m' y <= h(E_k, u_m)}`` over ``m`` equally spaced planar directions
``u_m`` contains the projection (outer by construction; the supports are the
certified upper bounds of :func:`mrverify.tube.tube.tube_support`). No vertex
enumeration of E_k is needed: the cost is ``m`` support sums per k.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mrverify.errors import SetError
from mrverify.tube.tube import tube_support

__all__ = ["tube_sections"]


def tube_sections(A_K: Any, W: Any, N: int, axes: tuple[int, int], *,
                  directions: int = 64) -> list[np.ndarray]:
    """Vertices (counter-clockwise, shape (directions, 2)) of the outer polygon of each
    ``P_ij E_k``, ``k = 0..N``.

    Examples
    --------
    >>> from mrverify.sets import Polytope
    >>> W = Polytope.from_box(lower=[-1.0, -1.0], upper=[1.0, 1.0])
    >>> V = tube_sections(0.5 * np.eye(2), W, 2, (0, 1), directions=4)[2]
    >>> np.round(V, 9).tolist()
    [[1.5, 1.5], [-1.5, 1.5], [-1.5, -1.5], [1.5, -1.5]]
    """
    A_K = np.asarray(A_K, dtype=float)
    n = A_K.shape[0]
    i, j = axes
    if not (0 <= i < n and 0 <= j < n and i != j):
        raise SetError(f"axes must be two different coordinates below {n}, got {axes!r}")
    if directions < 3:
        raise SetError(f"directions must be at least 3, got {directions}")
    t = 2 * np.pi * np.arange(directions) / directions
    U = np.c_[np.cos(t), np.sin(t)]
    C = np.zeros((directions, n))
    C[:, i], C[:, j] = U[:, 0], U[:, 1]
    H = tube_support(A_K, W, C, N, sound=True)
    out = []
    for k in range(N + 1):
        # vertex m: the lines of directions m and m+1 (consecutive constraints of the polygon)
        V = np.empty((directions, 2))
        for m in range(directions):
            M = np.vstack([U[m], U[(m + 1) % directions]])
            V[m] = np.linalg.solve(M, [H[k, m], H[k, (m + 1) % directions]])
        out.append(V)
    return out
