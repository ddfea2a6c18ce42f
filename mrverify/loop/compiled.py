"""The low-level flow compiled with numba: one planner period of B trials per call.

Between planner times the closed loop is, per 1 ms sample, the one-input
CLF-CBF QP in closed form, a log entry and the RK4 (or Euler) steps of the
plant. In CPython that is most of a trial's time (Example 1: about 85x real
time unloaded; compiled, over 300x on a loaded machine, see
``benchmarks/bench_falsify.py``). Here the same arithmetic is generated as
source from the design's sympy expressions (:mod:`mrverify.loop._kernel_source`: the controller's own
:class:`~mrverify.control.low_level.lie.QpRows` from its
:class:`~mrverify.control.low_level.protocol.KernelForm`, the scalar simulator's integrator
text, the closed form statement for statement), written to a cache directory
under its SHA-256 and imported, so that numba's ``cache=True`` compiles it once
per design and machine, not once per process or worker.

Scope (:func:`available` says why when it does not apply):

* the low level offers a ``kernel_form()`` (the
  :class:`~mrverify.control.low_level.protocol.LowLevel` protocol) that gives a
  one-input closed-form QP -- :class:`~mrverify.control.low_level.cbf_qp.CbfQp` with
  ``solver == "closed_form"`` (d = 1) -- or is None (u = 0, the baselines); the OSQP
  path (d > 1) and low levels without a kernel form are not compiled;
* integrators ``"rk4"`` (any sub-steps) and ``"euler10"``;
* numba must be importable (a dependency of mrverify).

Agreement with the Python path (``tests/loop/test_compiled.py``): the step and
the rows are the same text as the scalar simulator's, the closed form the same
operations, numba calls the same C library for ``sin``, ``cos``, ... and powers
go through the C library's ``pow`` as in CPython
(:func:`~mrverify.loop._kernel_source.libm_pow`). On glibc the runs are the
same bit for bit (every example design, every signal); the tests assert 1e-9
(not bit equality), so that a C library without the ``powf64`` alias, where
LLVM may turn ``y**3`` into multiplications, still passes. Where Python
*raises* (``ZeroDivisionError``, a math domain or overflow error) numba yields
inf or NaN (``error_model="numpy"``); both paths then see a non-finite value
and give the same status code or stop, except for a value that turns finite
again (``1 / (1 / 0)``), where Python stops and the kernel does not. The
state after a non-finite step is recomputed with the Python step, so
``x_end`` is the scalar loop's exactly.

Cache: ``$MRVERIFY_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/mrverify`` or
``~/.cache/mrverify``; kernels in its ``kernels/`` folder (``k_<sha256>.py``
and numba's ``__pycache__``). A file is written once, atomically, and never
rewritten, so numba's index (keyed on the file's time stamp) stays valid.
"""

from __future__ import annotations

import hashlib
import importlib.util
import logging
import math
import os
import sys
import time
import weakref
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

import numpy as np
import sympy

from mrverify.control.low_level.protocol import STATUS_TABLE, KernelForm
from mrverify.design.schema import Design
from mrverify.io import atomic_write_text
from mrverify.loop._kernel_source import kernel_source
from mrverify.loop.integrate import INTEGRATORS, make_step

__all__ = ["FlowLog", "Kernel", "available", "batch_flow", "cache_dir", "kernel"]

logger = logging.getLogger(__name__)


def cache_dir() -> Path:
    """The kernel cache folder (see the module docstring); not created here.

    Examples
    --------
    >>> cache_dir().name
    'kernels'
    """
    root = os.environ.get("MRVERIFY_CACHE_DIR")
    if not root:
        xdg = os.environ.get("XDG_CACHE_HOME")
        root = str(Path(xdg) / "mrverify") if xdg else str(Path.home() / ".cache" / "mrverify")
    return Path(root) / "kernels"


def _numba_reason() -> str:
    try:
        import numba  # noqa: F401
    except ImportError as exc:
        return f"numba is not installed (a dependency of mrverify: reinstall mrverify): {exc}"
    return ""


def available(design: Design, low_level, integrator: str = "rk4") -> tuple[bool, str]:
    """Whether the compiled flow applies to ``design`` with ``low_level``, and why not.

    Returns
    -------
    (bool, str)
        ``(True, "")`` or ``(False, reason)``; compilation itself may still fail
        (:func:`kernel` raises then).

    Examples
    --------
    >>> from mrverify.design import load_embedded
    >>> available(load_embedded(), object())
    (False, 'low level object is not a closed-form CbfQp (the kernel compiles only that and None)')
    """
    _, reason = _form(low_level)
    if reason:
        return False, reason
    if integrator not in INTEGRATORS:
        return False, f"integrator {integrator!r} is not one of {', '.join(INTEGRATORS)}"
    reason = _numba_reason()
    return (not reason), reason


