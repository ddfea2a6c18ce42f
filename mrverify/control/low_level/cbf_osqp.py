"""The CLF-CBF QP for several inputs (d > 1): OSQP, set up once, data updated.

Variables ``y = (u, gamma)``. The problem is built once with a dense sparsity
pattern (every entry of the constraint matrix stored, zeros included) so each
solve only calls ``update(Ax=..., u=...)``. Before calling OSQP the solver
tries the CLF-only minimiser ``u0 = c1 min(b_V, 0) a_V / (1 + c1 |a_V|^2)``:
when it meets every hard row it is the exact optimum (dropping constraints can
only lower the cost), so OSQP is skipped.

Infeasible data get the least-violation fallback of
:mod:`mrverify.control.low_level.cbf_closed_form`, generalised: ``t*`` from the LP
``min t s.t. A_h u - t <= b_h, A_U u <= b_U`` (HiGHS), then the QP with the
CBF rows relaxed by ``t*``.
"""

from __future__ import annotations

import numpy as np
import osqp
import scipy.sparse as sp
from scipy.optimize import linprog

from mrverify.errors import SolverError, SolverStatus
from mrverify.sets.core.outcomes import LINPROG_OPTIMAL

__all__ = ["OsqpCbf"]

_SETTINGS = dict(verbose=False, eps_abs=1e-10, eps_rel=1e-10, eps_prim_inf=1e-9,
                 eps_dual_inf=1e-9, polishing=True, max_iter=20000, warm_starting=True)


class OsqpCbf:
    """QP ``min |u|^2 + c1 gamma^2`` with one soft CLF row and hard rows.

    Parameters
    ----------
    d : int
        Number of inputs.
    m : int
        Number of hard CBF rows.
    A_U, b_U : ndarray
        The input set ``U = {u : A_U u <= b_U}`` (zero rows: unbounded).
    c1 : float
        Slack weight.

    Examples
    --------
    >>> qp = OsqpCbf(2, 1, np.zeros((0, 2)), np.zeros(0), 1.0)
    >>> u, gamma, status = qp.solve(np.array([1.0, 0.0]), -2.0, np.array([[0.0, -1.0]]),
    ...                             np.array([-1.0]))
    >>> status, np.round(u, 6).tolist(), round(gamma, 6)
    ('optimal', [-1.0, 1.0], 1.0)
    """

    def __init__(self, d: int, m: int, A_U: np.ndarray, b_U: np.ndarray, c1: float) -> None:
        self.d, self.m, self.c1 = d, m, float(c1)
        self.A_U = np.asarray(A_U, dtype=float).reshape(-1, d)
        self.b_U = np.asarray(b_U, dtype=float).reshape(-1)
        self._rows = 1 + m + self.A_U.shape[0]
        self._A = np.zeros((self._rows, d + 1))
        self._A[0, d] = -1.0
        self._A[1 + m:, :d] = self.A_U
        self._ub = np.zeros(self._rows)
        self._ub[1 + m:] = self.b_U
        P = sp.csc_matrix(np.diag([2.0] * d + [2.0 * self.c1]))
        self._solver = osqp.OSQP()
        self._solver.setup(P, np.zeros(d + 1), self._pattern(self._A), np.full(self._rows, -np.inf),
                           self._ub.copy(), **_SETTINGS)

    @staticmethod
    def _pattern(M: np.ndarray) -> sp.csc_matrix:
        rows, cols = M.shape
        return sp.csc_matrix((M.flatten(order="F"), np.tile(np.arange(rows), cols),
                              np.arange(0, rows * cols + 1, rows)), shape=M.shape)

    def _hard_ok(self, u: np.ndarray, A_h: np.ndarray, b_h: np.ndarray, relax: float) -> bool:
        return bool(np.all(A_h @ u <= b_h + relax) and np.all(self.A_U @ u <= self.b_U))

    def _osqp(self, a_V, b_V, A_h, b_h) -> tuple[np.ndarray, float, str]:
        d, m = self.d, self.m
        self._A[0, :d] = a_V
        self._A[1:1 + m, :d] = A_h
        self._ub[0] = b_V
        self._ub[1:1 + m] = b_h
        self._solver.update(Ax=self._A.flatten(order="F"), u=self._ub)
        res = self._solver.solve(raise_error=False)
        status = str(res.info.status)
        if not SolverStatus.parse(status).ok:
            self._solver.warm_start(x=np.zeros(d + 1), y=np.zeros(self._rows))
            return np.zeros(d), float("nan"), status
        return np.array(res.x[:d]), float(res.x[d]), status

    def solve(self, a_V: np.ndarray, b_V: float, A_h: np.ndarray,
              b_h: np.ndarray) -> tuple[np.ndarray, float, str]:
        """Solve; returns ``(u, gamma, status)``, status ``"optimal"``, ``"infeasible"``
        (least-violation fallback applied) or ``"solver_error:<osqp status>"``."""
        a_V = np.asarray(a_V, dtype=float)
        u0 = self.c1 * min(b_V, 0.0) * a_V / (1.0 + self.c1 * float(a_V @ a_V))
        if self._hard_ok(u0, A_h, b_h, 0.0):
            return u0, max(0.0, float(a_V @ u0) - b_V), "optimal"
        u, gamma, status = self._osqp(a_V, b_V, A_h, b_h)
        outcome = SolverStatus.parse(status)
        if outcome.ok:
            return u, max(gamma, float(a_V @ u) - b_V, 0.0), "optimal"
        if outcome is not SolverStatus.INFEASIBLE:
            return u, gamma, f"solver_error:{status}"
        t, u_lv = self.least_violation(A_h, b_h)
        relax = t + 1e-9 * (1.0 + abs(t))
        u, gamma, status = self._osqp(a_V, b_V, A_h, b_h + relax)
        if not SolverStatus.parse(status).ok:
            u = u_lv
        return u, max(0.0, float(a_V @ u) - b_V), "infeasible"

    def u_nonempty(self) -> bool:
        """Whether ``U = {u : A_U u <= b_U}`` has a point (LP, HiGHS)."""
        if self.A_U.shape[0] == 0:
            return True
        res = linprog(np.zeros(self.d), A_ub=self.A_U, b_ub=self.b_U,
                      bounds=[(None, None)] * self.d, method="highs")
        return res.status == LINPROG_OPTIMAL

    def least_violation(self, A_h: np.ndarray, b_h: np.ndarray) -> tuple[float, np.ndarray]:
        """``t* = min_{u in U} max_i (A_h u - b_h)_i`` and a minimiser (LP, HiGHS)."""
        d, m = self.d, A_h.shape[0]
        c = np.zeros(d + 1)
        c[d] = 1.0
        A_ub = np.vstack([np.hstack([A_h, -np.ones((m, 1))]),
                          np.hstack([self.A_U, np.zeros((self.A_U.shape[0], 1))])])
        b_ub = np.concatenate([b_h, self.b_U])
        res = linprog(c, A_ub=A_ub, b_ub=b_ub, bounds=[(None, None)] * (d + 1), method="highs")
        if res.status != LINPROG_OPTIMAL:
            raise SolverError("the least-violation LP of the CLF-CBF QP", "HiGHS", str(res.message))
        return float(res.x[d]), np.array(res.x[:d])
