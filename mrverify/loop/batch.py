"""Many closed-loop trials at once: the low level vectorised across trials.

:func:`simulate_batch` runs B trials of the hybrid loop of
:mod:`mrverify.loop.hybrid` in lockstep. Per planner period each trial's
planner is called in turn (each trial has its own planner object, built once
and :meth:`reset` between trials, so only its data change: the reset state
enters Clarabel's ``b``). Between planner times every 1 ms sample is one pass
over arrays of shape (B,):

* the low level is its own form over arrays when it offers one (``batch_solver()``
  of the :class:`~mrverify.control.low_level.protocol.LowLevel` protocol: for the
  one-input CLF-CBF QP, :mod:`mrverify.control.low_level.cbf_vector`, the scalar
  controller's generated rows re-bound to numpy and the closed form over arrays,
  with the scalar ``solve_flat`` where that is not feasible), else it is called
  trial by trial;
* the integrator is the code object of :func:`~mrverify.loop.integrate.make_step`,
  re-bound to numpy (:func:`~mrverify.control.low_level.lie.vectorise_scalar_code`;
  RK4 or Euler, the same sub-steps).

IEEE arithmetic is the same elementwise in numpy and in Python floats; only
``sin``/``cos`` may differ in the last bit between numpy and the C library,
so the batched and the single-trial runs agree to about 1e-12 (asserted to
1e-9 on every logged signal in ``tests/loop/test_batch.py``). With fewer than
``vector_min`` live trials the single-trial flow loop is used per trial.

Two perturbations are available for falsification (neither exists in the
single-trial simulator; with both absent the runs are the same):

* ``initial_error[b]``: the planner starts from ``x0[b]`` (``x_bar(0) =
  x0``) while the true state is ``x0 + e0``;
* ``reset_error[b, k]`` (NaN rows = none): at the reset k >= 1 the left limit
  is replaced by ``x_bar^-(t_k) + e`` before ``Δ`` is applied, a point of
  ``Δ({x_bar^-} ⊕ S_e)`` when ``e`` is in S_e.

and the model uncertainty of :mod:`mrverify.design.uncertainty` (each makes
every trial take the vectorised path): a constant ``input_disturbance``, the
plant's ``parameters`` (the controllers keep the nominal model),
``sensor_noise`` and ``jitter`` drawn from each trial's own generator
(``seeds[b]``; per planner period, first the noise of its m samples, then the
jitter of its m - 1 inner samples, whatever the batch). With jitter the plant
is integrated by :func:`~mrverify.loop.integrate.make_step`'s ``general``
step over each actual interval, ``x_bar`` is evaluated at the actual sample
times (:meth:`~mrverify.loop.integrate.PlanningFlow.shifted`) and the
trajectory's ``t`` holds them.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections.abc import Callable, Sequence

import numpy as np

from mrverify.control.low_level.lie import vectorise_scalar_code
from mrverify.control.low_level.protocol import LowLevel
from mrverify.control.planner.protocol import Planner
from mrverify.design.schema import Design
from mrverify.loop import hybrid
from mrverify.loop._kernel_engine import UNCERTAIN, choose_kernel
from mrverify.loop.integrate import PlanningFlow, make_step
from mrverify.loop.trajectory import Event, Trajectory
from mrverify.loop.uncertain import BatchUncertainty

__all__ = ["simulate_batch"]

logger = logging.getLogger(__name__)


def _batch_solver(low_level) -> Callable | None:
    """The low level's own form over arrays (``batch_solver()``), or None when it has none.

    Its codes are those of ``solve_flat`` (positions in LowLevelStatus), so a low level
    that offers the one offers the other (a TypeError otherwise).
    """
    form = getattr(low_level, "batch_solver", None)
    if form is None:
        return None
    if getattr(low_level, "solve_flat", None) is None:
        raise TypeError(f"low level {type(low_level).__name__}: batch_solver() needs solve_flat "
                        "(their status codes are the same table)")
    return form()


class _PerLaneQp:
    """Any low level through its scalar ``solve``/``solve_flat``, lane by lane."""

    def __init__(self, solve, d: int) -> None:
        self.solve, self.d = solve, d

    def __call__(self, cols: tuple, lanes: np.ndarray):
        B = lanes.size
        u, gamma, code = np.zeros((B, self.d)), np.zeros(B), np.zeros(B, dtype=int)
        for j in range(B):
            uj, gamma[j], code[j] = self.solve(tuple(float(c[j]) for c in cols))
            u[j] = uj
        return u, gamma, code


class _Logs:
    """Every trial's logs in arrays of shape (B, total, ...), written a period at a time."""

    def __init__(self, B: int, n: int, d: int, total: int) -> None:
        self.X, self.XB = np.zeros((B, total, n)), np.zeros((B, total, n))
        self.U, self.G = np.zeros((B, total, d)), np.zeros((B, total))
        self.C, self.Q = np.zeros((B, total), dtype=int), np.zeros((B, total))


