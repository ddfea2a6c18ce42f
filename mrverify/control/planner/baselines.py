"""The baselines of Section V: single-rate linear and nonlinear MPC, no low level.

:class:`LinearMpc`
    The FTOCP of the tube MPC (same construction, same pre-stabilised form) at
    another rate: the planning model discretised at ``1 / rate_hz``, the
    design's gain ``K`` (or its LQR recomputed at that period, as
    ``compute_sets`` decides), horizon ``horizon``, and the applied input is
    ``v*_0 + K x*_0`` -- held for one period of ``1 / rate_hz`` with no
    low-level correction (the simulator runs it with the low level off).
    ``prestabilised=False`` gives the plain form instead (``K = 0``: the cost
    charges the applied input, as the nonlinear MPC does).
    The cost follows ``design.cost_convention`` as for the tube MPC (with
    ``K = 0`` the two conventions differ only in the stage term at ``k = N``).

    * **Weights per step.** ``Q``, ``R`` and ``Q_F`` are used as given at every
      step, whatever the rate; they are *not* scaled by the period ratio. At
      100 Hz there are 50 times more stage terms per second than at 2 Hz, so the
      stage cost weighs more against ``Q_F`` than in the design -- the paper
      says "the same" weights and this reads it literally.
    * **Tightening.** ``tightening=True`` (or ``"rate"``) uses
      ``compute_sets(design, period=1/rate_hz, horizon=horizon)``: the tube of
      the same construction, with ``W`` the design's error set added at every
      step of the new period (the paper: "we use the constraint tightening
      from (ftocp)"). Since ``W`` is then added 5 or 10 times per design
      period, this tube is much larger and can empty the constraints (Segway
      Example 2 at 20 Hz, N = 20: the theta bound goes negative).
      ``"design-time"`` keeps the design-rate tube and applies ``E_j`` of the
      design step at or after each time (:func:`~mrverify.control.planner.mpc_sets.resample_tightening`).
      ``tightening=False`` (or ``"none"``) uses :meth:`MpcSets.untightened`:
      ``X_d`` and ``V`` at every step, no terminal set.

:class:`NonlinearMpc`
    See :mod:`mrverify.control.planner.mpc_nonlinear` (needs the ``nmpc`` extra).

The rate must divide into whole low-level periods: ``(1 / rate_hz) / dt`` an
integer, so that the simulator can hold the input on its 1 ms grid.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from mrverify.control.planner._qp_mpc import QpSolution
from mrverify.control.planner.mpc_nonlinear import NonlinearMpc, casadi_installed
from mrverify.control.planner.mpc_sets import (
    MpcSets,
    baseline_sets,
    check_horizon,
    rate_period,
    stage_weights,
)
from mrverify.control.planner.protocol import PlanResult
from mrverify.control.planner.tube_mpc import TubeMpc

__all__ = ["LinearMpc", "NonlinearMpc", "casadi_installed", "rate_period"]


class LinearMpc:
    """Single-rate linear MPC baseline (implements ``Planner``); see the module docstring.

    Build it with :meth:`from_design`. ``plan`` and its fallback are those of
    :class:`~mrverify.control.planner.tube_mpc.TubeMpc`.

    Examples
    --------
    >>> from mrverify.design import load_embedded
    >>> mpc = LinearMpc.from_design(load_embedded(), rate_hz=20, horizon=100, tightening=False)
    >>> mpc.period, mpc.horizon
    (0.05, 100)
    """

    def __init__(self, mpc: TubeMpc, *, tightening: bool | str):
        self._mpc = mpc
        self.period = mpc.period
        self.tightening = tightening

    @classmethod
    def from_design(cls, design: Any, *, rate_hz: float, horizon: int,
                    tightening: bool | str = True, prestabilised: bool = True,
                    sets: Any = None, backend: str = "clarabel",
                    weights: str = "per-time", solver: str = "auto") -> LinearMpc:
        """Linear MPC of ``design`` at ``rate_hz`` with ``horizon`` steps.

        Parameters
        ----------
        design : Design
        rate_hz : float
            Update rate; ``1 / rate_hz`` must be a multiple of the low-level period.
        horizon : int
        tightening : bool or {"rate", "design-time", "none"}
            ``True``/``"rate"``: ``compute_sets`` at ``1 / rate_hz``;
            ``"design-time"``: the design-rate tube at the same times;
            ``False``/``"none"``: no tightening (see :func:`baseline_sets`).
        prestabilised : bool
            True: the FTOCP's form, applied input ``v*_0 + K x*_0``, ``R`` on
            ``v`` (``cost_convention = "paper"``) or on ``v + K x`` (``"published"``).
            False: ``K = 0`` (model ``A_K - B_K K = T A_bar``), applied input
            ``v*_0`` and the cost on the applied input, as in :class:`NonlinearMpc`;
            the constraint right-hand sides are kept as they are.
        sets : optional
            Precomputed sets at this period and horizon (skips ``compute_sets``).
        backend : {"clarabel", "cvxpy"}
        solver : {"auto", "clarabel", "daqp"}
            The QP solver with the direct backend (see :class:`TubeMpc`).
        weights : {"per-time", "per-step"}
            Stage weights scaled by the period ratio (default, as the CLI's), or as
            given at every step (see :func:`~mrverify.control.planner.mpc_sets.stage_weights`).
        """
        period = rate_period(design, rate_hz)
        Q, R = stage_weights(design, period, weights)
        N = check_horizon(horizon)
        sets = MpcSets.coerce(sets if sets is not None else
                              baseline_sets(design, period=period, horizon=N, tightening=tightening))
        if sets.horizon != N:
            raise ValueError(f"sets have horizon {sets.horizon}, expected horizon={N}")
        if not prestabilised:
            sets = dataclasses.replace(sets, A_K=sets.A_K - sets.B_K @ sets.K,
                                       K=np.zeros_like(sets.K))
        name = f"linear-mpc-{float(rate_hz):g}Hz"
        mpc = TubeMpc(sets, Q=Q, R=R, Q_F=design.Q_F, goal=design.goal,
                      period=period, backend=backend, convention=design.cost_convention,
                      name=name, solver=solver)
        return cls(mpc, tightening=tightening)

    @property
    def horizon(self) -> int:
        return self._mpc.horizon

    @property
    def sets(self) -> MpcSets:
        return self._mpc.sets

    @property
    def K(self) -> np.ndarray:
        return self._mpc.K

    @property
    def solver(self) -> str:
        """The QP solver chosen (``"daqp"``, ``"clarabel"`` or ``"cvxpy"``)."""
        return self._mpc.solver

    def plan(self, x: Any, t: float) -> PlanResult:
        """Plan from the measured state ``x`` at ``t``: ``v*_0 + K x*_0``."""
        return self._mpc.plan(x, t)

    def solve(self, x: Any) -> QpSolution:
        """The raw QP solution from ``x`` (see :meth:`TubeMpc.solve`)."""
        return self._mpc.solve(x)

    def reset(self) -> None:
        """Forget the previous plan (used by the fallback)."""
        self._mpc.reset()

    def __repr__(self) -> str:
        return (f"LinearMpc(T={self.period:g}, N={self.horizon}, tightening={self.tightening}, "
                f"backend={self._mpc.backend!r}, solver={self._mpc.solver!r})")
