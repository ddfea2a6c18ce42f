"""Verified conversions between H- and V-representations.

cdd (:mod:`mrverify.sets._cdd`) works in floating point and can drop
vertices or facets.  Nothing from it is used unchecked:

* :func:`outer_hrep` (V->H) keeps cdd's facet *normals* only and recomputes
  every offset as the exactly rounded-up support of the generators, so every
  generating point satisfies every row exactly, whatever cdd lost.
* :func:`verified_vrep` (H->V) checks every returned point against the rows
  and bounds, exactly, how far each point is from the true vertex it
  approximates.
  Facets cdd lost are recovered by LP separation, and the remaining
  distance by which the H-polytope sticks out of the generators' hull is
  bounded, so that inner uses can shrink by it.
* :func:`prune` drops non-extreme candidates of a Minkowski sum, but only
  those that are strictly inside the hull of the rest.
"""

from __future__ import annotations

import logging

import numpy as np

from . import _brute, _cdd
from ._rounding import max_dot_up, violates
from ._validate import SetError

logger = logging.getLogger(__name__)

__all__ = ["outer_hrep", "verified_vrep", "prune", "complete", "vertex_error", "hull_distances",
           "FEAS_TOL"]

#: Relative tolerance for accepting a cdd vertex as feasible (``A v <= b + tol``).
FEAS_TOL = 1e-12
_EPS = np.finfo(float).eps
_NEAR = 1e-12  # relative distance below which a point counts as on the hull (and is bounded)


def _normalise(A: np.ndarray) -> np.ndarray:
    scale = np.max(np.abs(A), axis=1, keepdims=True)
    return A / np.where(scale > 0, scale, 1.0)


