"""The constraint data an MPC planner reads, validated once: :class:`MpcSets`.

The tube floor's one record, :class:`mrverify.tube.sets_for_design.DesignSets`,
carries the tightened constraints under the same names and the discrete model
(:class:`~mrverify.tube.discretise.DiscreteModel`) whose ``A_K``, ``B_K`` and ``K``
are the FTOCP's prediction model; :meth:`MpcSets.from_design_sets` takes them as
they are (the arrays are already read-only, nothing is copied) and checks every
shape, so that a mismatch is reported by field name when the planner is built and
not as a solver error later. ``A_K``, ``B_K`` and ``K`` are fields here, not a
model record: they are the data of one QP, which for a baseline without the
prestabilising gain is ``(A_K - B_K K, B_K, 0)`` and in a test any small problem
written by hand, not a discretised design.

:meth:`MpcSets.untightened` builds the same data without a tube (``E_k = {0}``
for every k, no terminal set), for the baselines run without tightening, and
:func:`resample_tightening` carries the design-rate tightening over to a finer
time grid (the baselines' ``tightening="design-time"``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from mrverify.timing import ceil_steps, same_time, whole_steps
from mrverify.tube.discretise import closed_loop, discretise
from mrverify.tube.sets_for_design import DesignSets, compute_sets, resolve_gain

__all__ = ["MpcSets", "baseline_sets", "check_horizon", "compute_mpc_sets", "rate_period",
           "resample_tightening"]


def _frozen(a: Any, name: str, shape: tuple[int | None, ...]) -> np.ndarray:
    if (isinstance(a, np.ndarray) and a.dtype == np.float64 and not a.flags.writeable
            and a.base is None):
        arr = a  # a read-only array that owns its data (the tube floor's): shared, not copied
    else:
        try:
            arr = np.array(a, dtype=float)
        except (TypeError, ValueError):
            raise TypeError(f"sets.{name} must be a numeric array, got {type(a).__name__}") from None
    if arr.ndim != len(shape) or any(s is not None and s != t for s, t in zip(shape, arr.shape,
                                                                             strict=True)):
        want = "(" + ", ".join("*" if s is None else str(s) for s in shape) + ")"
        raise ValueError(f"sets.{name} must have shape {want}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"sets.{name} must have finite entries")
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True)
class MpcSets:
    """Model and (tightened) constraints of the FTOCP, all in the paper's convention.

    Validated and frozen on construction (also by ``dataclasses.replace``).

    Attributes
    ----------
    A_K, B_K : ndarray, shapes (n, n), (n, d)
        ``T_reset (A_bar + B_bar K)`` and ``T_reset B_bar`` at the planner period.
    K : ndarray, shape (d, n)
        Tube gain; the applied input is ``v + K x``.
    state_rows : ndarray, shape (m_x, n)
    state_rhs : ndarray, shape (N + 1, m_x)
        ``state_rows @ x_k <= state_rhs[k]`` (already tightened by ``E_k``).
    input_rows : ndarray, shape (m_v, d)
    input_rhs : ndarray, shape (N + 1, m_v)
        ``input_rows @ (v_k + K x_k) <= input_rhs[k]`` (tightened by ``K E_k``).
    terminal_rows, terminal_rhs : ndarray or None
        ``X_F ⊖ E_N`` as ``terminal_rows @ x_N <= terminal_rhs``.
    terminal_reason : str
        Why there is no terminal set, when there is none.
    """

    A_K: np.ndarray
    B_K: np.ndarray
    K: np.ndarray
    state_rows: np.ndarray
    state_rhs: np.ndarray
    input_rows: np.ndarray
    input_rhs: np.ndarray
    terminal_rows: np.ndarray | None = None
    terminal_rhs: np.ndarray | None = None
    terminal_reason: str = ""

    @property
    def n(self) -> int:
        """State dimension."""
        return int(self.A_K.shape[0])

    @property
    def d(self) -> int:
        """Input dimension."""
        return int(self.B_K.shape[1])

    @property
    def horizon(self) -> int:
        """N (the right-hand sides have N + 1 rows)."""
        return int(self.state_rhs.shape[0]) - 1

    def __post_init__(self) -> None:
        fix = object.__setattr__
        A_K = _frozen(self.A_K, "A_K", (None, None))
        n = A_K.shape[0]
        fix(self, "A_K", _frozen(A_K, "A_K", (n, n)))
        fix(self, "B_K", _frozen(self.B_K, "B_K", (n, None)))
        d = self.B_K.shape[1]
        fix(self, "K", _frozen(self.K, "K", (d, n)))
        fix(self, "state_rows", _frozen(self.state_rows, "state_rows", (None, n)))
        fix(self, "state_rhs", _frozen(self.state_rhs, "state_rhs",
                                       (None, self.state_rows.shape[0])))
        N1 = self.state_rhs.shape[0]
        if N1 < 2:
            raise ValueError(f"sets.state_rhs must have N + 1 >= 2 rows, got {N1}")
        fix(self, "input_rows", _frozen(self.input_rows, "input_rows", (None, d)))
        fix(self, "input_rhs", _frozen(self.input_rhs, "input_rhs",
                                       (N1, self.input_rows.shape[0])))
        if (self.terminal_rows is None) != (self.terminal_rhs is None):
            raise ValueError("sets.terminal_rows and sets.terminal_rhs must be both given or both None")
        if self.terminal_rows is not None:
            fix(self, "terminal_rows", _frozen(self.terminal_rows, "terminal_rows", (None, n)))
            fix(self, "terminal_rhs", _frozen(self.terminal_rhs, "terminal_rhs",
                                              (self.terminal_rows.shape[0],)))
        fix(self, "terminal_reason", str(self.terminal_reason or ""))

    @classmethod
    def from_design_sets(cls, ds: DesignSets) -> MpcSets:
        """The FTOCP data of the tube floor's record (same arrays, checked, not copied)."""
        if not isinstance(ds, DesignSets):
            raise TypeError(f"expected a DesignSets (mrverify.tube.sets_for_design.compute_sets); "
                            f"got {type(ds).__name__}")
        m = ds.model
        return cls(m.A_K, m.B_K, m.K, ds.state_rows, ds.state_rhs, ds.input_rows,
                   ds.input_rhs, ds.terminal_rows, ds.terminal_rhs, ds.terminal_reason)

    @classmethod
    def coerce(cls, sets: MpcSets | DesignSets) -> MpcSets:
        """``sets`` itself, or :meth:`from_design_sets` of the tube floor's record.

        Raises
        ------
        TypeError
            For anything else (no matching by attribute names).
        ValueError
            Naming the field, the expected and the received shape.
        """
        if isinstance(sets, MpcSets):
            return sets
        if isinstance(sets, DesignSets):
            return cls.from_design_sets(sets)
        raise TypeError(f"sets must be an MpcSets or a DesignSets; got {type(sets).__name__}")

    @classmethod
    def untightened(cls, design: Any, *, period: float, horizon: int) -> MpcSets:
        """The FTOCP data of ``design`` at ``period`` with no tube and no terminal set.

        The model is the design's planning model discretised (zero-order hold)
        at ``period``; ``K`` is the design's gain, or its discrete LQR
        recomputed at ``period`` when the design asks for one
        (:func:`~mrverify.tube.sets_for_design.resolve_gain`). State rows are
        those of ``X_d`` only (no low level, so no ``S_x``), input rows those of
        ``V``, with the untightened right-hand sides at every step.

        Examples
        --------
        >>> from mrverify.design import load_embedded
        >>> s = MpcSets.untightened(load_embedded(), period=0.05, horizon=100)
        >>> s.horizon, s.input_rhs.shape
        (100, (101, 2))
        """
        horizon = check_horizon(horizon)
        A_bar, B_bar = discretise(design.A, design.B, period)
        K = resolve_gain(design, A_bar, B_bar)
        A_K, B_K = closed_loop(A_bar, B_bar, K, design.reset_T)
        N1 = horizon + 1
        return cls(A_K, B_K, K, design.X_d.A, np.tile(design.X_d.b, (N1, 1)),
                   design.V.A, np.tile(design.V.b, (N1, 1)),
                   terminal_reason="untightened problem: no terminal set")

    def __repr__(self) -> str:
        term = "none" if self.terminal_rows is None else f"{self.terminal_rows.shape[0]} rows"
        return (f"MpcSets(n={self.n}, d={self.d}, N={self.horizon}, "
                f"state rows={self.state_rows.shape[0]}, input rows={self.input_rows.shape[0]}, "
                f"terminal={term})")



