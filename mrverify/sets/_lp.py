"""Linear programs on H-representations (scipy HiGHS), with statuses turned into SetError."""

from __future__ import annotations

import logging

import numpy as np
from scipy.optimize import linprog

from ._validate import SetError
from .core.outcomes import LINPROG_INFEASIBLE, LINPROG_OPTIMAL, LINPROG_UNBOUNDED

logger = logging.getLogger(__name__)

__all__ = ["lp_max", "argmax", "argmax_batch", "recession_directions", "hull_weights", "hull_weights_batch", "hull_combination", "separating_normal", "feasible_point", "chebyshev"]

_OPTIONS = {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10}


def _linprog(c, **kw):
    """HiGHS with tight tolerances; retried with its defaults if it ends undecided."""
    res = linprog(c, method="highs", options=_OPTIONS, **kw)
    for method, opts in (("highs", {}), ("highs-ds", {"presolve": False}),
                         ("highs-ipm", {"presolve": False})):
        if res.status in (LINPROG_OPTIMAL, LINPROG_INFEASIBLE, LINPROG_UNBOUNDED):
            break
        logger.debug("HiGHS status %d; retrying with %s %s", res.status, method, opts)
        res = linprog(c, method=method, options=opts, **kw)
    return res


def _solve(c: np.ndarray, A: np.ndarray, b: np.ndarray, bounds, what: str):
    res = _linprog(
        c,
        A_ub=A if A.shape[0] else None,
        b_ub=b if A.shape[0] else None,
        bounds=bounds,
    )
    if res.status not in (LINPROG_OPTIMAL, LINPROG_INFEASIBLE, LINPROG_UNBOUNDED):
        raise SetError(f"LP for {what} ended with status {res.status} ({res.message})")
    return res


