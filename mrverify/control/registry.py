"""Controllers by name: the planner and low level of each strategy the tool compares.

``build_controller(design, name)`` is the one place that turns a strategy name
(``"proposed"``, ``"linear-mpc"``, ``"nonlinear-mpc"``) into a planner and a
low-level controller. It raises the package's errors
(:class:`mrverify.errors.BadInput`), so libraries, studies, figure scripts and
the CLI share it without going through the command line.
"""

from __future__ import annotations

import logging
from typing import Any

from mrverify.errors import BadInput, UnsupportedDesign

logger = logging.getLogger(__name__)

__all__ = ["CONTROLLERS", "build_controller", "planner_period"]

#: Strategy names accepted by :func:`build_controller`.
CONTROLLERS = ("proposed", "linear-mpc", "nonlinear-mpc")


def planner_period(design: Any, rate_hz: float | None) -> float:
    """The planner period of a run at ``rate_hz`` (the design's own when None).

    Raises
    ------
    BadInput
        When ``1 / rate_hz`` is not a whole multiple of the low-level period.

    Examples
    --------
    >>> from mrverify.design import load_embedded
    >>> planner_period(load_embedded(), 20)
    0.05
    """
    from mrverify.control.mpc_sets import rate_period

    if rate_hz is None:
        return design.planner_period
    try:
        return rate_period(design, rate_hz)
    except (TypeError, ValueError) as exc:
        raise BadInput(f"planner rate {rate_hz!r} Hz: expected a rate whose period is a whole "
                       f"multiple of the low-level period {design.low_level_period:g} s "
                       f"({exc})") from None


def build_controller(design: Any, name: str, *, rate_hz: float | None = None,
                     horizon: int | None = None, weights: str = "per-time",
                     sampled_data_margin: float | None = None, solver: str = "auto"):
    """(planner, low level or None, label) for the strategy ``name``.

    Parameters
    ----------
    design : Design
    name : str
        One of :data:`CONTROLLERS`.
    rate_hz : float, optional
        Planner rate (default: the design's).
    horizon : int, optional
        Planner horizon (default: the design's).
    weights : str
        Baselines' stage weights, ``"per-time"`` (default, as the library's
        baselines) or ``"per-step"``; see :func:`mrverify.control.mpc_sets.stage_weights`.
    solver : {"auto", "clarabel", "daqp"}
        The QP solver of the tube MPC and of the linear MPC
        (:func:`mrverify.control.qp_dense_choice.make_planner_qp`); ``"auto"`` is DAQP
        when it is installed and the QP fits. The nonlinear MPC ignores it.

    Baselines use the tube of the design's planner period at the same times.

    Raises
    ------
    BadInput
        On an unknown ``name`` or ``solver``, or a rate that is not a whole
        multiple of the low-level period.
    UnsupportedDesign
        When the strategy needs an optional dependency that is not installed
        (casadi, or daqp for ``solver="daqp"``) or ``solver="daqp"`` does not fit the QP.
    """
    from mrverify.control.qp_dense_choice import SOLVERS

    if solver not in SOLVERS:
        raise BadInput(f"solver {solver!r}: expected one of {', '.join(SOLVERS)}")
    period = planner_period(design, rate_hz)
    N = design.horizon if horizon is None else horizon
    rate = f"{1 / period:g} Hz, N = {N}"
    if name == "proposed":
        from mrverify.control.cbf_qp import CbfQp
        from mrverify.control.tube_mpc import TubeMpc
        from mrverify.tube.sets_for_design import compute_sets

        sets = compute_sets(design, period=period, horizon=N)
        if sets.terminal_rows is None:
            logger.warning("proposed planner without a terminal constraint: X_F is %s (%s)",
                           sets.terminal_status, sets.terminal.reason)
        planner = _with_solver(lambda: TubeMpc.from_design(design, sets, solver=solver), solver)
        return planner, CbfQp.from_design(design, margin=sampled_data_margin), f"proposed ({rate})"
    if name == "linear-mpc":
        from mrverify.control.baselines import LinearMpc

        # the tube E_j of the design's planner period, applied at the same times (a tube
        # rebuilt at a faster rate would add all of S_e_bar every step: see README)
        planner = _with_solver(lambda: LinearMpc.from_design(
            design, rate_hz=1 / period, horizon=N, tightening="design-time", weights=weights,
            solver=solver), solver)
        return planner, None, f"linear MPC ({rate})"
    if name == "nonlinear-mpc":
        from mrverify.control.baselines import NonlinearMpc

        try:
            planner = NonlinearMpc.from_design(design, rate_hz=1 / period, horizon=N,
                                               tightening="design-time", weights=weights)
        except ImportError as exc:
            raise UnsupportedDesign("controller", f"nonlinear-mpc needs casadi ({exc})") from None
        return planner, None, f"nonlinear MPC ({rate})"
    raise BadInput(f"controller {name!r}: expected one of {', '.join(CONTROLLERS)}")


def _with_solver(build, solver: str):
    """``build()``; an explicit ``solver="daqp"`` that cannot be used is UnsupportedDesign."""
    from mrverify.control.qp_dense import DaqpUnsuitable

    try:
        return build()
    except ImportError as exc:
        if solver != "daqp":
            raise
        raise UnsupportedDesign("solver", f"daqp needs the package (pip install "
                                          f"'mrverify[fast]'): {exc}") from None
    except DaqpUnsuitable as exc:
        raise UnsupportedDesign("solver", f"daqp takes small well-conditioned QPs: {exc}") from None
