"""The hybrid closed loop of Rosolia & Ames: flows, resets, planner and low level.

Between planner times the true system ``x_dot = f(x) + g(x)(u + v)`` flows
with u held over each low-level period (zero-order hold, see
:mod:`mrverify.loop.integrate`) and v held over each planner period; the
planner state flows by ``x_bar_dot = A x_bar + B v`` (exact discretisation).
At each planner time ``t_k = k T`` (k >= 1) the reset ``x^+ = T_reset x^- +
p`` is applied, the planner is called with ``x^+`` and ``x_bar^+`` is taken
from its :class:`~mrverify.control.planner.protocol.PlanResult` (the paper's
eq. errorDynForCLF-CBF gives ``x_bar^+ = x^+``, so ``e^+ = 0``). At t = 0 the
planner is called with x0 and no reset.
"""

from __future__ import annotations

import gc
import logging
import math
import operator
import time
from collections.abc import Callable

import numpy as np

from mrverify.control.low_level.protocol import STATUS_TABLE, LowLevel
from mrverify.control.planner.protocol import Planner
from mrverify.design.schema import Design
from mrverify.errors import LowLevelStatus
from mrverify.loop._kernel_engine import (
    AUTO_COMPILE_SAMPLES,
    choose_kernel,
    flow_compiled,
    joined,
    planning_flow,
)
from mrverify.loop.barriers import (
    constraint_labels,
    h_e_function,
    h_x_function,
)
from mrverify.loop.integrate import make_step
from mrverify.loop.trajectory import Event, Trajectory
from mrverify.timing import whole_steps

__all__ = ["AUTO_COMPILE_SAMPLES", "simulate"]

logger = logging.getLogger(__name__)

#: The event of a non-optimal low-level solve by its status (StrEnum keys: a plain status
#: string from a low level's ``solve`` finds them too); any other status is "qp_error".
_EVENT_KIND = {LowLevelStatus.INFEASIBLE: "qp_infeasible", LowLevelStatus.NONFINITE: "qp_nonfinite"}


def _steps_per_period(planner: Planner, dt: float) -> tuple[float, int]:
    period = float(planner.period)
    return period, whole_steps(period, dt, what="planner.period")  # one check: mrverify.timing


def _low_level_fn(low_level: LowLevel | None, n: int, d: int):
    """``solve(args) -> (u, gamma, code)`` and the (status, ok) table the codes index.

    A low level with ``solve_flat`` (the protocol's allocation-free form) is called as it
    is, its codes indexing :data:`~mrverify.control.low_level.protocol.STATUS_TABLE`; any
    other through ``solve``, its (status, ok) pairs tabled as they come.
    """
    if low_level is None:
        zero = (0.0,) * d
        return (lambda args: (zero, math.nan, 0)), [("none", True)]
    fast = getattr(low_level, "solve_flat", None)
    if fast is not None:
        return fast, list(STATUS_TABLE)
    table: list[tuple[str, bool]] = []
    index: dict[tuple[str, bool], int] = {}

    def solve(args):
        a = np.asarray(args, dtype=float)
        r = low_level.solve(a[:n], a[n:2 * n], a[2 * n:])
        key = (str(r.status), bool(r.ok))
        if key not in index:
            index[key] = len(table)
            table.append(key)
        return tuple(np.asarray(r.u, dtype=float).reshape(d).tolist()), float(r.gamma), index[key]

    return solve, table