class _Lane:
    """One trial's state and logs (its rows of the batch's :class:`_Logs`)."""

    def __init__(self, logs: _Logs, b: int, total: int) -> None:
        self.logs = logs
        self.X, self.XB, self.U = logs.X[b], logs.XB[b], logs.U[b]
        self.G, self.C, self.Q = logs.G[b], logs.C[b], logs.Q[b]
        self.events: list[Event] = []
        self.plans: list[dict] = []
        self.T = np.zeros(total)                     # actual sample times (with jitter)
        self.rng: np.random.Generator | None = None
        self.noise: np.ndarray | None = None        # (m, n): this period's sensor noise
        self.jit: np.ndarray | None = None          # (m + 1,): this period's sample offsets
        self.x: tuple = ()
        self.seq: np.ndarray | None = None          # (m + 1, n): this period's x_bar samples
        self.v: np.ndarray | None = None            # this period's v
        self.xbar_end: tuple = ()
        self.i1, self.stop = 0, ""


def simulate_batch(design: Design, planners: Sequence[Planner], low_level: LowLevel | None,
                   x0: np.ndarray, *, duration: float | None = None,
                   initial_error: np.ndarray | None = None, reset_error: np.ndarray | None = None,
                   input_disturbance: np.ndarray | None = None, parameters: np.ndarray | None = None,
                   sensor_noise: tuple | None = None, jitter: float = 0.0,
                   seeds: Sequence[int] | None = None, integrator: str = "rk4", substeps: int = 2,
                   vector_min: int = 4, engine: str = "auto") -> list[Trajectory]:
    """Run ``len(x0)`` trials of the hybrid loop at once; one Trajectory per trial.

    Parameters
    ----------
    design : Design
    planners : sequence of Planner
        At least one per trial, all with the same period; trial b uses
        ``planners[b]``, which is ``reset()`` first when it has that method.
    low_level : LowLevel or None
        As for :func:`~mrverify.loop.hybrid.simulate`; one that offers ``batch_solver()``
        (the one-input :class:`~mrverify.control.low_level.cbf_qp.CbfQp` in closed form)
        runs over arrays, any other is called trial by trial.
    x0 : array_like, shape (B, n)
    duration : float, optional
    initial_error : array_like, shape (B, n), optional
        True ``x(0) = x0 + e0`` while the planner starts at ``x0``.
    reset_error : array_like, shape (B, K, n), optional
        At reset k >= 1 with a finite row: ``x^- := x_bar^-(t_k) + e``.
    input_disturbance : array_like, shape (B, d), optional
        A constant matched disturbance per trial: the plant receives ``u + v + d``
        (the logged ``w`` stays ``u + v``); trials then always take the vectorised path.
    parameters : array_like, shape (B, p), optional
        The plant's values of ``design.parameters.names`` per trial (the
        controllers keep the nominal ones).
    sensor_noise : (lower, upper), optional
        Boxes of n entries: the planner and the low level measure ``x + n``, ``n``
        uniform in the box per sample, from ``seeds``.
    jitter : float
        ``J`` in ``[0, dt / 2)``: sample i at ``i dt + j_i``, ``j_i`` uniform in
        ``[-J, J]`` (0 at planner samples), from ``seeds``.
    seeds : sequence of int, optional
        One per trial, required with ``sensor_noise`` or ``jitter > 0``.
    integrator, substeps
        As for :func:`~mrverify.loop.hybrid.simulate`.
    vector_min : int
        Fewest live trials for the vectorised flow (else the scalar loop per trial).
    engine : {"auto", "python", "numba"}
        As for :func:`~mrverify.loop.hybrid.simulate` (``"auto"`` compiles for
        runs of B x samples >= ``hybrid.AUTO_COMPILE_SAMPLES``): the compiled
        flow of :mod:`mrverify.loop.compiled` for every live trial, when it
        applies and no parameter, sensor noise or jitter is given (an input
        disturbance is compiled too); else the Python paths. The two agree to
        1e-9 on every logged signal, not bit for bit.

    Returns
    -------
    list of Trajectory

    Examples
    --------
    >>> from mrverify.design import load_embedded
    >>> from mrverify.control.planner.protocol import PlanResult
    >>> class Hold:
    ...     period = 0.5
    ...     def plan(self, x, t):
    ...         return PlanResult(np.zeros(1), x.copy(), "optimal", True, 0.0, 0.0)
    >>> design = load_embedded()
    >>> runs = simulate_batch(design, [Hold(), Hold()], None, np.zeros((2, 4)), duration=1.0)
    >>> [r.x.shape for r in runs]
    [(1000, 4), (1000, 4)]
    """
    start_wall = time.perf_counter()
    n, d, dt = design.n, design.d, design.low_level_period
    X0 = np.array(x0, dtype=float).reshape(-1, n)
    B = X0.shape[0]
    if len(planners) < B:
        raise ValueError(f"planners: expected at least {B} (one per trial), got {len(planners)}")
    period, m = hybrid._steps_per_period(planners[0], dt)
    if any(abs(float(p.period) - period) > 1e-12 for p in planners[:B]):
        raise ValueError("planners: every planner must have the same period")
    duration = design.duration if duration is None else float(duration)
    total = int(round(duration / dt))
    if not math.isfinite(duration) or total < 1:
        raise ValueError(f"duration must be at least one low-level period ({dt} s), got {duration}")
    if not np.all(np.isfinite(X0)):
        raise ValueError("x0 must be finite")
    E0 = np.zeros((B, n)) if initial_error is None else np.array(initial_error, float).reshape(B, n)
    K_resets = (total + m - 1) // m
    RE = None if reset_error is None else np.array(reset_error, float).reshape(B, -1, n)
    D = None
    if input_disturbance is not None:
        D = np.array(input_disturbance, dtype=float).reshape(B, d)
        if not np.all(np.isfinite(D)):
            raise ValueError("input_disturbance must be finite")
        vector_min = 1
    unc = BatchUncertainty.of(design, B, parameters, sensor_noise, jitter, seeds)
    if unc.active:
        vector_min = 1
    step = make_step(design, integrator=integrator, substeps=substeps)
    vstep = vectorise_scalar_code(step)
    if unc.general:
        unc.gstep = vectorise_scalar_code(make_step(design, integrator=integrator, substeps=substeps,
                                                    general=True))
    flow = PlanningFlow(design.A, design.B, dt, m)
    kern, engine_note = ((None, UNCERTAIN) if unc.active and engine != "numba"
                         else choose_kernel(engine, design, low_level, integrator, substeps,
                                            total * B))
    if kern is not None and unc.active:
        raise ValueError(f"engine 'numba': {UNCERTAIN}")
    solve, table = hybrid._low_level_fn(low_level, n, d)
    vqp: Callable | None = _batch_solver(low_level)
    if vqp is None:
        vqp = _PerLaneQp(solve if low_level is not None
                         else (lambda args: ((0.0,) * d, math.nan, 0)), d)
    T_r, p_r = design.reset_T, design.reset_p
    logs = _Logs(B, n, d, total)
    lanes = [_Lane(logs, b, total) for b in range(B)]
    for b in range(B):
        if hasattr(planners[b], "reset"):
            planners[b].reset()
        lanes[b].x = tuple((X0[b] + E0[b]).tolist())
        if unc.random:
            lanes[b].rng = np.random.Generator(np.random.PCG64(int(seeds[b])))
    clock = time.perf_counter
    for k in range(K_resets):
        i0, i1 = k * m, min(k * m + m, total)
        t_k = i0 * dt
        live = [b for b in range(B) if not lanes[b].stop]
        if not live:
            break
        for b in live:
            unc.draw(lanes[b], m, i1 - i0)
        _plan_period(lanes, live, planners, design, k, t_k, i0, m, flow, T_r, p_r, X0, RE, clock)
        live = [b for b in live if not lanes[b].stop]
        if not live:
            break
        if kern is not None:
            _flow_kernel(lanes, live, i0, i1, dt, kern, None if D is None else D[live])
        elif len(live) >= vector_min:
            _flow_vector(lanes, live, i0, i1, dt, vqp, vstep, table, clock,
                         None if D is None else D[live], unc, flow)
        else:
            for b in live:
                ln = lanes[b]
                log = ([], [], [], [], [])
                seq = [tuple(r) for r in ln.seq.tolist()]
                x, ln.i1, ln.stop = hybrid._flow(ln.x, seq, tuple(ln.v.tolist()),
                                                 i0, i1, dt, solve, step, table, log, ln.events)
                j = ln.i1 - i0
                ln.X[i0:ln.i1], ln.U[i0:ln.i1] = log[0], log[1]
                ln.G[i0:ln.i1], ln.C[i0:ln.i1], ln.Q[i0:ln.i1] = log[2], log[3], log[4]
                ln.XB[i0:ln.i1] = ln.seq[:j]
                ln.xbar_end, ln.x = seq[j], x
    wall = clock() - start_wall
    label = integrator if integrator == "euler10" else f"rk4/{substeps}"
    out = []
    for ln in lanes:
        if ln.stop:
            logger.warning("run stopped: %s", ln.stop)
        M = ln.i1
        traj = hybrid._assemble(design, ln.X[:M], ln.XB[:M], ln.U[:M], ln.G[:M],
                                ln.C[:M], ln.Q[:M], table, ln.plans,
                                ln.events, ln.x, ln.xbar_end, M * dt, label, period, ln.stop,
                                wall / B, engine="python" if kern is None else "numba",
                                engine_note=engine_note)
        out.append(dataclasses.replace(traj, t=ln.T[:M].copy()) if unc.jitter else traj)
    return out