@dataclass(frozen=True)
class FlowLog:
    """What :meth:`Kernel.batch_flow` logs for B trials over ``steps`` samples.

    Attributes
    ----------
    x : ndarray, shape (B, steps, n)
        The state at each sample, before its step.
    u : ndarray, shape (B, steps, d)
        The low-level input (0 without a low level).
    gamma : ndarray, shape (B, steps)
        The CLF slack (NaN without a low level or on a non-finite QP).
    code : ndarray of int, shape (B, steps)
        Index into :attr:`Kernel.table` (with a low level: the positions in
        :class:`~mrverify.errors.LowLevelStatus`).
    stop : ndarray of int, shape (B,)
        Samples logged per trial: ``steps``, or ``j + 1`` when the step from
        sample j gave a non-finite state (entries beyond are NaN / 0).
    x_end : ndarray, shape (B, n)
        The state after the last step taken (non-finite for a stopped trial,
        as the scalar loop computes it).
    wall : float
        Seconds in the compiled call.
    """

    x: np.ndarray
    u: np.ndarray
    gamma: np.ndarray
    code: np.ndarray
    stop: np.ndarray
    x_end: np.ndarray
    wall: float


class Kernel:
    """The compiled flow of one design, low level and integrator (build with :func:`kernel`)."""

    def __init__(self, module: ModuleType, design: Design, low_level: object | None,
                 integrator: str, substeps: int, path: Path) -> None:
        self.module, self.path = module, path
        self.n, self.d = design.n, design.d
        #: (status, ok) per code, as :func:`mrverify.loop.hybrid` tables them.
        self.table = ([("none", True)] if low_level is None
                      else list(STATUS_TABLE))
        self._step = make_step(design, integrator=integrator, substeps=substeps)
        self._qp = low_level is not None

    def batch_flow(self, X0: np.ndarray, XBAR: np.ndarray, V: np.ndarray,
                   D: np.ndarray | None = None, *, steps: int | None = None) -> FlowLog:
        """Samples ``0 .. steps - 1`` of one planner period for B trials.

        Parameters
        ----------
        X0 : array_like, shape (B, n)
            The state at the period's first sample (after the reset).
        XBAR : array_like, shape (B, m + 1, n)
            The planner's state at every sample of the period (``PlanningFlow.sequence``).
        V : array_like, shape (B, d)
            The planner's input, held over the period (it enters the QP and the plant).
        D : array_like, shape (B, d), optional
            A constant input disturbance per trial: the plant gets ``u + (v + d)``;
            the QP sees only v. None is no disturbance (``u + v``).
        steps : int, optional
            Samples to run, 1 to m (default m; fewer for a run's last period).

        Returns
        -------
        FlowLog
        """
        n, d = self.n, self.d
        X0 = np.ascontiguousarray(X0, dtype=float).reshape(-1, n)
        B = X0.shape[0]
        XBAR = np.ascontiguousarray(XBAR, dtype=float).reshape(B, -1, n)
        V = np.ascontiguousarray(V, dtype=float).reshape(B, d)
        VD = V if D is None else V + np.asarray(D, dtype=float).reshape(B, d)
        m = XBAR.shape[1] - 1
        steps = m if steps is None else int(steps)
        if not 1 <= steps <= m:
            raise ValueError(f"steps must be 1 to {m} (the samples XBAR covers), got {steps}")
        X = np.full((B, steps, n), math.nan)
        U = np.full((B, steps, d), math.nan)
        G = np.full((B, steps), math.nan)
        C = np.zeros((B, steps), dtype=np.int64)
        stop = np.zeros(B, dtype=np.int64)
        XE = np.empty((B, n))
        tic = time.perf_counter()
        self.module.flow(X0, XBAR, V, VD, steps, X, U, G, C, stop, XE)
        wall = time.perf_counter() - tic
        for b in np.flatnonzero(stop < steps):     # redo the last step as the scalar loop does
            j = int(stop[b]) - 1
            w = tuple((U[b, j] + VD[b]).tolist())
            try:
                XE[b] = self._step(tuple(X[b, j].tolist()), w)
            except (ArithmeticError, ValueError):
                XE[b] = math.nan
        return FlowLog(x=X, u=U, gamma=G, code=C, stop=stop, x_end=XE, wall=wall)


_KERNELS: dict[str, Kernel] = {}
_NO_LOW_LEVEL: dict[tuple, Kernel | str] = {}
_BY_LOW_LEVEL: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _design_key(design: Design, integrator: str, substeps: int) -> tuple:
    """What the kernel's text depends on besides the low level (as make_step's cache key)."""
    return (sympy.ImmutableMatrix(design.f), sympy.ImmutableMatrix(design.g), tuple(design.states),
            tuple(design.inputs), float(design.low_level_period), design.A.tobytes(),
            design.B.tobytes(), integrator, substeps)