def lp_max(A: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
    """``max c.x`` over ``{A x <= b}``: ``+inf`` if unbounded, ``-inf`` if infeasible."""
    n = A.shape[1]
    if not np.any(c):
        x = feasible_point(A, b)
        return -np.inf if x is None else 0.0
    if A.shape[0] == 0:
        return np.inf
    res = _solve(-c, A, b, [(None, None)] * n, f"the support function in direction {c}")
    if res.status == LINPROG_INFEASIBLE:
        return -np.inf
    if res.status == LINPROG_UNBOUNDED:
        return np.inf
    return float(-res.fun)


def argmax(A: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray | None:
    """A maximiser of ``c.x`` over ``{A x <= b}``; ``None`` if infeasible or unbounded."""
    n = A.shape[1]
    res = _solve(-c, A, b, [(None, None)] * n, f"a vertex check in direction {c}")
    return np.asarray(res.x, dtype=float) if res.status == LINPROG_OPTIMAL else None


def argmax_batch(A: np.ndarray, b: np.ndarray, G: np.ndarray) -> np.ndarray | None:
    """Maximisers of ``g.x`` over ``{A x <= b}`` for every row ``g`` of ``G``, in one LP.

    The problem is separable (a block-diagonal LP), so it is solved at once to
    save the per-call overhead; ``None`` if it is not solved to optimality.
    """
    from scipy import sparse

    N, n = G.shape
    if N == 0:
        return np.zeros((0, n))
    Aub = sparse.block_diag([sparse.csr_matrix(A)] * N, format="csr")
    res = _linprog(-G.ravel(), A_ub=Aub, b_ub=np.tile(b, N), bounds=[(None, None)] * (N * n))
    if res.status != LINPROG_OPTIMAL:
        return None
    return np.asarray(res.x, dtype=float).reshape(N, n)


def recession_directions(A: np.ndarray) -> bool:
    """Whether ``{d : A d <= 0}`` contains a non-zero direction (the rows do not bound)."""
    n = A.shape[1]
    if A.shape[0] == 0:
        return True
    from scipy import sparse

    G = np.vstack([np.eye(n), -np.eye(n)])
    Aub = sparse.block_diag([sparse.csr_matrix(A)] * (2 * n), format="csr")
    res = _linprog(-G.ravel(), A_ub=Aub, b_ub=np.zeros(2 * n * A.shape[0]),
                   bounds=[(-1.0, 1.0)] * (2 * n * n))
    if res.status != LINPROG_OPTIMAL:
        return True  # undecided: say "unbounded" so that callers add bounding rows
    return bool(-res.fun > 1e-9)


def hull_weights(V: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Convex weights ``lambda`` (k,) minimising ``||w - lambda V||_inf`` (HiGHS)."""
    k, n = V.shape
    # variables [lambda (k), t]; |V' lambda - w| <= t
    Aub = np.vstack([np.hstack([V.T, -np.ones((n, 1))]), np.hstack([-V.T, -np.ones((n, 1))])])
    bub = np.concatenate([w, -w])
    c = np.zeros(k + 1)
    c[-1] = 1.0
    res = _linprog(c, A_ub=Aub, b_ub=bub, A_eq=np.append(np.ones(k), 0.0)[None, :], b_eq=[1.0],
                   bounds=[(0.0, None)] * (k + 1))
    if res.status != LINPROG_OPTIMAL:
        raise SetError(f"LP for a hull projection ended with status {res.status} ({res.message})")
    return np.asarray(res.x[:k], dtype=float)


def hull_weights_batch(V: np.ndarray, W: np.ndarray) -> np.ndarray | None:
    """Rows of convex weights ``Lambda`` (N, k) minimising ``sum_j ||W[j] - Lambda[j] V||_inf``.

    One block-diagonal LP for all points (the per-call overhead of ``linprog``
    dominates small LPs); ``None`` if HiGHS does not solve it.
    """
    from scipy import sparse

    k, n = V.shape
    N = W.shape[0]
    # per point j: variables [lambda_j (k), t_j]; rows  +-(V' lambda_j - w_j) <= t_j
    blk = sparse.csr_matrix(np.vstack([np.hstack([V.T, -np.ones((n, 1))]),
                                       np.hstack([-V.T, -np.ones((n, 1))])]))
    Aub = sparse.block_diag([blk] * N, format="csr")
    bub = np.concatenate([np.concatenate([w, -w]) for w in W])
    Aeq = sparse.block_diag([sparse.csr_matrix(np.append(np.ones(k), 0.0)[None, :])] * N,
                            format="csr")
    c = np.tile(np.append(np.zeros(k), 1.0), N)
    res = _linprog(c, A_ub=Aub, b_ub=bub, A_eq=Aeq, b_eq=np.ones(N),
                   bounds=[(0.0, None)] * (N * (k + 1)))
    if res.status != LINPROG_OPTIMAL:
        return None
    return np.asarray(res.x, dtype=float).reshape(N, k + 1)[:, :k]


def hull_combination(V: np.ndarray, q: np.ndarray) -> np.ndarray | None:
    """Basic convex weights ``lambda >= 0`` with ``lambda V = q``, or ``None`` if infeasible."""
    k, n = V.shape
    Aeq = np.vstack([V.T, np.ones((1, k))])
    res = _linprog(np.zeros(k), A_eq=Aeq, b_eq=np.append(q, 1.0), bounds=[(0.0, None)] * k)
    if res.status != LINPROG_OPTIMAL:  # infeasible or undecided: no certificate (callers fall back)
        return None
    return np.asarray(res.x, dtype=float)


def separating_normal(V: np.ndarray, w: np.ndarray, *, rel: float = 1e-12) -> np.ndarray | None:
    """A normal ``a`` (``|a|_inf <= 1``) with ``a.w > max_j a.V[j]`` by more than ``rel``, or None."""
    k, n = V.shape
    # variables [a (n), s]: maximise a.w - s  s.t.  V a <= s
    Aub = np.hstack([V, -np.ones((k, 1))])
    c = np.append(-w, 1.0)
    res = _linprog(c, A_ub=Aub, b_ub=np.zeros(k), bounds=[(-1.0, 1.0)] * n + [(None, None)])
    if res.status != LINPROG_OPTIMAL:
        raise SetError(f"LP for a facet separation ended with status {res.status} ({res.message})")
    scale = 1.0 + float(np.abs(V).max()) + float(np.abs(w).max())
    return np.asarray(res.x[:n], dtype=float) if -res.fun > rel * scale else None


def feasible_point(A: np.ndarray, b: np.ndarray) -> np.ndarray | None:
    """A point of ``{A x <= b}`` (HiGHS tolerances), or ``None`` if it is empty."""
    n = A.shape[1]
    if A.shape[0] == 0:
        return np.zeros(n)
    res = _solve(np.zeros(n), A, b, [(None, None)] * n, "the emptiness test")
    if res.status == LINPROG_INFEASIBLE:
        return None
    return np.asarray(res.x, dtype=float)


def chebyshev(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, float] | None:
    """Centre and radius of the largest Euclidean ball in ``{A x <= b}``.

    Returns ``None`` if the set is empty, and radius ``inf`` (with some
    feasible point as centre) if balls of every radius fit.
    """
    n = A.shape[1]
    if A.shape[0] == 0:
        return np.zeros(n), np.inf
    norms = np.linalg.norm(A, axis=1)
    Aub = np.hstack([A, norms[:, None]])
    c = np.zeros(n + 1)
    c[-1] = -1.0
    res = _solve(c, Aub, b, [(None, None)] * n + [(0.0, None)], "the Chebyshev centre")
    if res.status == LINPROG_INFEASIBLE:
        return None
    if res.status == LINPROG_UNBOUNDED:
        x = feasible_point(A, b)
        return (np.zeros(n) if x is None else x), np.inf
    return np.asarray(res.x[:n], dtype=float), float(res.x[-1])