def _plan_period(lanes: list[_Lane], live: list[int], planners, design: Design, k: int,
                 t_k: float, i0: int, m: int, flow: PlanningFlow, T_r, p_r, X0: np.ndarray,
                 RE: np.ndarray | None, clock) -> None:
    """The resets and planner calls of the live trials at ``t_k``, as in the single-trial loop.

    Per trial: the left limit, the reset, the planner call and its events, in the
    single-trial loop's order. Over all trials at once: whether each ``x+`` is in
    X_c and X_d and each ``v`` in V (:func:`~mrverify.loop.hybrid._clearly_inside`; a
    trial near or beyond a facet gets the single-trial check and its events), and the
    ``x_bar`` samples (:meth:`PlanningFlow.sequences`, the same floats per trial
    whatever the batch).
    """
    n, d = design.n, design.d
    x_minus, xbar_minus, x_plus = [], [], []
    attacked = (None if RE is None or k == 0 or k >= RE.shape[1]
                else np.isfinite(RE[:, k]).all(axis=1))
    for b in live:
        ln = lanes[b]
        xbm = np.full(n, np.nan) if ln.seq is None else ln.seq[m].copy()
        if attacked is not None and attacked[b]:
            xm = xbm + RE[b, k]
        else:
            xm = np.array(ln.x)
        x_minus.append(xm)
        xbar_minus.append(xbm)
        x_plus.append(xm if k == 0 else T_r @ xm + p_r)
    XP = np.array(x_plus).reshape(len(live), n)
    suspect = ~(hybrid._clearly_inside(design.X_c, XP) & hybrid._clearly_inside(design.X_d, XP))
    planned: list[tuple[_Lane, np.ndarray, np.ndarray, np.ndarray]] = []
    for r, b in enumerate(live):
        ln, xp = lanes[b], x_plus[r]
        if suspect[r]:
            hybrid._check_reset(design, t_k, xp, ln.events)
        x_plan = np.array(X0[b], dtype=float) if k == 0 else xp
        if ln.noise is not None:             # the planner measures x + n (the sample at t_k)
            x_plan = x_plan + ln.noise[0]
        res, v, xbar_plus, record = hybrid._call_planner(planners[b], x_plan, t_k, i0, x_minus[r],
                                                         xbar_minus[r], xp, n, d, clock)
        ln.plans.append(record)
        hybrid._check_status(t_k, res, xp, ln.events)
        planned.append((ln, xp, xbar_plus, v))
    VS = np.array([v for _, _, _, v in planned]).reshape(len(planned), d)
    XBP = np.array([xb for _, _, xb, _ in planned]).reshape(len(planned), n)
    finite = np.isfinite(VS).all(axis=1) & np.isfinite(XBP).all(axis=1)
    if not finite.all():
        for r in np.flatnonzero(~finite):
            ln, xp = planned[r][:2]
            ln.stop = f"planner returned a non-finite v or xbar at t = {t_k:g}"
            ln.events.append(Event(t_k, "nonfinite_state", ln.stop, xp))
            ln.i1, ln.xbar_end = i0, (ln.x if ln.seq is None else tuple(ln.seq[m].tolist()))
        planned = [p for p, ok in zip(planned, finite.tolist(), strict=True) if ok]
        VS, XBP = VS[finite], XBP[finite]
        if not planned:
            return
    clear = hybrid._clearly_inside(design.V, VS)
    SEQ = flow.sequences(XBP, VS)
    for r, (ln, xp, _, v) in enumerate(planned):
        if not clear[r]:
            hybrid._check_v(design, t_k, v, xp, ln.events)
        ln.seq, ln.v = SEQ[r], v
        ln.x = tuple(xp.tolist())


