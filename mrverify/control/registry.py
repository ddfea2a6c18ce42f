"""Controllers by name: the planner and low level of each strategy the tool compares.

A *strategy* (``"proposed"``, ``"linear-mpc"``, ``"nonlinear-mpc"``) is a planner
kind and a low level (or none). ``build_controller(design, name)`` is the one place
that turns a strategy name into a planner and a low-level controller, and the
one table where a name is looked up: the closed loop and the falsifier use what
the low level declares (:mod:`mrverify.control.low_level.protocol`), never its name.

A new low level is added by its own module and one call,
:func:`register_low_level` (its factory: an object with ``from_design(design, *,
margin)`` and the protocol's declarations ``properties`` and ``error_state``),
and a strategy that runs it, :func:`register_strategy`. A registration holds in its
process (and in worker processes forked after it, as a campaign's pool on Linux);
a process started otherwise (a Dask worker, a spawned pool) registers on import of
the module that defines the low level. Functions raise the
package's errors (:class:`mrverify.errors.BadInput`), so libraries, studies,
figure scripts and the CLI share them without going through the command line.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from mrverify.control.low_level.protocol import Traits, traits_of
from mrverify.errors import BadInput, UnsupportedDesign

logger = logging.getLogger(__name__)

__all__ = ["CONTROLLERS", "PLANNERS", "Strategy", "build_controller", "build_low_level",
           "low_level_factory", "low_level_traits", "planner_period", "register_low_level",
           "register_strategy", "strategy", "strategy_names", "unregister_low_level",
           "unregister_strategy"]

#: The built-in strategy names accepted by :func:`build_controller`.
CONTROLLERS = ("proposed", "linear-mpc", "nonlinear-mpc")
#: Planner kinds a strategy may name.
PLANNERS = ("tube-mpc", "linear-mpc", "nonlinear-mpc")


@dataclass(frozen=True)
class Strategy:
    """A strategy: its name, planner kind, low level (a registered name, or None) and label.

    The label starts the run's label, e.g. ``"proposed (2 Hz, N = 10)"``.
    """

    name: str
    planner: str
    low_level: str | None
    label: str


def _cbf_qp():
    from mrverify.control.low_level.cbf_qp import CbfQp

    return CbfQp


#: The built-in low levels by name: a loader of the factory (imported on first use).
_BUILTIN_LOW_LEVELS: dict[str, Callable[[], Any]] = {"clf-cbf-qp": _cbf_qp}
#: The low levels :func:`register_low_level` added: their factories.
_LOW_LEVELS: dict[str, Any] = {}
_STRATEGIES: dict[str, Strategy] = {
    "proposed": Strategy("proposed", "tube-mpc", "clf-cbf-qp", "proposed"),
    "linear-mpc": Strategy("linear-mpc", "linear-mpc", None, "linear MPC"),
    "nonlinear-mpc": Strategy("nonlinear-mpc", "nonlinear-mpc", None, "nonlinear MPC"),
}
_BUILTIN_STRATEGIES = {name: _STRATEGIES[name] for name in CONTROLLERS}


def register_low_level(name: str, factory: Any, *, replace: bool = False) -> None:
    """Make the low level ``factory`` available to strategies as ``name``.

    Parameters
    ----------
    name : str
    factory : object
        Has ``from_design(design, *, margin=None)`` returning a
        :class:`~mrverify.control.low_level.protocol.LowLevel` (``margin`` is the
        certified sampled-data margin where the strategy passes one, else None), and
        the declarations ``properties`` and ``error_state`` (a class with class
        attributes, as :class:`~mrverify.control.low_level.cbf_qp.CbfQp`).
    replace : bool
        Allow ``name`` to be registered already (a built-in name never is replaced).

    Raises
    ------
    BadInput
        On a name taken (without ``replace``) or built in.
    TypeError
        When ``factory`` has no ``from_design`` or lacks a declaration.

    Examples
    --------
    >>> class Zero:
    ...     properties, error_state = ("property_1", "property_3"), False
    ...     @classmethod
    ...     def from_design(cls, design, *, margin=None):
    ...         return cls()
    >>> register_low_level("zero", Zero)
    >>> register_strategy("tube-zero", planner="tube-mpc", low_level="zero")
    >>> low_level_traits("tube-zero").properties
    ('property_1', 'property_3')
    >>> unregister_strategy("tube-zero"); unregister_low_level("zero")
    """
    if name in _BUILTIN_LOW_LEVELS or (name in _LOW_LEVELS and not replace):
        raise BadInput(f"low level {name!r} is registered already")
    if not callable(getattr(factory, "from_design", None)):
        raise TypeError(f"low level {name!r}: the factory needs a from_design(design, *, margin) "
                        f"method, got {type(factory).__name__}")
    traits_of(factory)
    _LOW_LEVELS[name] = factory


def unregister_low_level(name: str) -> None:
    """Remove a low level :func:`register_low_level` added (built-in ones stay)."""
    if name not in _LOW_LEVELS:
        raise BadInput(f"low level {name!r}: not a registered, removable low level")
    users = [s.name for s in _STRATEGIES.values() if s.low_level == name]
    if users:
        raise BadInput(f"low level {name!r} is run by {', '.join(users)}: unregister those first")
    del _LOW_LEVELS[name]


def register_strategy(name: str, *, planner: str, low_level: str | None, label: str | None = None,
                      replace: bool = False) -> Strategy | None:
    """Add the strategy ``name`` (planner kind, low-level name); returns the one it replaced.

    ``replace=True`` may also rebind a built-in name (e.g. ``"proposed"`` with another
    low level, for every command that runs it); :func:`unregister_strategy` restores it.

    Raises
    ------
    BadInput
        On a name taken (without ``replace``), an unknown planner kind or low level.

    Examples
    --------
    >>> register_strategy("tube-only", planner="tube-mpc", low_level=None)
    >>> low_level_traits("tube-only").error_state
    False
    >>> unregister_strategy("tube-only")
    """
    if name in _STRATEGIES and not replace:
        raise BadInput(f"controller {name!r} is registered already")
    if planner not in PLANNERS:
        raise BadInput(f"planner {planner!r}: expected one of {', '.join(PLANNERS)}")
    known = (*_BUILTIN_LOW_LEVELS, *_LOW_LEVELS)
    if low_level is not None and low_level not in known:
        raise BadInput(f"low level {low_level!r}: expected one of {', '.join(known)}")
    previous = _STRATEGIES.get(name)
    _STRATEGIES[name] = Strategy(name, planner, low_level, name if label is None else label)
    return previous


def unregister_strategy(name: str) -> None:
    """Remove a strategy :func:`register_strategy` added, or restore a built-in one."""
    if name in _BUILTIN_STRATEGIES:
        _STRATEGIES[name] = _BUILTIN_STRATEGIES[name]
    elif _STRATEGIES.pop(name, None) is None:
        raise BadInput(f"controller {name!r}: not registered")


def strategy_names() -> tuple[str, ...]:
    """Every strategy name, built-in ones first (:data:`CONTROLLERS`)."""
    return tuple(_STRATEGIES)


def strategy(name: str) -> Strategy:
    """The strategy ``name``; BadInput naming the accepted ones otherwise."""
    try:
        return _STRATEGIES[name]
    except (KeyError, TypeError):
        raise BadInput(f"controller {name!r}: expected one of {', '.join(_STRATEGIES)}") from None


def low_level_factory(name: str) -> Any | None:
    """The factory of the low level the strategy ``name`` runs (None: no low level)."""
    key = strategy(name).low_level
    if key is None:
        return None
    loader = _BUILTIN_LOW_LEVELS.get(key)
    return loader() if loader is not None else _LOW_LEVELS[key]


def low_level_traits(name: str) -> Traits:
    """What the low level of the strategy ``name`` declares (properties, error state).

    Examples
    --------
    >>> low_level_traits("proposed").error_state, low_level_traits("linear-mpc").error_state
    (True, False)
    """
    return traits_of(low_level_factory(name))


def build_low_level(design: Any, name: str, *, sampled_data_margin: float | None = None):
    """The low level of the strategy ``name`` for ``design``, or None when it has none."""
    factory = low_level_factory(name)
    return None if factory is None else factory.from_design(design, margin=sampled_data_margin)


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
    from mrverify.control.planner.mpc_sets import rate_period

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
        One of :data:`CONTROLLERS` or a name :func:`register_strategy` added.
    rate_hz : float, optional
        Planner rate (default: the design's).
    horizon : int, optional
        Planner horizon (default: the design's).
    weights : str
        Baselines' stage weights, ``"per-time"`` (default, as the library's
        baselines) or ``"per-step"``; see :func:`mrverify.control.planner.mpc_sets.stage_weights`.
    sampled_data_margin : float, optional
        Passed to the low level's ``from_design`` as ``margin``.
    solver : {"auto", "clarabel", "daqp"}
        The QP solver of the tube MPC and of the linear MPC
        (:func:`mrverify.control.planner.qp_dense_choice.make_planner_qp`); ``"auto"`` is DAQP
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
    from mrverify.control.planner.qp_dense_choice import SOLVERS

    if solver not in SOLVERS:
        raise BadInput(f"solver {solver!r}: expected one of {', '.join(SOLVERS)}")
    period = planner_period(design, rate_hz)
    N = design.horizon if horizon is None else horizon
    rate = f"{1 / period:g} Hz, N = {N}"
    spec = strategy(name)
    planner = _PLANNER_BUILDERS[spec.planner](design, period, N, weights, solver)
    low = build_low_level(design, name, sampled_data_margin=sampled_data_margin)
    return planner, low, f"{spec.label} ({rate})"


def _tube_mpc(design: Any, period: float, N: int, weights: str, solver: str):
    from mrverify.control.planner.tube_mpc import TubeMpc
    from mrverify.tube.sets_for_design import compute_sets

    sets = compute_sets(design, period=period, horizon=N)
    if sets.terminal_rows is None:
        logger.warning("proposed planner without a terminal constraint: X_F is %s (%s)",
                       sets.terminal_status, sets.terminal.reason)
    return _with_solver(lambda: TubeMpc.from_design(design, sets, solver=solver), solver)


def _linear_mpc(design: Any, period: float, N: int, weights: str, solver: str):
    from mrverify.control.planner.baselines import LinearMpc

    # the tube E_j of the design's planner period, applied at the same times (a tube
    # rebuilt at a faster rate would add all of S_e_bar every step: see docs/methods/rate-sweep.md)
    return _with_solver(lambda: LinearMpc.from_design(
        design, rate_hz=1 / period, horizon=N, tightening="design-time", weights=weights,
        solver=solver), solver)


def _nonlinear_mpc(design: Any, period: float, N: int, weights: str, solver: str):
    from mrverify.control.planner.baselines import NonlinearMpc

    try:
        return NonlinearMpc.from_design(design, rate_hz=1 / period, horizon=N,
                                        tightening="design-time", weights=weights)
    except ImportError as exc:
        raise UnsupportedDesign("controller", f"nonlinear-mpc needs casadi ({exc})") from None


#: The builder of each planner kind: ``(design, period, N, weights, solver) -> planner``.
_PLANNER_BUILDERS: dict[str, Callable[..., Any]] = {
    "tube-mpc": _tube_mpc, "linear-mpc": _linear_mpc, "nonlinear-mpc": _nonlinear_mpc}


def _with_solver(build, solver: str):
    """``build()``; an explicit ``solver="daqp"`` that cannot be used is UnsupportedDesign."""
    from mrverify.control.planner.qp_dense import DaqpUnsuitable

    try:
        return build()
    except ImportError as exc:
        if solver != "daqp":
            raise
        raise UnsupportedDesign("solver", f"daqp needs the package (a dependency of "
                                          f"mrverify: reinstall mrverify): {exc}") from None
    except DaqpUnsuitable as exc:
        raise UnsupportedDesign("solver", f"daqp takes small well-conditioned QPs: {exc}") from None
