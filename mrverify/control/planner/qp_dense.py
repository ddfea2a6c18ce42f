"""The FTOCP condensed to a small dense QP in the inputs, solved by DAQP.

The equality constraints of :func:`~mrverify.control.planner._qp_mpc.assemble_qp`
(``x_0 = x``, ``x_{k+1} = A_K x_k + B_K v_k``) are eliminated with the
prediction matrices, built once::

    z = [x_0..x_N, v_0..v_N] = M V + C x,     M = [S_u; I],  C = [S_x; 0],

so the variables are the ``(N + 1) d`` inputs ``V`` alone (the tube MPC here has
no free ``x_bar_0``: the paper resets ``x_bar^+ = x^+``). With ``P, q, A_in, b_in``
of the sparse QP, the condensed problem is

    min 0.5 V' H V + (F x + f_0)' V     s.t.  G V <= b_in - E x,
    H = M' P M,  F = M' P C,  f_0 = M' q,  G = A_in M,  E = A_in C,

where ``H`` and ``G`` are constant and only the linear term and the bounds move
with ``x(t_k)``. DAQP (Arnström, Bemporad & Axehill, a dual active-set solver
for small dense QPs) is set up once; a solve passes the two vectors.

Rows of ``G`` that are zero (the state rows at ``k = 0``, which involve
``x_0 = x`` only; in practice below ``1e-12`` of the largest row) are not given
to DAQP: a start that violates one is infeasible (below), and the recheck
below covers them all. The other rows are scaled to unit norm so that DAQP's
absolute tolerances mean the same for every row.

Soundness
---------
DAQP proposes; the answer is used only when

* its exit flag is 1 (optimal), and
* the plan meets every constraint of the sparse QP to ``1e-9``: its
  inequality rows are the condensed rows ``G V <= b_in - E x``, checked on
  DAQP's ``V`` (unit-norm rows, so the residual is a distance; where it exceeds
  ``1e-9`` the scaled residual ``|row| <= 1e-9 (1 + |b_i| + |G_i| |V|)`` decides,
  as :func:`plan_violation` does), the rows on ``x`` alone were checked before
  the solve, and the equalities hold for every ``V`` by construction of
  ``z = M V + C x`` (``A_eq M = 0`` and ``A_eq C = [I; 0]``, checked once when
  the QP is set up), and
* DAQP's multipliers ``lam`` satisfy the optimality conditions of the condensed
  QP to ``1e-9`` scaled: ``H V + f + G' lam = 0``, ``lam >= 0``, ``lam_i`` times
  the slack of row ``i`` zero (each residual over the size of its terms).
  With the strictly convex ``H`` these make ``V`` the optimum up to that residual.

Anything else (infeasible, iteration limit, a plan that fails the recheck)
is handed to the Clarabel solve of the same sparse QP, whose status is
reported as the Clarabel backend reports it; the ``note`` says why DAQP's
answer was not used. Two exceptions, both proofs of infeasibility checked
here (status ``PrimalInfeasible``, ``solver`` ``"certificate"``):

* a row on ``x_0`` alone violated by more than
  :data:`~mrverify.control.planner.qp_infeasible.MARGIN` (scaled): no solve at all;
* DAQP's exit flag is infeasible and a Farkas certificate, the multipliers of
  the least-violation problem solved by DAQP, proves the start infeasible by
  that margin on the unscaled rows (:mod:`mrverify.control.planner.qp_infeasible`,
  :meth:`DenseMpcQp.infeasibility_margin`). The least-violation problem starts
  from an empty working set, so the answer depends on the start alone. With
  ``fallback=False`` no proof is sought (the start is only "not solved").

Warm start
----------
DAQP keeps the working set of its last solve, and starts the next from it
when ``warm=True``. A solve from another working set ends at the same optimum
(the QP is strictly convex) but may differ in the last bits, so
:meth:`DenseMpcQp.cold` forgets it: the planner calls it on ``reset()`` so that
a simulation's result does not depend on what the planner solved before.
"""

from __future__ import annotations

import logging
import time
from typing import Any

import numpy as np

from mrverify.control.planner._qp_dense_kernel import kernels
from mrverify.control.planner._qp_mpc import (
    ClarabelMpcQp,
    MpcWeights,
    QpData,
    QpSolution,
    assemble_qp,
    prediction_matrices,
)
from mrverify.control.planner.mpc_sets import MpcSets
from mrverify.control.planner.qp_infeasible import MARGIN, FarkasTest, input_bounds

