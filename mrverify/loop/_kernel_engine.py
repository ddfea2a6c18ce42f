"""Engine selection for the hybrid loop, and one planner period run by the compiled kernel.

:func:`select_kernel` (:func:`choose_kernel`, with the reason when it is not) decides, for
``engine`` "auto", "python" or "numba", whether the
low-level flow of :func:`mrverify.loop.hybrid.simulate` (and of the batched simulator) runs
in :mod:`mrverify.loop.compiled`; :func:`flow_compiled` is the scalar loop's
``_flow`` done by the kernel, with the same logs and events. :func:`planning_flow`
keeps the planning model's exact flow per (A, B, dt, m).
"""

from __future__ import annotations

import logging
from collections.abc import Callable

import numpy as np

from mrverify.design.schema import Design
from mrverify.errors import UsageError, excerpt
from mrverify.loop import compiled
from mrverify.loop.integrate import PlanningFlow
from mrverify.loop.trajectory import Event

__all__ = ["ASKED_PYTHON", "AUTO_COMPILE_SAMPLES", "UNCERTAIN", "choose_kernel", "flow_compiled", "joined",
           "planning_flow", "select_kernel"]

logger = logging.getLogger(__name__)


_FLOWS: dict[tuple, PlanningFlow] = {}


def planning_flow(design: Design, dt: float, m: int) -> PlanningFlow:
    """The planning model's exact flow, kept per (A, B, dt, m): its expm is most of a short run."""
    A, B = np.asarray(design.A, dtype=float), np.asarray(design.B, dtype=float)
    key = (A.shape, A.tobytes(), B.shape, B.tobytes(), float(dt), int(m))
    flow = _FLOWS.get(key)
    if flow is None:
        if len(_FLOWS) >= 32:
            _FLOWS.pop(next(iter(_FLOWS)))
        flow = _FLOWS[key] = PlanningFlow(A, B, dt, m)
        for value in vars(flow).values():           # shared between runs: read-only
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
    return flow


#: Fewest samples for which engine="auto" compiles a kernel that is not yet in the cache
#: (about 2 s of compiling against about 10 us per sample of the scalar loop).
AUTO_COMPILE_SAMPLES = 200_000


def select_kernel(engine: str, design: Design, low_level, integrator: str, substeps: int, total: int):
    """The compiled flow for ``engine`` ("auto", "python", "numba"), or None for the scalar loop."""
    return choose_kernel(engine, design, low_level, integrator, substeps, total)[0]


#: The reason :func:`choose_kernel` gives for ``engine="python"``.
ASKED_PYTHON = "asked for"
#: Why the compiled flow does not run a design's declared uncertainty.
UNCERTAIN = "the compiled flow has no parameters, sensor noise or jitter"


def choose_kernel(engine: str, design: Design, low_level, integrator: str, substeps: int,
                  total: int) -> tuple[object | None, str]:
    """``(kernel, "")``, or ``(None, why the scalar loop runs)`` (the reason a summary prints).

    Raises
    ------
    UsageError
        ``engine == "numba"`` where the compiled flow does not apply or does not build.
    """
    if engine not in ("auto", "python", "numba"):
        raise ValueError(f"engine must be 'auto', 'python' or 'numba', got {engine!r}")
    if engine == "python":
        return None, ASKED_PYTHON
    ok, reason = compiled.available(design, low_level, integrator)
    if ok:
        build = engine == "numba" or total >= AUTO_COMPILE_SAMPLES
        try:
            k = compiled.kernel(design, low_level, integrator, substeps, build=build)
        except Exception as exc:  # noqa: BLE001 -- a kernel that fails to build is not a result
            reason = f"the kernel did not build: {type(exc).__name__}: {excerpt(str(exc))}"
        else:
            if k is not None:
                return k, ""
            reason = (f"the kernel is not compiled yet and {total} samples are fewer than the "
                      f"{AUTO_COMPILE_SAMPLES} that pay for compiling it (engine='numba' does)")
    if engine == "numba":
        raise UsageError(f"engine 'numba': {reason}")
    logger.debug("low-level flow in Python: %s", reason)
    return None, reason


def flow_compiled(kern, x_plus: np.ndarray, seq: np.ndarray, v: np.ndarray, i0: int, i1: int,
                  dt: float, log: tuple[list, ...], events: list[Event], qp_event: Callable):
    """``hybrid._flow`` by the compiled kernel: the same logs (as array blocks) and events.

    ``qp_event(events, t, status, x, x_bar, u)`` records a non-optimal QP (hybrid's own).
    """
    xs, us, gs, codes, qtimes = log
    res = kern.batch_flow(x_plus[None], seq[None], v[None], steps=i1 - i0)
    js = int(res.stop[0])
    X, U, C = res.x[0, :js], res.u[0, :js], res.code[0, :js]
    xs.append(X)
    us.append(U)
    gs.append(res.gamma[0, :js])
    codes.append(C)
    qtimes.append(np.full(js, res.wall / js))
    table = kern.table
    for j in np.flatnonzero(~np.array([ok for _, ok in table])[C]):
        qp_event(events, (i0 + j) * dt, table[C[j]][0], tuple(X[j].tolist()),
                  tuple(seq[j].tolist()), tuple(U[j].tolist()))
    x = tuple(res.x_end[0].tolist())
    if js < i1 - i0:
        i = i0 + js - 1
        reason = f"non-finite state after the step from t = {i * dt:g}"
        events.append(Event(i * dt, "nonfinite_state", reason + " (state before it)", X[-1].copy()))
        return x, i + 1, reason
    return x, i1, ""


def joined(blocks: list[np.ndarray], width: int) -> np.ndarray:
    """The per-period blocks as one array (``(0, width)`` or ``(0,)`` when there are none)."""
    if blocks:
        return np.concatenate(blocks)
    return np.zeros((0, width) if width else 0)
