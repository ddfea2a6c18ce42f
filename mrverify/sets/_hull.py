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

from . import _brute, _cdd, _lp
from ._validate import SetError
from .core.rounding import max_dot_up, violates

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


def outer_hrep(V: np.ndarray, R: np.ndarray, *,
               measure: bool = True) -> tuple[np.ndarray, np.ndarray, float]:
    """H-representation ``(A, b)`` containing every point of ``V`` and ray of ``R`` exactly.

    ``b[i]`` is the smallest float ``>= max_j A[i] . V[j]`` (exact); rows with
    ``A[i] . r > 0`` (exactly) for a ray ``r`` are dropped (dropping a row only
    enlarges the set).  An empty ``V`` gives the infeasible row ``0 x <= -1``.

    For bounded sets, facets cdd lost are recovered: each vertex of the
    H-polytope that is not (within rounding) in ``conv(V)`` is separated from
    it by an LP and the separating row is added.  The returned ``tau`` bounds
    (2-norm) how far ``{A x <= b}`` sticks out of ``conv(V)`` (``inf`` when
    rays are present: not certified).  ``measure=False`` skips the recovery
    and returns ``tau = nan``.
    """
    n = V.shape[1]
    if V.shape[0] == 0:
        return np.zeros((1, n)), np.array([-1.0]), 0.0
    A = candidate_normals(V, R)
    if A.shape[0] == 0:
        return np.zeros((0, n)), np.zeros(0), 0.0 if R.shape[0] else np.inf
    A = _normalise(A)
    if R.shape[0] > 0:
        ok = max_dot_up(A, R) <= 0.0
        if not ok.all():
            logger.warning("dropping %d cdd rows that a ray violates", int((~ok).sum()))
        A = A[ok]
        return np.ascontiguousarray(A), max_dot_up(A, V), np.inf
    if _lp.recession_directions(A):  # cdd (or rounding) left the rows unbounded: add a box
        logger.info("facet normals of a bounded set do not bound it; adding box rows")
        A = _unique_rows(np.vstack([A, np.eye(n), -np.eye(n)]))
    b = max_dot_up(A, V)
    if not measure:
        return np.ascontiguousarray(A), b, np.nan
    return _complete_facets(np.ascontiguousarray(A), b, V)