def simulate(design: Design, planner: Planner, low_level: LowLevel | None = None, *,
             duration: float | None = None, x0: np.ndarray | None = None,
             progress: Callable[[int, int], None] | None = None,
             integrator: str = "rk4", substeps: int = 2, engine: str = "auto") -> Trajectory:
    """Run the hybrid closed loop and record everything.

    Parameters
    ----------
    design : Design
    planner : Planner
        Called every ``planner.period`` seconds (a whole multiple of the
        design's low-level period; baselines may use another rate than the design).
    low_level : LowLevel, optional
        E.g. :class:`~mrverify.control.low_level.cbf_qp.CbfQp`; None applies u = 0 (baselines).
        A controller with ``solve_flat`` (as CbfQp) is called without array allocation
        (:mod:`mrverify.control.low_level.protocol`).
    duration : float, optional
        Seconds (default ``design.duration``), rounded to whole low-level periods.
    x0 : array_like, optional
        Initial state (default ``design.initial_state``).
    progress : callable, optional
        ``progress(samples_done, samples_total)``, called after each planner period.
    integrator : {"rk4", "euler10"}
    substeps : int
        RK4 steps per low-level period.
    engine : {"auto", "python", "numba"}
        Who runs the low-level flow between planner times. ``"numba"`` is the
        compiled kernel of :mod:`mrverify.loop.compiled` (a low level whose
        ``kernel_form`` it generates, the one-input closed-form CbfQp, or no low level;
        the same Trajectory to about 1e-12,
        timing fields apart; UsageError when it does not apply; compiled on
        first use, about 2 s, then cached on disk). ``"python"`` is the scalar
        loop. ``"auto"`` (default) takes the kernel when numba is importable, the
        low level is supported and the kernel is compiled already (in this
        process or the cache) or the run has at least
        :data:`AUTO_COMPILE_SAMPLES` samples; else, with the reason logged at
        debug, the scalar loop. Both give the same Trajectory, whose ``engine`` and
        ``engine_note`` say which ran and why the kernel did not.

    Returns
    -------
    Trajectory
        A run that produced a non-finite state stops there (``stopped=True``,
        a ``"nonfinite_state"`` event); planner exceptions propagate.

    Notes
    -----
    Every non-optimal low-level solve is an event (time, state, the input
    applied); the logger warns at the first of each run of consecutive ones
    and gives the count at the end. Python's cyclic garbage collector is paused
    inside each planner period's flow loop (which creates no reference cycles)
    and restored before the next planner call, so that a collection over a
    large heap cannot stall one 1 ms step.

    Examples
    --------
    >>> from mrverify.design import load_embedded
    >>> from mrverify.control.planner.protocol import PlanResult
    >>> class Hold:
    ...     period = 0.5
    ...     def plan(self, x, t):
    ...         return PlanResult(np.zeros(1), x.copy(), "optimal", True, 0.0, 0.0)
    >>> traj = simulate(load_embedded(), Hold(), duration=1.0)
    >>> traj.x.shape, traj.plan_index.tolist()
    ((1000, 4), [0, 500])
    """
    start_wall = time.perf_counter()
    n, d, dt = design.n, design.d, design.low_level_period
    period, m = _steps_per_period(planner, dt)
    duration = design.duration if duration is None else float(duration)
    total = int(round(duration / dt))
    if not math.isfinite(duration) or total < 1:
        raise ValueError(f"duration must be at least one low-level period ({dt} s), got {duration}")
    x_init = np.array(design.initial_state if x0 is None else x0, dtype=float).reshape(-1)
    if x_init.shape != (n,) or not np.all(np.isfinite(x_init)):
        raise ValueError(f"x0 must be a finite vector of shape ({n},), got {x_init.tolist()}")
    step = make_step(design, integrator=integrator, substeps=substeps)
    flow = planning_flow(design, dt, m)
    kern, engine_note = choose_kernel(engine, design, low_level, integrator, substeps, total)
    solve, table = _low_level_fn(low_level, n, d) if kern is None else (None, kern.table)
    T_r, p_r = design.reset_T, design.reset_p
    events: list[Event] = []
    xs, xbs, us, gs, codes, qtimes = [], [], [], [], [], []
    log = (xs, us, gs, codes, qtimes)
    plans: list[dict] = []
    clock = time.perf_counter
    x, stop_reason, i1 = tuple(x_init.tolist()), "", 0
    seq: list[tuple[float, ...]] | None = None
    xbar_end = x

    for k in range((total + m - 1) // m):
        i0, i1 = k * m, min(k * m + m, total)
        t_k = i0 * dt
        x_minus = np.array(x)
        xbar_minus = np.full(n, np.nan) if seq is None else np.array(seq[m])
        x_plus = x_minus if k == 0 else T_r @ x_minus + p_r
        _check_reset(design, t_k, x_plus, events)
        res, v, xbar_plus, record = _call_planner(planner, x_plus, t_k, i0, x_minus, xbar_minus,
                                                  x_plus, n, d, clock)
        plans.append(record)
        _check_plan(design, t_k, res, v, x_plus, events)
        if not (np.all(np.isfinite(v)) and np.all(np.isfinite(xbar_plus))):
            stop_reason = f"planner returned a non-finite v or xbar at t = {t_k:g}"
            events.append(Event(t_k, "nonfinite_state", stop_reason, x_plus))
            i1, xbar_end = i0, (x if seq is None else seq[m])
            break
        if kern is not None:
            seq = flow.sequence(xbar_plus, v)
            x, i1, stop_reason = flow_compiled(kern, x_plus, seq, v, i0, i1, dt, log, events,
                                                _qp_event)
            xbs.append(seq[:i1 - i0])
            xbar_end = seq[i1 - i0]
            if progress is not None:
                progress(i1, total)
            if stop_reason:
                break
            continue
        seq = [tuple(r) for r in flow.sequence(xbar_plus, v).tolist()]
        paused = gc.isenabled()
        if paused:          # the flow loop makes no reference cycles: no gen-2 pass mid-period
            gc.disable()
        try:
            x, i1, stop_reason = _flow(tuple(x_plus.tolist()), seq, tuple(v.tolist()), i0, i1, dt,
                                       solve, step, table, log, events)
        finally:
            if paused:
                gc.enable()
        xbs.extend(seq[:i1 - i0])
        xbar_end = seq[i1 - i0]
        if progress is not None:
            progress(i1, total)
        if stop_reason:
            break
    if stop_reason:
        logger.warning("run stopped: %s", stop_reason)
    if kern is not None:        # blocks of arrays, one per planner period
        xs, us, gs, codes, qtimes, xbs = (joined(b, w) for b, w in
                                          ((xs, n), (us, d), (gs, 0), (codes, 0), (qtimes, 0),
                                           (xbs, n)))
    n_bad = int(np.array([not ok for _, ok in table] + [False])[np.asarray(codes, dtype=int)].sum())
    if n_bad:
        logger.warning("low-level QP not optimal at %d of %d samples", n_bad, len(xs))
    return _assemble(design, xs, xbs, us, gs, codes, qtimes, table, plans, events, x, xbar_end, i1 * dt,
                     integrator if integrator == "euler10" else f"rk4/{substeps}",
                     period, stop_reason, clock() - start_wall,
                     engine="python" if kern is None else "numba", engine_note=engine_note)


def _flow(x: tuple, seq: list[tuple], vt: tuple, i0: int, i1: int, dt: float, solve, step,
          table: list[tuple[str, bool]], log: tuple[list, ...], events: list[Event]):
    """Samples ``i0 .. i1 - 1`` of one planner period; returns ``(x, i_stop, stop_reason)``."""
    xs, us, gs, codes, qtimes = log
    clock, add, n = time.perf_counter, operator.add, len(x)
    for i in range(i0, i1):
        tic = clock()
        u, gamma, code = solve(x + seq[i - i0] + vt)
        qtimes.append(clock() - tic)
        if not table[code][1]:
            _qp_event(events, i * dt, table[code][0], x, seq[i - i0], u)
        xs.append(x)
        us.append(u)
        gs.append(gamma)
        codes.append(code)
        try:
            x = step(x, tuple(map(add, u, vt)))
        except (ArithmeticError, ValueError):   # math-module overflow or domain error
            x = (math.nan,) * n
        if not math.isfinite(sum(x)):
            reason = f"non-finite state after the step from t = {i * dt:g}"
            events.append(Event(i * dt, "nonfinite_state", reason + " (state before it)",
                                np.array(xs[-1])))
            return x, i + 1, reason
    return x, i1, ""


def _qp_event(events: list[Event], t: float, status: str, x: tuple, xb: tuple, u: tuple) -> None:
    if not any(e.kind.startswith("qp_") for e in events[-1:]):
        logger.warning("low-level QP %s at t = %.4f s (x = %s)", status, t, list(x))
    events.append(Event(t, _EVENT_KIND.get(status, "qp_error"),
                        f"CLF-CBF QP {status}; applied u = {list(u)} (x_bar = {list(xb)})", np.array(x)))


_ROWS: dict[int, tuple] = {}
_MAX = np.maximum.reduce


def _rows(H) -> tuple:
    """``(H, A', b, |a_i|, nA, limit)`` of ``H``, computed once per set object (immutable).

    ``|b_i - a_i . p| <= nA max|p| + max|b|`` with ``nA = n max|A|``; ``limit`` is
    ``1e300 min(1, min_i |a_i|) - max|b|`` (``-inf`` with a zero row), so a point with
    ``nA max|p| < limit`` gives margins without overflow or division by zero.
    """
    hit = _ROWS.get(id(H))
    if hit is None or hit[0] is not H:
        if len(_ROWS) >= 64:
            _ROWS.clear()
        norms = np.linalg.norm(H.A, axis=1)
        low = float(norms.min())
        limit = 1e300 * min(1.0, low) - float(np.abs(H.b).max()) if low > 0.0 else -math.inf
        hit = _ROWS[id(H)] = (H, H.A.T, H.b[None, :], norms[None, :],
                              H.A.shape[1] * float(np.abs(H.A).max()), limit)
    return hit


def _outside(H, names, point: np.ndarray) -> str | None:
    """``"by 0.0031: theta <= 0.78"`` for the most violated row of ``H``, or None when inside.

    The margins are :func:`~mrverify.loop.barriers.halfspace_margins`'s expression with
    the set's transpose and row norms computed once (the same floats); floating-point
    warnings are silenced (by ``np.errstate``) only where one can arise.
    """
    if H.is_universe:
        return None
    _, At, b, norms, nA, limit = _rows(H)
    if nA * float(_MAX(np.abs(point))) < limit:     # finite, no overflow: no warning possible
        margins = ((b - point[None, :] @ At) / norms)[0]
    else:
        with np.errstate(all="ignore"):
            margins = ((b - point[None, :] @ At) / norms)[0]
    if not margins.size or margins.min() >= -1e-9:
        return None
    r = int(margins.argmin())
    return f"by {-margins[r]:.3g}: {constraint_labels(H, names)[r]}"


def _call_planner(planner, x_plan: np.ndarray, t_k: float, i0: int, x_minus: np.ndarray,
                  xbar_minus: np.ndarray, x_plus: np.ndarray, n: int, d: int, clock):
    """One planner call at ``t_k`` from ``x_plan``: ``(result, v, x_bar^+, the plan's record)``,
    ``v`` and ``x_bar^+`` checked for shape (a ValueError names them)."""
    tic = clock()
    res = planner.plan(x_plan.copy(), t_k)
    call_time = clock() - tic
    v = np.asarray(res.v, dtype=float).reshape(-1)
    xbar_plus = np.asarray(res.xbar, dtype=float).reshape(-1)
    if v.shape != (d,) or xbar_plus.shape != (n,):
        raise ValueError(f"planner returned v of shape {v.shape} (expected ({d},)) and xbar of "
                         f"shape {xbar_plus.shape} (expected ({n},)) at t = {t_k}")
    record = dict(t=t_k, index=i0, status=str(res.status), ok=bool(res.ok),
                  solve_time=float(res.solve_time), wall_time=float(res.wall_time),
                  call_time=call_time, note=str(res.note), x_minus=x_minus,
                  xbar_minus=xbar_minus, x_plus=x_plus, xbar_plus=xbar_plus, v=v)
    return res, v, xbar_plus, record


def _check_reset(design: Design, t: float, x_plus: np.ndarray, events: list[Event]) -> None:
    for name, H in (("X_c", design.X_c), ("X_d", design.X_d)):
        outside = _outside(H, design.states, x_plus)
        if outside:
            events.append(Event(t, f"reset_outside_{name}", f"x+ outside {name} {outside}", x_plus))


def _check_plan(design: Design, t: float, res, v: np.ndarray, x_plus: np.ndarray,
                events: list[Event]) -> None:
    _check_status(t, res, x_plus, events)
    _check_v(design, t, v, x_plus, events)


def _check_status(t: float, res, x_plus: np.ndarray, events: list[Event]) -> None:
    if str(res.status).startswith("fallback"):
        events.append(Event(t, "planner_fallback", f"{res.status}: {res.note}", x_plus))
    elif not res.ok:
        events.append(Event(t, "planner_failure", f"{res.status}: {res.note}", x_plus))


def _check_v(design: Design, t: float, v: np.ndarray, x_plus: np.ndarray,
             events: list[Event]) -> None:
    outside = _outside(design.V, design.inputs, v) if np.isfinite(v).all() else None
    if outside:
        events.append(Event(t, "v_outside_V", f"v = {v.tolist()} outside V {outside}", x_plus))


def _clearly_inside(H, points: np.ndarray) -> np.ndarray:
    """Per row of ``points`` (L, n): True where :func:`_outside` is certainly None.

    The margins of all points in one product, with a band of ``1e-12`` times their size
    (far above the difference rounding can make between this product and the one
    :func:`_outside` computes per point), so that only points near or beyond a facet, or
    not finite, need :func:`_outside` itself: its answers, hence the events, are unchanged.
    """
    P = np.asarray(points, dtype=float)
    if H.is_universe:
        return np.ones(P.shape[0], dtype=bool)
    _, At, b, norms, nA, limit = _rows(H)
    size = nA * np.abs(P).max(axis=1, initial=0.0)
    ok = size < limit                    # finite, no overflow (as in _outside)
    with np.errstate(all="ignore"):
        margins = (b - P @ At) / norms
        band = 1e-12 * (1.0 + float(np.abs(b).max()) + size) / float(norms.min())
        return ok & (margins.min(axis=1, initial=math.inf) >= -1e-9 + band)


def _assemble(design, xs, xbs, us, gs, codes, qtimes, table, plans, events, x_end, xbar_end,
              t_end, integrator, period, stop_reason, wall, *, engine: str = "python",
              engine_note: str = "") -> Trajectory:
    n, d = design.n, design.d
    M = len(xs)
    # asarray: the Trajectory freezes a copy of every array (one copy, not two)
    X = np.asarray(xs, dtype=float).reshape(M, n)
    XB = np.asarray(xbs, dtype=float).reshape(M, n)
    U = np.asarray(us, dtype=float).reshape(M, d)
    idx = np.array([p["index"] for p in plans], dtype=int)
    vplan = np.array([p["v"] for p in plans], dtype=float).reshape(len(plans), d)
    counts = np.diff(np.append(idx, M)).clip(min=0)
    V = np.repeat(vplan, counts, axis=0)[:M]
    code_arr = np.asarray(codes, dtype=int)
    h_e, h_x = h_e_function(design), h_x_function(design)
    xm = np.array([p["x_minus"] for p in plans]).reshape(-1, n)
    xbm = np.array([p["xbar_minus"] for p in plans]).reshape(-1, n)
    hem = h_e(xm - xbm)          # nan at k = 0 (no left limit) and at any non-finite state
    xbar_end = np.array(xbar_end, dtype=float)
    x_end = np.array(x_end, dtype=float)

    def col(key, dtype):
        return np.array([p[key] for p in plans], dtype=dtype)

    return Trajectory(
        states=tuple(design.states), inputs=tuple(design.inputs),
        t=np.arange(M) * design.low_level_period, x=X, xbar=XB, u=U, v=V, w=U + V,
        h_e=h_e(X - XB) if M else np.zeros(0), h_x=(h_x(X) if M else np.zeros(0)) if h_x else None,
        gamma=np.asarray(gs, dtype=float), qp_ok=np.array([ok for _, ok in table] or [True])[code_arr],
        qp_status=np.array([s for s, _ in table] or [""], dtype=str)[code_arr],
        qp_solve_time=np.asarray(qtimes[:M], dtype=float),
        plan_t=col("t", float), plan_index=idx, plan_status=col("status", str), plan_ok=col("ok", bool),
        plan_solve_time=col("solve_time", float), plan_wall_time=col("wall_time", float),
        plan_call_time=col("call_time", float), plan_note=col("note", str),
        x_minus=xm, xbar_minus=xbm, x_plus=np.array([p["x_plus"] for p in plans]).reshape(-1, n),
        xbar_plus=np.array([p["xbar_plus"] for p in plans]).reshape(-1, n), v_plan=vplan,
        h_e_minus=hem, t_end=float(t_end), x_end=x_end, xbar_end=xbar_end,
        h_e_end=float(h_e((x_end - xbar_end)[None, :])[0]) if np.all(np.isfinite(x_end)) else math.nan,
        events=tuple(events), integrator=integrator, low_level_period=design.low_level_period,
        planner_period=period, stopped=bool(stop_reason), stop_reason=stop_reason, wall_time=wall,
        engine=engine, engine_note=engine_note)