def outer_hrep(V: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """H-representation ``(A, b)`` containing every point of ``V`` and ray of ``R`` exactly.

    ``b[i]`` is the smallest float ``>= max_j A[i] . V[j]`` (exact); rows with
    ``A[i] . r > 0`` (exactly) for a ray ``r`` are dropped (dropping a row only
    enlarges the set).  An empty ``V`` gives the infeasible row ``0 x <= -1``.

    For bounded sets, facets cdd lost are recovered: each vertex of the
    H-polytope that is not (within rounding) in ``conv(V)`` is separated from
    it by an LP and the separating row is added.  The returned ``tau`` bounds
    (2-norm) how far ``{A x <= b}`` sticks out of ``conv(V)`` (``inf`` when
    rays are present: not certified).
    """
    n = V.shape[1]
    if V.shape[0] == 0:
        return np.zeros((1, n)), np.array([-1.0]), 0.0
    try:
        A, _ = _cdd.v_to_h(V, R)
    except SetError as err:
        logger.info("%s; using brute-force facets", err)
        A = None
    if R.shape[0] == 0:
        extra = _brute.normals_by_subsets(V)
        if A is None and extra is None:
            raise SetError(f"cdd failed and the {V.shape[0]} points are too many for brute force")
        A = _unique_rows(np.vstack([x for x in (A, extra) if x is not None]))
    elif A is None:
        raise SetError("cdd failed on a V-representation with rays")
    if A.shape[0] == 0:
        return np.zeros((0, n)), np.zeros(0), 0.0 if R.shape[0] else np.inf
    A = _normalise(A)
    if R.shape[0] > 0:
        ok = max_dot_up(A, R) <= 0.0
        if not ok.all():
            logger.warning("dropping %d cdd rows that a ray violates", int((~ok).sum()))
        A = A[ok]
        return np.ascontiguousarray(A), max_dot_up(A, V), np.inf
    b = max_dot_up(A, V)
    return _complete_facets(np.ascontiguousarray(A), b, V)


def _unique_rows(A: np.ndarray) -> np.ndarray:
    A = _normalise(A)
    _, idx = np.unique(np.round(A, 13), axis=0, return_index=True)
    return A[np.sort(idx)]


def hull_distances(W: np.ndarray, V: np.ndarray) -> np.ndarray:
    """Upper bounds (2-norm) on the distance of each ``W[i]`` to ``conv(V)``."""
    from . import _lp

    k, n = V.shape
    vabs = float(np.abs(V).max(initial=0.0))
    slop = 4 * (k + n + 2) * _EPS * vabs
    d = np.sqrt(np.min(((W[:, None, :] - V[None, :, :]) ** 2).sum(axis=2), axis=1))
    d = np.where(d == 0.0, 0.0, d + slop)
    for i in np.nonzero(d > _NEAR * (1.0 + vabs))[0]:
        try:
            lam = np.maximum(_lp.hull_weights(V, W[i]), 0.0)
        except SetError:  # keep the distance to the nearest point, an upper bound too
            continue
        p = (lam / lam.sum()) @ V
        d[i] = min(d[i], float(np.linalg.norm(W[i] - p)) + slop)
    return d


def _complete_facets(A: np.ndarray, b: np.ndarray, V: np.ndarray, *,
                     max_rounds: int = 30) -> tuple[np.ndarray, np.ndarray, float]:
    from . import _lp

    vabs = float(np.abs(V).max(initial=0.0))
    for _ in range(max_rounds):
        try:
            W, _, err = verified_vrep(A, b)
        except SetError as exc:
            logger.warning("cannot measure how far the facets exceed the hull (%s)", exc)
            return A, b, np.inf
        d = hull_distances(W, V)
        far = np.nonzero(d > _NEAR * (1.0 + vabs))[0]
        new = [a for a in (_lp.separating_normal(V, W[i]) for i in far) if a is not None]
        m = A.shape[0]
        if new:
            A = _unique_rows(np.vstack([A, np.array(new)]))
        if A.shape[0] == m:  # nothing (new) to add: report the measured bulge
            tau = float(np.max(d, initial=0.0))
            if tau == 0.0 and err == 0.0:
                return A, b, 0.0
            tau = float(np.nextafter((tau + err) * (1 + 1e-9), np.inf))
            if tau > _NEAR * (1.0 + vabs):
                logger.warning("outer H-representation exceeds the hull of its generators "
                               "by %.3g", tau)
            return A, b, tau
        logger.debug("cdd lost %d facets; recovered by LP", A.shape[0] - m)
        b = max_dot_up(A, V)
    raise SetError(f"facet enumeration did not converge after {max_rounds} rounds")


def vertex_error(A: np.ndarray, b: np.ndarray, V: np.ndarray) -> float:
    """How far (2-norm, per row) the points ``V`` stick out of ``{A x <= b}``.

    Exactly 0 when every point satisfies every row exactly (e.g. the corners
    of a box); otherwise ``max_i (a_i v - b_i)_+ / ||a_i||`` with the float
    error of the residual added.  This is the outward error of cdd's
    vertices; missing vertices are the job of :func:`complete`.
    """
    bad = violates(A, b, V)
    if not bad.any():
        return 0.0
    X = V[bad]
    n = A.shape[1]
    res = X @ A.T - b + 4 * (n + 2) * _EPS * (np.abs(X) @ np.abs(A).T + np.abs(b))
    norms = np.linalg.norm(A, axis=1)
    norms = np.where(norms > 0, norms, np.inf)
    return float(np.nextafter(np.max(np.maximum(res, 0.0) / norms) * (1 + 1e-9), np.inf))


def verified_vrep(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Points, rays and an outward-error bound for ``{A x <= b}`` (cdd, then checked).

    For small inputs the points are the union of cdd's and a brute-force
    enumeration (:mod:`mrverify.sets._brute`).  Points violating a row by more
    than :data:`FEAS_TOL` (relative) and rays leaving the polyhedron are
    discarded: cdd in floating point produces them for ill-conditioned
    inputs.  Missing vertices are recovered by :func:`complete`.
    """
    n = A.shape[1]
    try:
        V, R = _cdd.h_to_v(A, b)
        failed = False
    except SetError as exc:
        logger.info("%s; using brute-force vertices", exc)
        V, R, failed = np.zeros((0, n)), np.zeros((0, n)), True
    extra = _brute.vertices_by_subsets(A, b) if A.shape[0] else None
    if failed and (extra is None or extra.shape[0] == 0):
        raise SetError(f"cdd failed on {A.shape[0]} rows, too many (or unbounded) for brute force")
    if extra is not None and extra.shape[0]:
        V = np.unique(np.vstack([V, extra]), axis=0)
    if A.shape[0] and V.shape[0]:
        viol = V @ A.T - b
        scale = 1.0 + np.abs(b) + np.abs(V) @ np.abs(A).T
        ok = np.all(viol <= FEAS_TOL * scale, axis=1)
        if not ok.all():
            logger.info("discarding %d cdd vertices that violate a row by up to %.3g",
                        int((~ok).sum()), float(viol.max()))
            V = V[ok]
    if A.shape[0] and R.shape[0]:
        rv = R @ A.T
        ok = np.all(rv <= FEAS_TOL * (np.abs(R) @ np.abs(A).T), axis=1)
        if not ok.all():
            logger.warning("discarding %d cdd rays that leave the polyhedron", int((~ok).sum()))
            R = R[ok]
    if failed:
        from . import _lp

        for c in np.vstack([np.eye(n), -np.eye(n)]):
            if _lp.lp_max(A, b, c) == np.inf:
                raise SetError("cdd failed on an unbounded polyhedron; rays unknown")
    err = vertex_error(A, b, V) if A.shape[0] and V.shape[0] else 0.0
    return V, R, err


def prune(C: np.ndarray, *, max_rounds: int = 50) -> tuple[np.ndarray, float]:
    """Points with the same hull as ``C`` (up to the returned radius); rays not supported.

    cdd's redundancy test may wrongly discard extreme points (e.g. 31 of the
    40 vertices of a 10-term Minkowski sum of squares).  So a candidate is
    dropped only if it satisfies every row of the (exactly rounded) outer
    H-representation of the kept points *exactly*; any other candidate is put
    back and the hull recomputed.  The returned radius bounds (2-norm) how far
    that H-representation sticks out of the kept points' hull (:func:`bulge`),
    hence how far a dropped point can be from it (0 when the facets are
    complete).

    Returns
    -------
    kept : (k, n) array
    radius : float
    """
    C = np.unique(C, axis=0)
    if C.shape[0] <= 2:
        return C, 0.0
    keep = np.ones(C.shape[0], dtype=bool)
    keep[list(_cdd.redundant_points(C))] = False
    for _ in range(max_rounds):
        A, b, tau = outer_hrep(C[keep], np.zeros((0, C.shape[1])))
        out = ~keep
        if A.shape[0] and out.any():
            idx = np.nonzero(out)[0]
            viol = violates(A, b, C[idx])
            if viol.any():
                logger.debug("prune: re-adding %d points cdd discarded", int(viol.sum()))
                keep[idx[viol]] = True
                continue
        return C[keep], tau
    return C, 0.0


def complete(A: np.ndarray, b: np.ndarray, V: np.ndarray, *, rel: float = 1e-9,
             max_rounds: int = 50) -> np.ndarray:
    """Add the vertices cdd lost when enumerating the bounded polytope ``{A x <= b}``.

    For every facet ``g x <= d`` of ``conv(V)`` an LP maximises ``g x`` over
    the polytope; a maximiser beyond ``d + rel * (1 + |d|)`` is a missing
    vertex and is added.  On return ``conv(V)`` agrees with the polytope up to
    the LP tolerance.
    """
    from . import _lp

    n = A.shape[1]
    if V.shape[0] == 0:
        return V
    for _ in range(max_rounds):
        G = np.vstack([np.eye(n), -np.eye(n)])  # coordinate directions, and the hull's facets
        if V.shape[0] > n:
            try:
                G = np.vstack([_normalise(_cdd.v_to_h(V, np.zeros((0, n)))[0]), G])
            except SetError:
                extra = _brute.normals_by_subsets(V)
                G = G if extra is None else np.vstack([extra, G])
        d = np.max(V @ G.T, axis=0)
        new = []
        for g, di in zip(G, d, strict=True):
            x = _lp.argmax(A, b, g)
            if x is None or not g @ x > di + rel * (1.0 + abs(di)):
                continue
            scale = 1.0 + np.abs(b) + np.abs(A) @ np.abs(x)
            if np.all(A @ x - b <= FEAS_TOL * scale):  # HiGHS may return an infeasible point
                new.append(x)
            else:
                logger.info("ignoring an LP maximiser that violates a row by %.3g",
                            float(np.max(A @ x - b)))
        if not new:
            return V
        logger.info("cdd lost %d vertices; recovered by LP", len(new))
        V = np.unique(np.vstack([V, np.array(new)]), axis=0)
    raise SetError(f"vertex enumeration did not converge after {max_rounds} rounds")