__all__ = ["AUTO_MAX_WORK", "FEASIBILITY_TOL", "MAX_CONSTRAINTS", "MAX_VARIABLES", "OPTIMALITY_TOL",
           "DaqpUnsuitable", "DenseMpcQp", "dense_fit", "plan_violation"]

logger = logging.getLogger(__name__)

#: Largest condensed problem DAQP is given (inputs, inequality rows).
MAX_VARIABLES = 400
MAX_CONSTRAINTS = 4000
#: Largest inputs x rows that ``"auto"`` gives to DAQP. Measured (bench_planners.py):
#: 51 x 502 (Example 2 linear MPC at 50 Hz, N = 50) is 50 times faster than Clarabel along
#: the loop, 101 x 1002 (100 Hz, N = 100) slower than Clarabel (about 100 active rows).
AUTO_MAX_WORK = 50_000
#: Scaled violation above which a DAQP plan is not used.
FEASIBILITY_TOL = 1e-9
#: Scaled residual of the optimality conditions above which a DAQP plan is not used.
OPTIMALITY_TOL = 1e-9
#: Largest condition number of H accepted for the dense solve.
MAX_CONDITION = 1e10
_DAQP_OPTIMAL, _DAQP_INFEASIBLE = 1, -1
#: the QPs' DAQP settings: rows have unit norm, so primal_tol is a distance; no proximal
#: term (H > 0 is checked)
_DAQP_SETTINGS = {"primal_tol": 1e-11, "eps_prox": 0.0, "iter_limit": 2000}
#: weight of |V|^2 in the least-violation problem (:meth:`DenseMpcQp.infeasibility_margin`)
_LEAST_EPS = 1e-8
# the reductions behind ndarray.max/min, called directly (the same values, NaN included)
_MAX, _MIN = np.maximum.reduce, np.minimum.reduce
_DAQP_FLAGS = {2: "soft optimal", -1: "infeasible", -2: "cycling", -3: "unbounded",
               -4: "iteration limit", -5: "nonconvex", -6: "overdetermined initial active set"}


class DaqpUnsuitable(ValueError):
    """The condensed QP does not suit DAQP (size, conditioning or setup); Clarabel takes it."""