def _flow_kernel(lanes: list[_Lane], live: list[int], i0: int, i1: int, dt: float, kern,
                 D: np.ndarray | None) -> None:
    """Samples ``i0 .. i1 - 1`` of one planner period for the live trials, compiled."""
    steps, logs = i1 - i0, lanes[live[0]].logs
    S = np.stack([lanes[b].seq for b in live])
    V = np.stack([lanes[b].v for b in live])
    res = kern.batch_flow(np.array([lanes[b].x for b in live], dtype=float), S, V, D, steps=steps)
    bad = np.array([not ok for _, ok in kern.table])
    stops = res.stop.tolist()
    L = np.array(live)
    if min(stops) == steps:                       # every trial ran the whole period
        logs.X[L, i0:i1], logs.XB[L, i0:i1] = res.x[:, :steps], S[:, :steps]
        logs.U[L, i0:i1], logs.G[L, i0:i1] = res.u[:, :steps], res.gamma[:, :steps]
        logs.C[L, i0:i1] = res.code[:, :steps]
        logs.Q[L, i0:i1] = res.wall / max(1, len(live) * steps)
    else:
        for r, b in enumerate(live):
            ln, js = lanes[b], stops[r]
            ln.X[i0:i0 + js], ln.XB[i0:i0 + js], ln.U[i0:i0 + js] = (res.x[r, :js], S[r, :js],
                                                                     res.u[r, :js])
            ln.G[i0:i0 + js], ln.C[i0:i0 + js] = res.gamma[r, :js], res.code[r, :js]
            ln.Q[i0:i0 + js] = res.wall / max(1, len(live) * steps)
    flagged = bad[res.code[:, :steps]] & (np.arange(steps)[None, :] < res.stop[:, None])
    for r, j in zip(*np.nonzero(flagged), strict=True):   # row-major: per trial, in time order
        hybrid._qp_event(lanes[live[r]].events, (i0 + j) * dt, kern.table[res.code[r, j]][0],
                         tuple(res.x[r, j].tolist()), tuple(S[r, j].tolist()),
                         tuple(res.u[r, j].tolist()))
    x_end, xbar_end = res.x_end.tolist(), S[np.arange(len(live)), res.stop].tolist()
    for r, b in enumerate(live):
        ln, js = lanes[b], stops[r]
        ln.i1, ln.xbar_end, ln.x = i0 + js, tuple(xbar_end[r]), tuple(x_end[r])
        if js < steps:
            i = i0 + js - 1
            ln.stop = f"non-finite state after the step from t = {i * dt:g}"
            ln.events.append(Event(i * dt, "nonfinite_state", ln.stop + " (state before it)",
                                   res.x[r, js - 1].copy()))