def _form(low_level) -> tuple[KernelForm | None, str]:
    """The low level's kernel form and ``""``, ``(None, "")`` without a low level, or
    ``(None, reason)`` when it offers none the kernel generates."""
    if low_level is None:
        return None, ""
    offer = getattr(low_level, "kernel_form", None)
    if offer is None:
        return None, (f"low level {type(low_level).__name__} is not a closed-form CbfQp "
                      "(the kernel compiles only that and None)")
    form, reason = offer()
    if form is None or reason:
        return None, reason or f"low level {type(low_level).__name__} gave no kernel form"
    if not isinstance(form, KernelForm):
        return None, (f"low level {type(low_level).__name__}: kernel_form() gave a "
                      f"{type(form).__name__}, not a KernelForm")
    return form, ""


def _source_for(design: Design, low_level, integrator: str, substeps: int) -> str:
    form, _ = _form(low_level)
    if form is None:
        return kernel_source(design, None, c1=0.0, ulo=-math.inf, uhi=math.inf,
                             integrator=integrator, substeps=substeps)
    return kernel_source(design, form.rows, c1=form.c1, ulo=form.ulo, uhi=form.uhi,
                         integrator=integrator, substeps=substeps, evaluator=form.evaluator)


def _path(source: str) -> Path:
    return cache_dir() / f"k_{hashlib.sha256(source.encode()).hexdigest()}.py"


def _on_disk(source: str) -> bool:
    """Whether the cache holds this kernel's file and numba's index of its compiled flow."""
    path = _path(source)
    try:
        return path.read_text(encoding="utf-8") == source and any(
            (path.parent / "__pycache__").glob(f"{path.stem}.flow-*.nbi"))
    except OSError:
        return False


def _import(source: str) -> tuple[ModuleType, Path]:
    path = _path(source)
    if not path.is_file() or path.read_text(encoding="utf-8") != source:
        atomic_write_text(path, source)
    name = f"mrverify_kernel_{path.stem[2:26]}"
    module = sys.modules.get(name)
    if module is None:
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        sys.modules[name] = module
    return module, path


def kernel(design: Design, low_level, integrator: str = "rk4",
           substeps: int = 2, *, build: bool = True) -> Kernel | None:
    """The compiled flow for ``design`` and ``low_level`` (generated, cached, compiled once).

    With ``build=False`` only a kernel already loaded in this process or compiled
    in the cache folder is returned (loading it takes about 0.3 s, numba's import
    included); None when there is none. Compiling takes about 2 s.

    Raises
    ------
    ValueError
        When :func:`available` is False (the message gives its reason).
    OSError
        When the cache folder cannot be written.
    """
    ok, reason = available(design, low_level, integrator)
    if not ok:
        raise ValueError(f"compiled flow not available: {reason}")
    substeps = substeps if integrator == "rk4" else 10
    memo = _BY_LOW_LEVEL.setdefault(low_level, {}) if low_level is not None else _NO_LOW_LEVEL
    dkey = _design_key(design, integrator, substeps)
    hit = memo.get(dkey)
    if isinstance(hit, Kernel):
        return hit
    source = hit if isinstance(hit, str) else _source_for(design, low_level, integrator, substeps)
    k = _KERNELS.get(source)
    if k is None:
        if not build and not _on_disk(source):
            memo[dkey] = source                 # remember the text, not a kernel
            return None
        tic = time.perf_counter()
        module, path = _import(source)
        k = Kernel(module, design, low_level, integrator, substeps, path)
        warm = np.zeros((1, design.n))          # compile now (or load numba's cache)
        k.batch_flow(warm, np.zeros((1, 2, design.n)), np.zeros((1, design.d)), steps=1)
        logger.debug("compiled flow %s ready in %.3f s", path.name, time.perf_counter() - tic)
        if len(_KERNELS) >= 32:
            _KERNELS.pop(next(iter(_KERNELS)))
        _KERNELS[source] = k
    if len(memo) >= 32:
        memo.pop(next(iter(memo)))
    memo[dkey] = k
    return k


def batch_flow(design: Design, low_level, X0: np.ndarray, XBAR: np.ndarray,
               V: np.ndarray, D: np.ndarray | None = None, *, steps: int | None = None,
               integrator: str = "rk4", substeps: int = 2) -> FlowLog:
    """One planner period of B trials, compiled: ``kernel(...).batch_flow(X0, XBAR, V, D)``.

    See :meth:`Kernel.batch_flow` for the arrays. The kernel is looked up per
    call (a few hundred microseconds once built); per planner period, keep the
    :class:`Kernel` of :func:`kernel` instead.

    Examples
    --------
    >>> from mrverify.design import load_embedded
    >>> from mrverify.control.low_level.cbf_qp import CbfQp
    >>> from mrverify.loop.integrate import PlanningFlow
    >>> design = load_embedded()
    >>> low = CbfQp.from_design(design)
    >>> seq = PlanningFlow(design.A, design.B, 0.001, 500).sequence(np.zeros(4), np.zeros(1))
    >>> log = batch_flow(design, low, np.zeros((2, 4)), np.stack([seq, seq]), np.zeros((2, 1)))
    >>> log.x.shape, log.stop.tolist(), int(log.code.max())
    ((2, 500, 4), [500, 500], 0)
    """
    k = kernel(design, low_level, integrator, substeps)
    return k.batch_flow(X0, XBAR, V, D, steps=steps)