def candidate_normals(V: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Facet normals of ``conv(V) + cone(R)``: cdd's, plus brute force for small bounded sets.

    Falls back to Qhull when cdd fails on a bounded set too large for brute
    force.  Only normals: every offset is recomputed exactly by the caller.
    """
    try:
        A, _ = _cdd.v_to_h(V, R)
    except SetError as err:
        if R.shape[0]:
            raise
        logger.info("%s; using brute-force or Qhull facets", err)
        A = None
    if R.shape[0]:
        return A
    extra = _brute.normals_by_subsets(V)
    if A is None and extra is None:
        from scipy.spatial import ConvexHull, QhullError

        try:
            extra = ConvexHull(V).equations[:, :-1]
        except (QhullError, ValueError) as err:
            raise SetError(f"cdd and Qhull both failed on {V.shape[0]} points: {err}") from None
    return _unique_rows(np.vstack([x for x in (A, extra) if x is not None]))


def _unique_rows(A: np.ndarray) -> np.ndarray:
    """Normalised rows without exact duplicates (near-duplicates are harmless extra rows)."""
    A = _normalise(A) + 0.0  # + 0.0 turns -0.0 into 0.0
    _, idx = np.unique(A, axis=0, return_index=True)
    return A[np.sort(idx)]


def hull_distances(W: np.ndarray, V: np.ndarray) -> np.ndarray:
    """Upper bounds (2-norm) on the distance of each ``W[i]`` to ``conv(V)``."""
    k, n = V.shape
    vabs = float(np.abs(V).max(initial=0.0))
    slop = 4 * (k + n + 2) * _EPS * vabs
    d = np.sqrt(np.min(((W[:, None, :] - V[None, :, :]) ** 2).sum(axis=2), axis=1))
    d = np.where(d == 0.0, 0.0, d + slop)
    far = np.nonzero(d > _NEAR * (1.0 + vabs))[0]
    if far.size == 0:
        return d
    L = _lp.hull_weights_batch(V, W[far])
    if L is None:  # keep the distances to the nearest points, upper bounds too
        return d
    L = np.maximum(L, 0.0)
    P = (L / L.sum(axis=1, keepdims=True)) @ V  # points of conv(V), up to `slop`
    d[far] = np.minimum(d[far], np.linalg.norm(W[far] - P, axis=1) + slop)
    return d


def _complete_facets(A: np.ndarray, b: np.ndarray, V: np.ndarray, *,
                     max_rounds: int = 30) -> tuple[np.ndarray, np.ndarray, float]:
    vabs = float(np.abs(V).max(initial=0.0))
    for _ in range(max_rounds):
        report: dict = {}
        try:
            W, _, err = verified_vrep(A, b, report=report)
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
                # exact only if the vertex list is known complete (brute force ran clean)
                return A, b, 0.0 if report.get("complete") else _NEAR * (1.0 + vabs)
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


def verified_vrep(A: np.ndarray, b: np.ndarray, *,
                  report: dict | None = None) -> tuple[np.ndarray, np.ndarray, float]:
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
    brute = _brute.vertices_by_subsets(A, b) if A.shape[0] else None
    extra = None if brute is None else brute[0]
    if report is not None:
        report["complete"] = brute is not None and brute[1]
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
        if ok.any() and V.shape[0]:  # a ray must be a direction of unboundedness (LP check)
            ok[ok] = [_lp.lp_max(A, b, r) == np.inf for r in R[ok]]
        if not ok.all():
            logger.info("discarding %d cdd rays that are not rays of the polyhedron",
                        int((~ok).sum()))
            R = R[ok]
    if failed:
        for c in np.vstack([np.eye(n), -np.eye(n)]):
            if _lp.lp_max(A, b, c) == np.inf:
                raise SetError("cdd failed on an unbounded polyhedron; rays unknown")
    err = vertex_error(A, b, V) if A.shape[0] and V.shape[0] else 0.0
    return V, R, err


def prune(C: np.ndarray, *, max_rounds: int = 50) -> tuple[np.ndarray, float]:
    """Points with the same hull as ``C`` (up to the returned radius); rays not supported.

    cdd's redundancy test may wrongly discard extreme points (e.g. 31 of the
    40 vertices of a 10-term Minkowski sum of squares).  So a candidate that
    violates a row of the (exactly rounded) outer H-representation of the kept
    points is put back and the hull recomputed; and since satisfying every row
    proves nothing if cdd lost a facet, every dropped candidate finally gets a
    certified distance to the hull of the kept points (an LP's convex
    combination, with its rounding bounded).  Candidates farther than
    ``1e-12`` (relative) are kept; the returned radius is the largest distance
    of a dropped one (add it to the vertex error).

    Returns
    -------
    kept : (k, n) array
    radius : float
    """
    C = np.unique(C, axis=0)
    if C.shape[0] <= 2:
        return C, 0.0
    keep = np.ones(C.shape[0], dtype=bool)
    try:
        keep[list(_cdd.redundant_points(C))] = False
    except SetError:
        pass  # no hint: start from all points
    vabs = float(np.abs(C).max())
    for _ in range(max_rounds):
        try:
            A, b, _ = outer_hrep(C[keep], np.zeros((0, C.shape[1])), measure=False)
        except SetError as err:
            logger.info("prune: keeping all %d points (%s)", C.shape[0], err)
            return C, 0.0
        idx = np.nonzero(~keep)[0]
        if A.shape[0] and idx.size:
            viol = violates(A, b, C[idx])
            if viol.any():
                logger.debug("prune: re-adding %d points cdd discarded", int(viol.sum()))
                keep[idx[viol]] = True
                continue
        break
    else:
        return C, 0.0
    idx = np.nonzero(~keep)[0]
    if idx.size == 0:
        return C, 0.0
    try:
        _, _, tau = outer_hrep(C[keep], np.zeros((0, C.shape[1])))
    except SetError:
        tau = np.inf
    if tau == 0.0:  # the rows are exactly the hull: inside every row is a proof
        return C[keep], 0.0
    # Inside every row is not a proof (cdd may have lost facets): certify each dropped
    # point with a certified distance to the hull of the kept ones; keep the rest.
    d = hull_distances(C[idx], C[keep])
    far = d > _NEAR * (1.0 + vabs)
    keep[idx[far]] = True
    return C[keep], float(np.max(d[~far], initial=0.0))


def complete(A: np.ndarray, b: np.ndarray, V: np.ndarray, *, rel: float = 1e-9,
             max_rounds: int = 50) -> np.ndarray:
    """Add the vertices cdd lost when enumerating the bounded polytope ``{A x <= b}``.

    For every facet ``g x <= d`` of ``conv(V)`` an LP maximises ``g x`` over
    the polytope; a maximiser beyond ``d + rel * (1 + |d|)`` is a missing
    vertex and is added.  On return ``conv(V)`` agrees with the polytope up to
    the LP tolerance.
    """
    n = A.shape[1]
    if V.shape[0] == 0:
        return V
    for _ in range(max_rounds):
        G = np.vstack([np.eye(n), -np.eye(n)])  # coordinate directions and the hull's facets
        if V.shape[0] > n:
            try:
                G = np.vstack([candidate_normals(V, np.zeros((0, n))), G])
            except SetError:
                pass
            # test directions only: near-duplicates add LPs, not information
            G = G[np.unique(np.round(G, 9), axis=0, return_index=True)[1]]
        d = np.max(V @ G.T, axis=0)
        new = []
        X = _lp.argmax_batch(A, b, G)
        for i, (g, di) in enumerate(zip(G, d, strict=True)):
            x = _lp.argmax(A, b, g) if X is None else X[i]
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