def _flow_vector(lanes: list[_Lane], live: list[int], i0: int, i1: int, dt: float, vqp, vstep,
                 table, clock, D: np.ndarray | None = None, unc: BatchUncertainty | None = None,
                 flow: PlanningFlow | None = None) -> None:
    """Samples ``i0 .. i1 - 1`` of one planner period for the live trials, over arrays."""
    L = np.array(live)
    nL, n, steps = L.size, len(lanes[live[0]].x), i1 - i0
    S = np.array([lanes[b].seq for b in live], dtype=float)        # (L, m + 1, n)
    V = np.array([lanes[b].v for b in live], dtype=float)
    d = V.shape[1]
    VD = V if D is None else V + D                                  # what the plant receives
    N = JT = None
    qcols: tuple = ()
    times = np.broadcast_to(np.arange(i0, i1 + 1) * dt, (nL, steps + 1))
    if unc is not None and unc.noise is not None:
        N = np.array([lanes[b].noise[:steps] for b in live], dtype=float)      # (L, steps, n)
    if unc is not None and unc.jitter:
        JT = np.array([lanes[b].jit[:steps + 1] for b in live], dtype=float)   # (L, steps + 1)
        S = np.concatenate([flow.shifted(S[:, :steps + 1], V, JT), S[:, steps + 1:]], axis=1)
        times = times + JT
        H = dt + np.diff(JT, axis=1)                                 # the hold intervals
    if unc is not None and unc.P is not None:
        qcols = tuple(unc.P[L].T.copy())
    gstep = None if unc is None else unc.gstep
    PX, PU = np.empty((nL, steps, n)), np.empty((nL, steps, d))
    PG, PC, PQ = np.empty((nL, steps)), np.empty((nL, steps), dtype=int), np.empty(steps)
    bad_code = np.array([not ok for _, ok in table])
    stop_at = np.full(nL, steps)                                    # samples logged per lane
    vcols = tuple(V.T)
    cols_x = tuple(np.array([lanes[b].x for b in live], dtype=float).T.copy())
    alive = np.ones(nL, dtype=bool)
    for j in range(steps):
        tic = clock()
        meas = cols_x if N is None else tuple(cols_x[c] + N[:, j, c] for c in range(n))
        u, gamma, code = vqp(meas + tuple(S[:, j].T) + vcols, L)
        PQ[j] = (clock() - tic) / nL
        for c in range(n):
            PX[:, j, c] = cols_x[c]
        PU[:, j], PG[:, j], PC[:, j] = u, gamma, code
        for r in np.flatnonzero(bad_code[code] & alive):
            hybrid._qp_event(lanes[live[r]].events, float(times[r, j]), table[code[r]][0],
                             tuple(PX[r, j].tolist()), tuple(S[r, j].tolist()),
                             tuple(u[r].tolist()))
        with np.errstate(all="ignore"):
            if gstep is None:
                nxt = vstep(cols_x, tuple((u + VD).T))
            else:
                nxt = gstep(cols_x, tuple((u + VD).T), qcols, dt if JT is None else H[:, j])
            cols_x = tuple(np.broadcast_to(np.asarray(c, dtype=float), (nL,)) for c in nxt)
            finite = np.isfinite(np.sum(np.array(cols_x), axis=0))
        for r in np.flatnonzero(alive & ~finite):
            ln = lanes[live[r]]
            reason = f"non-finite state after the step from t = {(i0 + j) * dt:g}"
            ln.events.append(Event((i0 + j) * dt, "nonfinite_state",
                                   reason + " (state before it)", PX[r, j].copy()))
            ln.stop, stop_at[r] = reason, j + 1
            ln.x = tuple(float(c[r]) for c in cols_x)
            alive[r] = False
        if not alive.any():
            break
    for r, b in enumerate(live):
        ln, js = lanes[b], int(stop_at[r])
        ln.X[i0:i0 + js], ln.XB[i0:i0 + js], ln.U[i0:i0 + js] = PX[r, :js], S[r, :js], PU[r, :js]
        ln.G[i0:i0 + js], ln.C[i0:i0 + js], ln.Q[i0:i0 + js] = PG[r, :js], PC[r, :js], PQ[:js]
        ln.T[i0:i0 + js] = times[r, :js]
        ln.i1, ln.xbar_end = i0 + js, tuple(S[r, js].tolist())
        if alive[r]:
            ln.x = tuple(float(c[r]) for c in cols_x)
