"""Nonlinear MPC baseline of Section V: casadi + IPOPT, multiple shooting.

The true dynamics ``x_dot = f(x) + g(x) w`` of the design are discretised by
``substeps`` classical Runge-Kutta (RK4) steps over one period ``1 / rate_hz``
with ``w`` held; states ``x_0..x_N`` and inputs ``w_0..w_{N-1}`` are the
decision variables, ``x_{k+1} = F(x_k, w_k)`` equality constraints and
``x_0`` fixed to the measured state by its bounds.

* **Cost**: ``sum_{k in S} ||x_k - x_g||_Q + sum_{k=0}^{N-1} ||w_k||_R +
  ||x_N - x_g||_{Q_F}`` with the stage steps ``S`` of ``design.cost_convention``:
  ``0..N`` for ``"paper"`` (``x_N`` weighted by ``Q + Q_F``), ``0..N-1`` for
  ``"published"`` (the authors' code). There is no ``K`` in this model, so
  ``R`` weighs the applied input ``w`` under both conventions. The paper's sum
  also charges ``w_N``, which moves no state; its optimum is ``w_N = 0``
  whenever ``0`` satisfies its constraint, so it is left out.
* **Constraints**: ``X_d`` rows on ``x_0..x_N`` and ``V`` rows on
  ``w_0..w_{N-1}``; with ``tightening`` (as for ``LinearMpc``: True/"rate",
  "design-time") the tightened right-hand sides are used instead, the input rows applied to
  ``w_k`` directly (there is no ``K`` in this model: the paper's Example 2
  "uses the constraint tightening from (ftocp)" also for the nonlinear MPC).
* **IPOPT status**: only ``Solve_Succeeded`` is a solution.
  ``Solved_To_Acceptable_Level`` is accepted only with
  ``accept_acceptable=True`` (the point then meets IPOPT's looser
  ``acceptable_*`` tolerances only); every other status is a failure.
* **Warm start**: the previous solution shifted by the periods elapsed
  (last state repeated, inputs padded with zeros); a cold start repeats ``x``
  and uses zero inputs.
* **Fallback** on failure: ``ok=False``, the solver's status, and the previous
  optimal input sequence shifted open loop, ``w = w*_{j|s}`` for ``j < N``
  periods after the solve at ``s``, else ``w = 0``; ``w = 0`` with no previous plan.

casadi is optional: ``pip install mrverify[nmpc]``. This module imports without it.
"""

from __future__ import annotations

import importlib.util
import logging
import time
from typing import Any

import numpy as np
import sympy

from mrverify.control.planner._qp_mpc import MpcWeights
from mrverify.control.planner.mpc_sets import (
    MpcSets,
    baseline_sets,
    check_horizon,
    rate_period,
    stage_weights,
)
from mrverify.control.planner.protocol import PlanResult
from mrverify.errors import SolverStatus

__all__ = ["NonlinearMpc", "casadi_installed"]

#: IPOPT's "solved to acceptable level": a solution only with ``accept_acceptable=True``.
IPOPT_ACCEPTABLE = "Solved_To_Acceptable_Level"

logger = logging.getLogger(__name__)

_CASADI_FUNCS = ("sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh",
                 "exp", "log", "sqrt")


def casadi_installed() -> bool:
    """True when the optional ``casadi`` package can be imported."""
    return importlib.util.find_spec("casadi") is not None


def _casadi() -> Any:
    try:
        import casadi
    except ImportError:
        raise ImportError("NonlinearMpc needs casadi, the optional extra 'nmpc': "
                          "pip install mrverify[nmpc]") from None
    return casadi


def _to_casadi(ca: Any, exprs: list, symbols: tuple, x: Any) -> Any:
    mapping = {name: getattr(ca, name) for name in _CASADI_FUNCS}
    mapping.update(Abs=ca.fabs, sign=ca.sign, Min=ca.fmin, Max=ca.fmax)
    fn = sympy.lambdify(list(symbols), exprs, modules=[mapping])
    return ca.vertcat(*[ca.SX(0) + e for e in fn(*[x[i] for i in range(len(symbols))])])


