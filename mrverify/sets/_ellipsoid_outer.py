"""Outer polytopes of ellipsoids with exactly verified offsets."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ._validate import SetError

if TYPE_CHECKING:
    from .ellipsoid import Ellipsoid
    from .polytope import Polytope


def outer_polytope(E: Ellipsoid, facets: int | None) -> Polytope:
    """See :meth:`mrverify.sets.Ellipsoid.outer_polytope`."""
    from .polytope import Polytope

    n = E.dim
    if facets is None:
        facets = 2 * n
    if isinstance(facets, bool) or not isinstance(facets, (int, np.integer)) or \
            facets < 2 * n or facets % 2:
        raise SetError(f"outer_polytope facets must be None or an even int >= {2 * n}; "
                       f"got {facets!r}")
    G = np.eye(n)
    extra = (int(facets) - 2 * n) // 2
    if extra:
        G = np.vstack([G, mapped_directions(E, extra)])
    C = np.vstack([G, -G])
    _, hi = E._support_bounds(C)  # each offset proven by an exact rational check
    return Polytope(C, hi)


def mapped_directions(E: Ellipsoid, k: int) -> np.ndarray:
    """``k`` unit normals of the ellipsoid at quasi-uniform points of its surface."""
    from scipy.special import ndtri
    from scipy.stats import qmc

    n = E.dim
    if n == 1:
        raise SetError("outer_polytope facets must be 2 for a 1-D ellipsoid")
    if n == 2:
        t = np.pi * ((np.arange(1, k + 1) * 0.6180339887498949) % 1.0)
        U = np.column_stack([np.cos(t), np.sin(t)])
    else:
        U = ndtri(qmc.Halton(d=n, scramble=False).random(k + 1)[1:])
    L = np.linalg.cholesky(E.Q)  # Q = L L'; the normal at c + L^{-T} u is L u
    G = U @ L.T
    return G / np.linalg.norm(G, axis=1, keepdims=True)