def _prediction(data: QpData, A_K: np.ndarray, B_K: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``M`` (nz, nV) and ``C`` (nz, n) with ``z = M V + C x`` (module docstring)."""
    N1, n, d = data.shape
    Sx, Su = prediction_matrices(A_K, B_K, N1)
    return np.vstack([Su, np.eye(N1 * d)]), np.vstack([Sx, np.zeros((N1 * d, n))])


def plan_violation(A: np.ndarray, b: np.ndarray, n_eq: int, z: np.ndarray) -> float:
    """Largest scaled violation of ``A[:n_eq] z = b[:n_eq]``, ``A[n_eq:] z <= b[n_eq:]``.

    Each row's residual is divided by ``1 + |b_i| + |A_i| |z|``.

    Examples
    --------
    >>> A = np.array([[1.0, 0.0], [0.0, 1.0]])
    >>> plan_violation(A, np.array([1.0, 0.5]), 1, np.array([1.0, 1.5]))  # 1.0 / (1 + 0.5 + 1.5)
    0.3333333333333333
    """
    r = A @ z - b
    scale = 1.0 + np.abs(b) + np.abs(A) @ np.abs(z)
    viol = np.concatenate([np.abs(r[:n_eq]), np.maximum(r[n_eq:], 0.0)]) / scale
    return float(viol.max()) if viol.size else 0.0


def _check_condensing(data: QpData, M: np.ndarray, C: np.ndarray) -> None:
    """Raise :class:`DaqpUnsuitable` unless ``z = M V + C x`` meets the sparse QP's equalities
    for every ``V`` and ``x``: ``A_eq M = 0`` and ``A_eq C = [I; 0]`` (the rows ``x_0 = x``,
    then the dynamics), to 1e-12 of the sizes of the terms. Then a plan built from any ``V``
    meets them up to the rounding of the products, and only the inequality rows (in ``V``)
    are checked per solve."""
    n_eq, n = data.n_eq, C.shape[1]
    A_eq = data.A[:n_eq].toarray()
    target = np.zeros((n_eq, n))
    target[:n] = np.eye(n)
    for prod, want, factor in ((A_eq @ M, 0.0, M), (A_eq @ C, target, C)):
        scale = 1.0 + np.abs(A_eq) @ np.abs(factor)
        if not np.all(np.abs(prod - want) <= 1e-12 * scale):
            raise DaqpUnsuitable("the condensed QP's prediction matrices do not meet the "
                                 "dynamics (a bug, or a model too badly scaled to condense)")


def dense_fit(data: QpData, sets: MpcSets, *, auto: bool = False) -> tuple[bool, str]:
    """Whether the condensed QP suits DAQP, and why not.

    It must have at most :data:`MAX_VARIABLES` inputs and :data:`MAX_CONSTRAINTS`
    inequality rows (for ``auto``, also inputs x rows at most :data:`AUTO_MAX_WORK`,
    beyond which Clarabel was measured faster), at least one row on the inputs,
    and a positive definite ``H`` with condition number at most
    :data:`MAX_CONDITION` (a singular ``H``, ``R`` only semidefinite, would need
    DAQP's proximal regularisation, which solves a nearby problem).
    """
    N1, n, d = data.shape
    m = data.A.shape[0] - data.n_eq
    if N1 * d > MAX_VARIABLES:
        return False, f"{N1 * d} inputs > {MAX_VARIABLES}"
    if m > MAX_CONSTRAINTS:
        return False, f"{m} inequality rows > {MAX_CONSTRAINTS}"
    if auto and N1 * d * m > AUTO_MAX_WORK:
        return False, f"{N1 * d} inputs x {m} rows > {AUTO_MAX_WORK} (Clarabel is faster)"
    M, _ = _prediction(data, sets.A_K, sets.B_K)
    G = data.A[data.n_eq:] @ M
    if not np.any(G):
        return False, "no inequality row involves the inputs"
    H = M.T @ (data.P @ M)
    lam = np.linalg.eigvalsh(0.5 * (H + H.T))
    if not np.all(np.isfinite(lam)) or lam[0] <= lam[-1] / MAX_CONDITION:
        return False, f"H not positive definite to condition {MAX_CONDITION:g} (eigenvalues " \
                      f"{lam[0]:.3g}..{lam[-1]:.3g})"
    return True, ""


class DenseMpcQp:
    """The FTOCP condensed and solved by DAQP, Clarabel on the same sparse QP as the fallback.

    Parameters
    ----------
    sets : MpcSets
    weights : MpcWeights
    warm : bool
        Start each solve from the previous working set (module docstring).
    fallback : ClarabelMpcQp, optional
        The sparse QP's Clarabel solve (built here when not given).
    compiled : bool
        The recheck's arithmetic compiled by numba where it is installed
        (:mod:`mrverify.control.planner._qp_dense_kernel`; the same code either way).

    Raises
    ------
    ImportError
        When ``daqp`` is not installed.
    DaqpUnsuitable
        When :func:`dense_fit` rejects the condensed QP or DAQP's setup fails.
    """

    solver = "daqp"

    def __init__(self, sets: MpcSets, weights: MpcWeights, *, warm: bool = True,
                 fallback: ClarabelMpcQp | None = None, compiled: bool = True):
        import daqp

        data = fallback.data if fallback is not None else assemble_qp(sets, weights)
        fits, why = dense_fit(data, sets)
        if not fits:
            raise DaqpUnsuitable(f"the condensed MPC QP does not suit DAQP: {why}")
        self.data = data
        self.fallback = fallback if fallback is not None else ClarabelMpcQp(sets, weights,
                                                                           data=data)
        self.warm = bool(warm)
        N1, n, d = data.shape
        M, C = _prediction(data, sets.A_K, sets.B_K)
        P = data.P.toarray()
        A = data.A.toarray()
        self._n_eq = data.n_eq
        H = M.T @ P @ M
        self._H = 0.5 * (H + H.T)
        self._F = M.T @ P @ C
        self._f0 = M.T @ data.q
        # objective constant in x: 0.5 x' C'PC x + q'C x + const
        self._W2 = 0.5 * (C.T @ P @ C)
        self._w = C.T @ data.q
        self._const = data.const
        A_in, b_in = A[data.n_eq:], np.asarray(data.b[data.n_eq:])
        G, E = A_in @ M, A_in @ C
        norms = np.linalg.norm(G, axis=1)
        keep = norms > 1e-12 * max(1.0, float(norms.max(initial=0.0)))
        self._G = G[keep] / norms[keep, None]
        self._Eb = (-E[keep] / norms[keep, None], b_in[keep] / norms[keep])
        self._const_rows = (E[~keep], b_in[~keep])  # rows in x alone: b - E x >= 0 needed
        self._const_abs = (np.abs(E[~keep]), 1.0 + np.abs(b_in[~keep]))
        self._rows_in = (G, E, b_in)                # all inequality rows, unscaled
        self._keep, self._norms = keep, norms[keep]
        self._farkas: tuple | None = None           # (FarkasTest, DAQP model), on first use
        self._nV = N1 * d
        self._Gt = np.ascontiguousarray(self._G.T)
        self._Su, self._Sx = np.ascontiguousarray(M[: N1 * n]), np.ascontiguousarray(C[: N1 * n])
        _check_condensing(data, M, C)
        self._HG = np.vstack([self._H, self._G])
        self._FE = np.vstack([self._F, self._Eb[0]])
        self._fb0 = np.concatenate([self._f0, self._Eb[1]])
        # contiguous float64 throughout (one compiled signature)
        self._HG, self._FE = np.ascontiguousarray(self._HG), np.ascontiguousarray(self._FE)
        self._fb0, self._w = np.ascontiguousarray(self._fb0), np.ascontiguousarray(self._w)
        self._W2 = np.ascontiguousarray(self._W2)
        self._const_rows = tuple(np.ascontiguousarray(a) for a in self._const_rows)
        self._kernels = kernels(compiled)
        self._sense0 = np.zeros(self._G.shape[0], dtype=np.int32)
        self._model = daqp.Model()
        self._model.settings = dict(_DAQP_SETTINGS)
        self._lower = np.full(self._G.shape[0], -1e30)
        flag, _ = self._model.setup(self._H, np.array(self._f0), self._G, self._Eb[1].copy(),
                                    self._lower)
        if flag < 0:
            raise DaqpUnsuitable(f"DAQP setup failed (exit flag {flag})")
        self.cold()

    @property
    def size(self) -> tuple[int, int]:
        """(inputs, inequality rows given to DAQP)."""
        return self._G.shape[1], self._G.shape[0]

    def cold(self) -> None:
        """Forget the working set: the next solve starts from an empty one."""
        self._cold_next = True

    def max_step(self, c: np.ndarray, d: np.ndarray, A: np.ndarray | None = None,
                 b: np.ndarray | None = None) -> float | None:
        """The largest ``t`` in ``[0, 1]`` with the QP feasible from ``c + t d`` (and
        ``A (c + t d) <= b`` when given), or None when DAQP does not solve that LP.

        A linear program in ``(t, V)``: ``G V - t E d <= b_in - E c`` on the condensed
        rows, ``t E_0 d <= b_0 - E_0 c`` on the rows on ``x_0`` alone and on ``A``; DAQP
        solves it (proximal iterations, a fresh model so that the answer depends on the
        arguments alone). The answer is a float optimum, not a proof: a caller checks
        the start it gives (as the decode of :mod:`mrverify.falsify.attack` does).
        """
        import daqp

        c = np.asarray(c, dtype=float).reshape(-1)
        d = np.asarray(d, dtype=float).reshape(-1)
        Eb0, Eb1 = self._Eb
        m, nV = self._G.shape
        Ec, bc = self._const_rows
        rows_t = [-(Eb0 @ d), Ec @ d]
        rhs = [Eb1 + Eb0 @ c, bc - Ec @ c]
        if A is not None:
            A = np.asarray(A, dtype=float)
            rows_t.append(A @ d)
            rhs.append(np.asarray(b, dtype=float) - A @ c)
        a_t, rhs = np.concatenate(rows_t), np.concatenate(rhs)
        V_part = np.vstack([self._G, np.zeros((a_t.size - m, nV))])
        use = np.ones(a_t.size, dtype=bool)
        use[m:] = a_t[m:] != 0.0                  # rows on t alone that t does not move
        if not (np.all(np.isfinite(a_t)) and np.all(np.isfinite(rhs))) or np.any(rhs[m:][~use[m:]] < 0):
            return None
        Amat = np.hstack([a_t[use, None], V_part[use]])
        bu = np.concatenate([[1.0], rhs[use]])
        bl = np.concatenate([[0.0], np.full(int(use.sum()), -1e30)])
        model = daqp.Model()
        model.settings = {"eps_prox": 1e-6, "iter_limit": 5000, "primal_tol": 1e-11}
        f = np.zeros(nV + 1)
        f[0] = -1.0
        flag, _ = model.setup(np.zeros((nV + 1, nV + 1)), f, Amat, bu, bl)
        if flag < 0:
            return None
        z, _, flag, _ = model.solve()
        if flag != _DAQP_OPTIMAL or not np.isfinite(z[0]):
            return None
        return float(min(1.0, max(0.0, z[0])))

    def refutes(self, x0: Any) -> bool:
        """Whether the QP is proved infeasible at ``x0`` without a solver's say: a row on
        ``x_0`` alone violated by more than the margin, or a Farkas certificate (the
        least-violation problem; :meth:`infeasibility_margin`). False proves nothing."""
        x0 = np.ascontiguousarray(x0, dtype=float)
        Ec, bc = self._const_rows
        _, bu, over = self._kernels[0](x0, self._FE, self._fb0, Ec, bc, self._nV)
        if not over <= 0.0 and self._const_violation(x0) > MARGIN:
            return True
        return self.infeasibility_margin(x0, bu) is not None

    def _const_violation(self, x0: np.ndarray) -> float:
        """Largest violation of the rows on ``x_0`` alone, each over ``1 + |b_i| + |E_i| |x0|``
        (NaN propagates)."""
        Ec, bc = self._const_rows
        absE, b1 = self._const_abs
        return float(_MAX((Ec @ x0 - bc) / (b1 + absE @ np.abs(x0)), initial=-np.inf))

    def infeasibility_margin(self, x0: np.ndarray, bu: np.ndarray) -> float | None:
        """The margin by which a Farkas certificate proves the QP infeasible at ``x0``, or None.

        The certificate is the multiplier vector of the least-violation problem
        ``min 0.5 s^2 + 0.5 eps |V|^2`` s.t. ``G V - s <= bu`` (DAQP, from an empty working
        set, so the answer depends on ``x0`` alone); it is checked by
        :class:`~mrverify.control.planner.qp_infeasible.FarkasTest` on the unscaled rows.
        """
        if self._farkas is None:
            import daqp

            G, E, b_in = self._rows_in
            test = FarkasTest(G, E, b_in, input_bounds(G, E, b_in))
            m, nV = self._G.shape
            model = daqp.Model()
            model.settings = dict(_DAQP_SETTINGS)
            flag, _ = model.setup(np.diag(np.r_[np.full(nV, _LEAST_EPS), 1.0]), np.zeros(nV + 1),
                                  np.hstack([self._G, -np.ones((m, 1))]), np.array(bu),
                                  np.full(m, -1e30))
            self._farkas = (test, model if flag >= 0 else None)
        test, model = self._farkas
        if model is None:
            return None
        model.update(bupper=bu, sense=self._sense0)
        _, _, flag, info = model.solve()
        if flag != _DAQP_OPTIMAL:
            return None
        y = np.zeros(self._keep.shape[0])
        y[self._keep] = np.asarray(info["lam"], dtype=float) / self._norms
        return test.margin(y, x0)

    def solve(self, x0: Any, *, warm: bool | None = None, fallback: bool = True) -> QpSolution:
        """Solve from the initial state ``x0``; Clarabel when DAQP's answer is not used.

        With ``fallback=False`` Clarabel is not called: a start DAQP does not solve to a
        verified optimum gets ``ok=False`` with status ``"not solved by daqp"`` (no claim
        that the QP is infeasible; a caller that needs the status asks again with Clarabel).
        """
        if not fallback:
            return self._solve(x0, warm, lambda x, why, t0: QpSolution(
                "not solved by daqp", False, None, None, float("nan"),
                time.perf_counter() - t0, "daqp", why), prove=False)
        return self._solve(x0, warm, self._clarabel, prove=True)

    def _solve(self, x0: Any, warm: bool | None, other, *, prove: bool) -> QpSolution:
        start = time.perf_counter()
        x0 = np.ascontiguousarray(x0, dtype=float)
        warm = self.warm if warm is None else warm
        data, recheck = self._kernels
        Ec, bc = self._const_rows
        f, bu, over = data(x0, self._FE, self._fb0, Ec, bc, self._nV)
        if not over <= 0.0:
            worst = self._const_violation(x0)
            if worst > MARGIN:    # NaN is not
                return _infeasible(f"a constraint on x_0 alone is violated by {worst:.3g} "
                                   "(scaled): infeasible without a solve", start)
            return other(x0, "a constraint on x_0 alone is violated", start)
        if self._cold_next or not warm:
            self._model.update(f=f, bupper=bu, sense=self._sense0)
        else:
            self._model.update(f=f, bupper=bu)
        V, fval, flag, info = self._model.solve()
        self._cold_next = not warm
        if flag != _DAQP_OPTIMAL:
            self._cold_next = True
            why = f"daqp exit flag {flag} ({_DAQP_FLAGS.get(flag, 'unknown')})"
            if prove and flag == _DAQP_INFEASIBLE:
                margin = self.infeasibility_margin(x0, bu)
                if margin is not None:
                    return _infeasible(f"{why}; infeasible by a Farkas certificate (checked in "
                                       f"floats, margin {margin:.3g}, scaled)", start)
            return other(x0, why, start)
        lam = np.ascontiguousarray(info["lam"], dtype=float)
        smin, stat, dual, comp, quad, HV, slack, GtL, X = recheck(
            V, lam, f, bu, x0, self._HG, self._Gt, self._W2, self._w, self._Su, self._Sx)
        # the condensed rows have unit norm: the slack is a distance (written so that NaN fails)
        if not smin >= -FEASIBILITY_TOL:
            viol = self._violation(V, bu)
            if not viol <= FEASIBILITY_TOL:
                self._cold_next = True
                return other(x0, f"daqp plan violates the QP's constraints by "
                                 f"{viol:.3g} (scaled) > {FEASIBILITY_TOL:g}", start)
        kkt = _kkt_residual(stat, dual, comp, HV, slack, f, bu, GtL, lam)
        if not kkt <= OPTIMALITY_TOL:
            self._cold_next = True
            return other(x0, f"daqp plan misses the optimality conditions by {kkt:.3g} "
                             f"(scaled) > {OPTIMALITY_TOL:g}", start)
        # DAQP's fval is 0.5 V'HV + f'V at its V
        obj = float(fval) + float(quad) + self._const
        N1, n, d = self.data.shape
        return QpSolution("optimal", True, X.reshape(N1, n), V.reshape(N1, d), obj,
                          time.perf_counter() - start, "daqp")

    def _violation(self, V: np.ndarray, bu: np.ndarray) -> float:
        """Largest violation of the condensed rows ``G V <= bu``, each over ``1 + |bu_i| +
        |G_i| |V|`` (as :func:`plan_violation`); NaN gives NaN."""
        over = (self._G @ V - bu) / (1.0 + np.abs(bu) + np.abs(self._G) @ np.abs(V))
        worst = float(_MAX(over, initial=0.0))
        return worst if np.isfinite(worst) else float("nan")

    def _clarabel(self, x0: np.ndarray, why: str, start: float) -> QpSolution:
        sol = self.fallback.solve(x0)
        logger.debug("daqp not used (%s); Clarabel: %s", why, sol.status)
        return QpSolution(sol.status, sol.ok, sol.x, sol.v, sol.objective,
                          time.perf_counter() - start, "clarabel", f"{why}; Clarabel used")


def _infeasible(note: str, start: float) -> QpSolution:
    """The answer for a start proved infeasible by a certificate (no solver's status)."""
    return QpSolution("PrimalInfeasible", False, None, None, float("nan"),
                      time.perf_counter() - start, "certificate", note)


def _kkt_residual(stat: float, dual: float, comp: float, HV: np.ndarray, slack: np.ndarray,
                  f: np.ndarray, bu: np.ndarray, GtL: np.ndarray, lam: np.ndarray) -> float:
    """Largest scaled residual of stationarity, dual sign and complementarity.

    ``H V + f + G' lam = 0``, ``lam >= 0`` and ``lam_i (bu_i - G_i V) = 0`` for the
    condensed rows (unit norm) given to DAQP, from the unscaled residuals ``stat``,
    ``dual`` and ``comp`` and the terms ``HV = H V``, ``slack = bu - G V`` and
    ``GtL = G' lam`` (:func:`~mrverify.control.planner._qp_dense_kernel.recheck`); NaN gives NaN.
    Every scale is >= 1, so residuals within :data:`OPTIMALITY_TOL` unscaled are
    returned as they are (the fast path); only otherwise are the scales computed.
    """
    if max(stat, dual, comp) <= OPTIMALITY_TOL:
        return float(max(stat, dual, comp, 0.0))
    GV = bu - slack
    stat /= 1.0 + max(np.abs(HV).max(), np.abs(f).max(), np.abs(GtL).max())
    lmax = 1.0 + np.abs(lam).max()
    comp /= lmax * (1.0 + max(np.abs(bu).max(), np.abs(GV).max()))
    worst = max(stat, dual / lmax, comp)
    return float(worst) if np.isfinite(worst) else float("nan")