class NonlinearMpc:
    """Nonlinear MPC on ``f + g w`` (implements ``Planner``); build with :meth:`from_design`."""

    def __init__(self, design: Any, *, period: float, sets: MpcSets, substeps: int = 1,
                 accept_acceptable: bool = False, ipopt_options: dict | None = None,
                 name: str = "nonlinear-mpc", weights: str = "per-time"):
        ca = _casadi()
        n, d, N = design.n, design.d, sets.horizon
        self.period, self.name, self.accept_acceptable = float(period), name, accept_acceptable
        self._n, self._d, self._N = n, d, N
        Q, R = stage_weights(design, period, weights)
        w8 = MpcWeights.checked(Q, R, design.Q_F, design.goal, n=n, d=d,
                                convention=design.cost_convention)
        self.weights = w8
        from mrverify.design.symbolic import make_symbols
        syms = make_symbols(design.states)
        xs, ws = ca.SX.sym("x", n), ca.SX.sym("w", d)
        f = _to_casadi(ca, list(design.f), syms, xs)
        G = ca.reshape(_to_casadi(ca, list(design.g.T), syms, xs), n, d)
        ode = ca.Function("ode", [xs, ws], [f + G @ ws])
        h, xk = self.period / int(substeps), xs
        for _ in range(int(substeps)):
            k1 = ode(xk, ws)
            k2 = ode(xk + h / 2 * k1, ws)
            k3 = ode(xk + h / 2 * k2, ws)
            k4 = ode(xk + h * k3, ws)
            xk = xk + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        self.step = ca.Function("rk4", [xs, ws], [xk])
        X, U = ca.SX.sym("X", n, N + 1), ca.SX.sym("U", d, N)
        g_, Q, R, QF = w8.goal, w8.Q, w8.R, w8.Q_F
        J = 0
        for k in w8.stage_steps(N):
            e = X[:, k] - g_
            J += e.T @ Q @ e
        for k in range(N):
            J += U[:, k].T @ R @ U[:, k]
        J += (X[:, N] - g_).T @ QF @ (X[:, N] - g_)
        self._cost = ca.Function("cost", [X, U], [J])
        cons, lbg, ubg = [], [], []
        for k in range(N):
            cons.append(self.step(X[:, k], U[:, k]) - X[:, k + 1])
            lbg.append(np.zeros(n))
            ubg.append(np.zeros(n))
        for k in range(N + 1):
            if sets.state_rows.shape[0]:
                cons.append(sets.state_rows @ X[:, k])
                lbg.append(np.full(sets.state_rows.shape[0], -np.inf))
                ubg.append(sets.state_rhs[k])
            if k < N and sets.input_rows.shape[0]:
                cons.append(sets.input_rows @ U[:, k])
                lbg.append(np.full(sets.input_rows.shape[0], -np.inf))
                ubg.append(sets.input_rhs[k])
        z = ca.vertcat(ca.vec(X), ca.vec(U))
        opts = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False,
                "ipopt.max_iter": 500}
        opts.update({f"ipopt.{k}": v for k, v in (ipopt_options or {}).items()})
        self._solver = ca.nlpsol("nmpc", "ipopt", {"x": z, "f": J, "g": ca.vertcat(*cons)}, opts)
        self._lbg, self._ubg = np.concatenate(lbg), np.concatenate(ubg)
        self._nz = n * (N + 1) + d * N
        self._last: tuple[float, np.ndarray, np.ndarray] | None = None

    @classmethod
    def from_design(cls, design: Any, *, rate_hz: float, horizon: int, tightening: bool | str = False,
                    sets: Any = None, substeps: int = 1, accept_acceptable: bool = False,
                    ipopt_options: dict | None = None, weights: str = "per-time") -> NonlinearMpc:
        """Nonlinear MPC of ``design`` at ``rate_hz`` with ``horizon`` steps.

        ``weights`` as in :meth:`LinearMpc.from_design`.

        Raises
        ------
        ImportError
            Without casadi (``pip install mrverify[nmpc]``).
        """
        _casadi()
        period = rate_period(design, rate_hz)
        N = check_horizon(horizon)
        if int(substeps) != substeps or substeps < 1:
            raise ValueError(f"substeps must be a positive integer, got {substeps!r}")
        sets = MpcSets.coerce(sets if sets is not None else
                              baseline_sets(design, period=period, horizon=N, tightening=tightening))
        if sets.horizon != N:
            raise ValueError(f"sets have horizon {sets.horizon}, expected horizon={N}")
        return cls(design, period=period, sets=sets, substeps=int(substeps),
                   accept_acceptable=accept_acceptable, ipopt_options=ipopt_options,
                   name=f"nonlinear-mpc-{float(rate_hz):g}Hz", weights=weights)

    @property
    def horizon(self) -> int:
        return self._N

    def cost(self, X: Any, U: Any) -> float:
        """The objective the solver minimises at states ``X`` (N + 1, n) and inputs ``U`` (N, d)."""
        n, d, N = self._n, self._d, self._N
        X, U = np.asarray(X, dtype=float), np.asarray(U, dtype=float)
        if X.shape != (N + 1, n) or U.shape != (N, d):
            raise ValueError(f"X must have shape ({N + 1}, {n}) and U ({N}, {d}), "
                             f"got {X.shape} and {U.shape}")
        return float(self._cost(X.T, U.T))

    def reset(self) -> None:
        """Forget the previous solution (warm start and fallback)."""
        self._last = None

    def _guess(self, x: np.ndarray, t: float) -> np.ndarray:
        d, N = self._d, self._N
        X, U = np.tile(x[:, None], (1, N + 1)), np.zeros((d, N))
        if self._last is not None:
            s, Xp, Up = self._last
            j = int(round((t - s) / self.period))
            if 0 <= j <= N:
                X[:, : N + 1 - j] = Xp[:, j:]
                X[:, N + 1 - j:] = Xp[:, -1:]
                U[:, : N - j] = Up[:, j:]
        X[:, 0] = x
        return np.concatenate([X.ravel(order="F"), U.ravel(order="F")])

    def plan(self, x: Any, t: float) -> PlanResult:
        """Plan from the measured state ``x`` at ``t``; the input applied is ``w*_0``."""
        start = time.perf_counter()
        n, d, N = self._n, self._d, self._N
        x = np.array(x, dtype=float).reshape(-1)
        if x.shape != (n,) or not np.all(np.isfinite(x)):
            raise ValueError(f"state x must be a finite vector of length {n}, got {x.shape}")
        lbx, ubx = np.full(self._nz, -np.inf), np.full(self._nz, np.inf)
        lbx[:n] = ubx[:n] = x
        guess = self._guess(x, float(t))
        t_solve = time.perf_counter()
        res = self._solver(x0=guess, lbx=lbx, ubx=ubx, lbg=self._lbg, ubg=self._ubg)
        solve_time = time.perf_counter() - t_solve  # the whole IPOPT call
        status = str(self._solver.stats().get("return_status", "unknown"))
        ok = SolverStatus.parse(status).ok or (self.accept_acceptable
                                               and status == IPOPT_ACCEPTABLE)
        if ok:
            z = np.asarray(res["x"]).ravel()
            X = z[: n * (N + 1)].reshape((n, N + 1), order="F")
            U = z[n * (N + 1):].reshape((d, N), order="F")
            self._last = (float(t), X, U)
            return PlanResult(v=U[:, 0].copy(), xbar=x.copy(), status=status, ok=True,
                              solve_time=solve_time, wall_time=time.perf_counter() - start,
                              predicted=X.T.copy())
        v, note = np.zeros(d), f"fallback: {status} and no previous plan; w = 0"
        if self._last is not None:
            s, _, Up = self._last
            j = int(round((float(t) - s) / self.period))
            if 0 <= j < N:
                v, note = Up[:, j].copy(), f"fallback: {status}; shifted plan from t={s:g}, w = w*[{j}]"
            elif j >= N:
                note = f"fallback: {status}; plan from t={s:g} exhausted, w = 0"
        logger.warning("%s at t=%g: %s", self.name, float(t), note)
        return PlanResult(v=v, xbar=x.copy(), status=status, ok=False, solve_time=solve_time,
                          wall_time=time.perf_counter() - start, note=note)

    def __repr__(self) -> str:
        return f"NonlinearMpc(name={self.name!r}, T={self.period:g}, N={self._N})"
