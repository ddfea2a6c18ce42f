"""The high-level planner of Rosolia & Ames, Section IV: a tube MPC (eq. ftocp, eq. vPolicy).

At each reset time ``t_k`` the planner solves the FTOCP from the reset state
``x = x^+(t_k)`` (the paper's reset sets ``x_bar^+ = x^+``) on the pre-stabilised
nominal model ``x_{k+1} = A_K x_k + B_K v_k``, ``A_K = T (A_bar + B_bar K)``, and
applies ``pi^v(x) = v*_0 + K x*_0``, held for one planner period.

Readings of the paper
---------------------
* **Input constraint on the applied input.** The paper writes
  ``v_{k|t} in V ⊖ K E_k``. The input the plant receives is ``v_k + K x_k``
  (eq. vPolicy), and it is that input which must stay in ``V`` for every state
  of the tube ``x_k ⊕ E_k``; so the constraint imposed here is
  ``input_rows @ (v_k + K x_k) <= input_rhs[k]`` with ``input_rhs[k] = b - h(K E_k, a_j)``.
  Read literally (on ``v_k`` alone) the tube argument would not bound the applied input.
* **Cost** (``convention``, the design's ``cost_convention``). ``"paper"``:
  the paper's sum runs over ``k = t, ..., t + N`` and adds the terminal term,
  so ``x_N`` is weighted by ``Q + Q_F`` and there are ``N + 1`` inputs; ``v_N``
  moves no state and is only charged and constrained. This is followed
  literally. ``"published"``: the authors' code, stage terms for
  ``k = 0..N-1`` only and ``R`` on the applied input ``v_k + K x_k``; ``v_N``
  is then charged by ``||v_N + K x_N||_R``, which is zero at the optimum
  (details in :mod:`mrverify.control.planner._qp_mpc`). ``||y||_M = y' M y``.
* **Constraints at k = 0.** ``x_0 = x`` must satisfy the state rows
  (``E_0 = {0}``): a reset state outside ``X_d ∩ S_x`` makes the problem infeasible.

Fallback
--------
A solver status other than optimal is never used as a plan. ``plan`` then
returns ``ok=False`` with the solver's own status and a ``note``, logs a warning,
and applies:

* with a previous optimal plan solved at ``s``, ``j = round((t - s) / T)``
  periods ago: ``v = v*_{j|s} + K x`` for ``0 <= j <= N`` -- the shifted nominal
  input of that plan with the tube feedback on the *current* reset state (the
  candidate of the recursive-feasibility argument of time-varying tube MPC,
  Chisci et al. 2001); for ``j > N`` the plan is exhausted and ``v = K x``
  (``v_bar = 0``, the terminal law of Assumption 3). Consecutive failures keep
  walking down the same optimal plan. ``predicted`` is the nominal roll-out of
  that input sequence from ``x``.
* with no previous plan (or ``t`` before it): ``v = 0``, ``predicted = None``.

A state so far off that the optimisation failed can make ``v*_{j|s} + K x``
leave ``V``; as Proposition 1 needs ``v in V``, a fallback input outside ``V``
(``input_rows @ v <= input_rhs[0]``, untightened since ``E_0 = {0}``) is
replaced by its Euclidean projection onto ``V`` and the note says so.

Status strings are the solver's own: direct Clarabel ``"Solved"``,
``"PrimalInfeasible"``, ...; DAQP ``"optimal"`` (every other DAQP outcome is
handed to Clarabel, whose status is reported); the cvxpy backend ``"optimal"``,
``"infeasible"``, ... Test ``ok``, not the string.

``reset()`` forgets the previous plan (call it between simulations).
"""

from __future__ import annotations

import functools
import logging
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from mrverify.control.planner._qp_mpc import MpcWeights, QpSolution, prediction_matrices, projector
from mrverify.control.planner.mpc_sets import MpcSets, compute_mpc_sets
from mrverify.control.planner.protocol import PlanResult
from mrverify.control.planner.qp_dense_choice import make_planner_qp

#: Largest entries of the rollout's prediction matrices (else it runs step by step)
_ROLLOUT_MAP_MAX = 200_000