def compute_mpc_sets(design: Any, *, period: float | None = None,
                     horizon: int | None = None) -> MpcSets:
    """:func:`~mrverify.tube.sets_for_design.compute_sets` as the planner's data."""
    return MpcSets.from_design_sets(compute_sets(design, period=period, horizon=horizon))


def rate_period(design: Any, rate_hz: float) -> float:
    """``1 / rate_hz`` after checking it is a whole number of low-level periods.

    Raises
    ------
    TypeError
        When ``rate_hz`` is not a number.
    BadInput (a ValueError)
        When the period is not a whole multiple of the low-level period
        (:func:`mrverify.timing.whole_steps`).

    Examples
    --------
    >>> from mrverify.design import load_embedded
    >>> rate_period(load_embedded(), 20)
    0.05
    """
    try:
        rate = float(rate_hz)
    except (TypeError, ValueError):
        raise TypeError(f"rate_hz must be a number, got {rate_hz!r}") from None
    if not np.isfinite(rate) or rate <= 0:
        raise ValueError(f"rate_hz must be positive, got {rate_hz!r}")
    period = 1.0 / rate
    whole_steps(period, design.low_level_period, what=f"rate_hz={rate_hz!r}: period")
    return period


def check_horizon(horizon: Any) -> int:
    """``horizon`` as a positive int, or a ValueError naming it."""
    if isinstance(horizon, bool) or int(horizon) != horizon or horizon < 1:
        raise ValueError(f"horizon must be a positive integer, got {horizon!r}")
    return int(horizon)


