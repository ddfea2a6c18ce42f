"""Brute-force vertex and facet candidates for small polytopes (a cross-check of cdd).

cdd in floating point has an internal zero tolerance of roughly 1e-7 to 1e-9: it
merges features thinner than that, drops vertices, or stops with "Numerical
inconsistency".  For the small polytopes of 2-3 D control problems every
``n``-subset of rows (or points) can simply be tried: it is slow in theory,
fast in practice, and has no tolerance other than a feasibility check.  Its
output only *adds* candidates; offsets and feasibility are still decided by
the exact checks in :mod:`mrverify.sets._hull`.
"""

from __future__ import annotations

from itertools import combinations
from math import comb

import numpy as np

__all__ = ["vertices_by_subsets", "normals_by_subsets", "MAX_SUBSETS"]

#: Largest number of ``n``-subsets tried (else ``None`` is returned).
MAX_SUBSETS = 20_000
_MAX_COND = 1e12  # subsets worse than this are not solved (and make the result incomplete)


def _subsets(k: int, n: int) -> np.ndarray | None:
    if k < n or comb(k, n) > MAX_SUBSETS:
        return None
    return np.array(list(combinations(range(k), n)), dtype=int).reshape(-1, n)


def vertices_by_subsets(A: np.ndarray, b: np.ndarray, *,
                        tol: float = 1e-12) -> tuple[np.ndarray, bool] | None:
    """Feasible intersections of ``n`` rows of ``{A x <= b}``; ``None`` if too many subsets.

    Returns the points and whether the enumeration is complete: no subset was
    skipped as nearly (but not exactly) singular.
    """
    m, n = A.shape
    S = _subsets(m, n)
    if S is None:
        return None
    AS, bS = A[S], b[S]
    with np.errstate(all="ignore"):  # near-singular subsets are expected; judged below
        cond = np.linalg.cond(AS)
        good = cond < _MAX_COND
        # ill-conditioned (but not exactly singular) subsets are not solved; if there are
        # any the enumeration is not known to be complete (callers then check by LP)
        complete = not bool(np.any(~good & np.isfinite(cond)))
        if not good.any():
            return np.zeros((0, n)), complete
        X = np.linalg.solve(AS[good], bS[good][..., None])[..., 0]
        X = X[np.all(np.isfinite(X), axis=1)]
        viol = np.max(X @ A.T - b - tol * (1.0 + np.abs(b) + np.abs(X) @ np.abs(A).T), axis=1)
        feas = viol <= 0.0
    return np.unique(X[feas], axis=0), complete


def normals_by_subsets(V: np.ndarray, *, tol: float = 1e-12) -> np.ndarray | None:
    """Unit normals of hyperplanes through ``n`` of the points with all points on one side.

    ``None`` if there are too many subsets; an empty array if the points are
    not full-dimensional (cdd's equalities cover that case).
    """
    k, n = V.shape
    S = _subsets(k, n)
    if S is None:
        return None
    P = V[S]
    D = P[:, 1:, :] - P[:, :1, :]
    if n == 2:
        N = np.stack([-D[:, 0, 1], D[:, 0, 0]], axis=1)
    elif n == 3:
        N = np.cross(D[:, 0, :], D[:, 1, :])
    else:
        N = np.linalg.svd(D)[2][:, -1, :]
    norm = np.linalg.norm(N, axis=1)
    span = np.max(np.abs(V - V.mean(axis=0)))
    good = norm > 1e-300
    N = N[good] / norm[good, None]
    off = np.einsum("ij,ij->i", N, P[good, 0, :])
    vals = V @ N.T - off
    lim = tol * (1.0 + span + np.abs(V).max())
    out = [N[np.all(vals <= lim, axis=0)], -N[np.all(vals >= -lim, axis=0)]]
    out = np.vstack(out)
    return np.unique(out, axis=0) if out.size else np.zeros((0, n))