__all__ = ["TubeMpc"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class _Plan:
    t: float
    v_bar: np.ndarray  # (N + 1, d), nominal inputs of the last optimal solve


class TubeMpc:
    """Tube MPC planner (implements :class:`mrverify.control.planner.protocol.Planner`).

    Parameters
    ----------
    sets : MpcSets or object with the ``compute_sets`` fields
        Model ``A_K, B_K, K`` and tightened constraints at the planner period.
    Q, R, Q_F : array_like
        Cost weights, shapes (n, n), (d, d), (n, n).
    goal : array_like, shape (n,)
    period : float
        Planner period ``T`` in seconds.
    backend : {"clarabel", "cvxpy"}
        The QP on matrices built once (default) or a cvxpy problem built once
        with the state as a parameter (Clarabel through cvxpy).
    solver : {"auto", "clarabel", "daqp"}
        With the direct backend: the sparse QP on Clarabel, or the condensed QP
        on DAQP with Clarabel whenever DAQP's answer is not used
        (:mod:`mrverify.control.planner.qp_dense_choice`); ``"auto"`` (default) is DAQP when it
        is installed and the QP fits. :attr:`solver` names the one chosen; a
        plan's ``status`` is ``"optimal"`` with ``note`` ``"solver: daqp"`` when
        DAQP produced it, Clarabel's own status otherwise.
    convention : {"paper", "published"}
        The cost (module docstring); :meth:`from_design` takes the design's.
    name : str
        Used in log messages.

    Examples
    --------
    >>> from mrverify.design import load_embedded
    >>> design = load_embedded()
    >>> sets = MpcSets.untightened(design, period=design.planner_period, horizon=10)
    >>> mpc = TubeMpc.from_design(design, sets)
    >>> r = mpc.plan(design.goal, 0.0)
    >>> r.ok, bool(abs(r.v[0]) < 1e-6)
    (True, True)
    """

    def __init__(self, sets: Any, *, Q: Any, R: Any, Q_F: Any, goal: Any, period: float,
                 backend: str = "clarabel", convention: str = "paper", name: str = "tube-mpc",
                 solver: str = "auto"):
        self.sets = MpcSets.coerce(sets)
        self.weights = MpcWeights.checked(Q, R, Q_F, goal, n=self.sets.n, d=self.sets.d,
                                          convention=convention)
        period = float(period)
        if not np.isfinite(period) or period <= 0:
            raise ValueError(f"period must be a positive number of seconds, got {period!r}")
        self.period = period
        self.backend = backend
        self.name = name
        self._qp = make_planner_qp(backend, solver, self.sets, self.weights)
        self.solver = self._qp.solver
        self._last: _Plan | None = None
        self._project = None                        # projector onto V (on first use)

    @classmethod
    def from_design(cls, design: Any, sets: Any = None, *, backend: str = "clarabel",
                    solver: str = "auto") -> TubeMpc:
        """The planner of ``design`` at its planner period and horizon.

        ``sets`` defaults to ``mrverify.tube.sets_for_design.compute_sets(design)``; the
        cost convention is ``design.cost_convention``.
        """
        if sets is None:
            sets = compute_mpc_sets(design)
        sets = MpcSets.coerce(sets)
        if sets.horizon != design.horizon:
            logger.info("%s: sets have horizon %d, design says %d; using the sets'",
                        design.name, sets.horizon, design.horizon)
        return cls(sets, Q=design.Q, R=design.R, Q_F=design.Q_F, goal=design.goal,
                   period=design.planner_period, backend=backend,
                   convention=design.cost_convention, solver=solver)

    @property
    def horizon(self) -> int:
        return self.sets.horizon

    @property
    def K(self) -> np.ndarray:
        return self.sets.K

    def reset(self) -> None:
        """Forget the previous plan (used by the fallback) and the QP's warm start."""
        self._last = None
        cold = getattr(self._qp, "cold", None)
        if cold is not None:
            cold()

    def solve(self, x: Any, *, fallback: bool = True) -> QpSolution:
        """Solve the FTOCP from ``x`` without touching the planner's previous plan.

        With DAQP the solve is cold and the next ``plan`` starts cold too, so that a
        probe (e.g. a feasibility test of a candidate start) never seeds a plan's warm start;
        ``fallback=False``: DAQP's verified optimum or ``ok=False`` without asking Clarabel
        (:meth:`~mrverify.control.planner.qp_dense.DenseMpcQp.solve`; other backends ignore it).
        """
        if self.solver == "daqp":
            return self._qp.solve(self._state(x), warm=False, fallback=fallback)
        return self._qp.solve(self._state(x))

    def max_step(self, c: Any, d: Any, A: Any = None, b: Any = None) -> float | None:
        """The largest ``t`` in [0, 1] with the FTOCP feasible from ``c + t d`` (and
        ``A (c + t d) <= b``), by a linear program (DAQP planners:
        :meth:`~mrverify.control.planner.qp_dense.DenseMpcQp.max_step`); None for other planners or
        where DAQP does not solve it. A float optimum, not a proof."""
        if self.solver != "daqp":
            return None
        return self._qp.max_step(self._state(c), np.asarray(d, dtype=float), A, b)

    def refutes(self, x: Any) -> bool:
        """Whether the FTOCP from ``x`` is proved infeasible by a certificate checked here
        (DAQP planners: :meth:`~mrverify.control.planner.qp_dense.DenseMpcQp.refutes`; others never
        prove it this way). False proves nothing."""
        return self.solver == "daqp" and self._qp.refutes(self._state(x))

    def plan(self, x: Any, t: float) -> PlanResult:
        """Plan from the reset state ``x`` at time ``t``: ``v = v*_0 + K x*_0``."""
        start = time.perf_counter()
        x = self._state(x)
        sol = self._qp.solve(x)
        if not sol.ok:
            return self._fallback(x, float(t), sol, start)
        self._last = _Plan(float(t), sol.v.copy())
        v = sol.v[0] + self.K @ sol.x[0]
        note = "solver: daqp" if sol.solver == "daqp" else sol.note
        return PlanResult(v=v, xbar=x.copy(), status=sol.status, ok=True,
                          solve_time=sol.solve_time, wall_time=time.perf_counter() - start,
                          predicted=sol.x, note=note)

    def rollout(self, x: Any, v_bar: np.ndarray) -> np.ndarray:
        """Nominal states ``x_{k+1} = A_K x_k + B_K v_bar_k`` from ``x``, shape (N + 1, n).

        For horizons where they are small, by the prediction matrices
        (:func:`~mrverify.control.planner._qp_mpc.prediction_matrices`, built once) in one product;
        otherwise step by step.
        """
        x = self._state(x)
        v_bar = np.asarray(v_bar, dtype=float)
        N, n = self.horizon, self.sets.n
        if self._prediction is not None:
            Sx, Su = self._prediction
            return (Sx @ x + Su @ v_bar.reshape(-1)).reshape(N + 1, n)
        X = np.empty((N + 1, n))
        X[0] = x
        Bv = v_bar[:N] @ self.sets.B_K.T                # B_K v_bar_k, all k
        for k in range(N):
            X[k + 1] = self.sets.A_K @ X[k] + Bv[k]
        return X

    @functools.cached_property
    def _prediction(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The rollout's prediction matrices, or None when they would be large."""
        N1, n, d = self.horizon + 1, self.sets.n, self.sets.d
        if N1 * n * (n + N1 * d) > _ROLLOUT_MAP_MAX:
            return None
        return prediction_matrices(self.sets.A_K, self.sets.B_K, N1)

    def _fallback(self, x: np.ndarray, t: float, sol: QpSolution, start: float) -> PlanResult:
        N, d = self.horizon, self.sets.d
        last = self._last
        j = None if last is None else int(round((t - last.t) / self.period))
        predicted = None
        if j is None or j < 0:
            v = np.zeros(d)
            note = f"fallback: {sol.status} and no previous plan; v = 0"
        else:
            tail = np.zeros((N + 1, d))
            if j <= N:
                tail[: N + 1 - j] = last.v_bar[j:]
                note = (f"fallback: {sol.status}; shifted plan from t={last.t:g}, "
                        f"v = v_bar[{j}] + K x")
            else:
                note = (f"fallback: {sol.status}; plan from t={last.t:g} exhausted "
                        f"({j} > N = {N} periods), v = K x")
            v = tail[0] + self.K @ x
            predicted = self.rollout(x, tail)
            G, h = self.sets.input_rows, self.sets.input_rhs[0]
            if G.shape[0] and np.any(G @ v > h):
                if self._project is None:
                    self._project = projector(G, h)
                v = self._project(v)
                note += "; projected onto V"
        logger.warning("%s at t=%g: %s", self.name, t, note)
        return PlanResult(v=v, xbar=x.copy(), status=sol.status, ok=False,
                          solve_time=sol.solve_time, wall_time=time.perf_counter() - start,
                          predicted=predicted, note=note)

    def _state(self, x: Any) -> np.ndarray:
        arr = np.array(x, dtype=float).reshape(-1)
        if arr.shape != (self.sets.n,) or not np.isfinite(arr).all():
            raise ValueError(f"state x must be a finite vector of length {self.sets.n}, "
                             f"got {np.shape(x)}")
        return arr

    def __repr__(self) -> str:
        return (f"TubeMpc(name={self.name!r}, T={self.period:g}, N={self.horizon}, "
                f"backend={self.backend!r}, solver={self.solver!r}, cost={self.weights.convention!r}, {self.sets!r})")