def resample_tightening(design_sets: Any, *, design_period: float, base: MpcSets,
                        period: float) -> MpcSets:
    """``base`` (model at ``period``) with the design-rate tightening at the same times.

    Step ``k`` of the fine grid (time ``k * period``) gets the right-hand sides
    of design step ``ceil(k * period / design_period)``: the tube ``E_j`` is
    nested increasing in ``j``, so the next design step's tightening is the
    conservative one. The terminal set is kept only when both horizons end at
    the same time.

    Raises
    ------
    ValueError
        When the fine horizon outlasts the design tube's, or the constraint
        rows differ.

    Examples
    --------
    >>> from mrverify.design import load_embedded
    >>> d = load_embedded()
    >>> coarse = MpcSets.untightened(d, period=0.5, horizon=10)
    >>> fine = MpcSets.untightened(d, period=0.05, horizon=100)
    >>> resample_tightening(coarse, design_period=0.5, base=fine, period=0.05).horizon
    100
    """
    ds = MpcSets.coerce(design_sets)
    N, Nd = base.horizon, ds.horizon
    idx = np.array([ceil_steps(k * period, design_period) for k in range(N + 1)], dtype=int)
    if idx[-1] > Nd:
        raise ValueError(f"horizon {N} at period {period:g} s covers {N * period:g} s, more than "
                         f"the design tube's {Nd} x {design_period:g} s")
    for name in ("state_rows", "input_rows"):
        a, b = getattr(ds, name), getattr(base, name)
        if a.shape != b.shape or not np.allclose(a, b, rtol=0.0, atol=1e-12):
            raise ValueError(f"{name} of the design-rate sets {a.shape} and of the base {b.shape} differ")
    same_end = idx[-1] == Nd and same_time(N * period, Nd * design_period)
    keep = same_end and ds.terminal_rows is not None
    reason = ds.terminal_reason if same_end else (
        "design-time tightening: the horizons end at different times, no terminal set")
    return MpcSets(base.A_K, base.B_K, base.K, base.state_rows, ds.state_rhs[idx],
                   base.input_rows, ds.input_rhs[idx],
                   ds.terminal_rows if keep else None, ds.terminal_rhs if keep else None,
                   "" if keep else reason)


def baseline_sets(design: Any, *, period: float, horizon: int, tightening: bool | str,
                  ) -> MpcSets:
    """The sets of a single-rate baseline at ``period``.

    ``tightening``: ``True`` or ``"rate"`` -- ``compute_sets`` at ``period``
    (the tube built with ``W`` per step of the new period); ``"design-time"``
    -- the design-rate tube at the same times (:func:`resample_tightening`);
    ``False`` or ``"none"`` -- :meth:`MpcSets.untightened`.
    """
    if tightening is True or tightening == "rate":
        return compute_mpc_sets(design, period=period, horizon=horizon)
    elif tightening is False or tightening == "none":
        return MpcSets.untightened(design, period=period, horizon=horizon)
    elif tightening == "design-time":
        base = MpcSets.untightened(design, period=period, horizon=horizon)
        return resample_tightening(compute_mpc_sets(design), design_period=design.planner_period,
                                   base=base, period=period)
    else:
        raise ValueError(f"unknown tightening {tightening!r}; accepted: True/'rate', "
                         "'design-time', False/'none'")


#: Baselines' stage-weight scalings; the first is the default of the library and the CLI.
WEIGHT_SCALINGS = ("per-time", "per-step")


def stage_weights(design: Any, period: float, scaling: str) -> tuple[np.ndarray, np.ndarray]:
    """Stage weights ``(Q, R)`` of a baseline planning every ``period`` seconds.

    ``"per-step"`` uses the design's Q and R at every step, whatever the rate;
    ``"per-time"`` multiplies them by ``period / design.planner_period`` so that
    the stage cost approximates the same integral over time as the design's
    planner (Q_F unchanged). With per-step weights a 100 Hz planner weighs the
    stages 50 times more against Q_F than a 2 Hz one.
    """
    if scaling == "per-step":
        factor = 1.0
    elif scaling == "per-time":
        factor = float(period) / float(design.planner_period)
    else:
        raise ValueError(f"weight scaling must be one of {', '.join(WEIGHT_SCALINGS)}; got {scaling!r}")
    return np.asarray(design.Q) * factor, np.asarray(design.R) * factor
