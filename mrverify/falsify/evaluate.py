"""Running trials: one evaluator per process, planners built once and reused.

:class:`Evaluator` holds, for one (design file, controller, duration), the
planners of ``lanes`` trials (each :meth:`reset` per trial; only their data
change), the low level and the :class:`~mrverify.falsify.attack.AttackSpace`.
:func:`evaluate` is what a worker process runs: it keeps its evaluator in a
module-level cache, so a pool builds it once per worker.

Every trial is simulated with :func:`~mrverify.loop.batch.simulate_batch` on
the vectorised path (``vector_min=1``) in a batch whose composition depends
only on the trial indices, so a trial's numbers are the same whatever the
number of workers, on the low-level engine :attr:`Setup.engine` names
(``"python"`` unless asked; campaigns decide with :func:`campaign_engine`,
``"numba"`` wherever the compiled flow applies), so that its replay takes the
same path. The
model uncertainty a trial carries (:class:`~mrverify.falsify.attack.TrialInput`:
disturbance, parameters, the seed of its noise and jitter) is passed on as is.
"""

from __future__ import annotations

import contextlib
import hashlib
import logging
import threading
from dataclasses import dataclass

import numpy as np

from mrverify.certify.assumption2.sampled import controller_margin
from mrverify.control.registry import (
    build_controller,
    build_low_level,
    low_level_traits,
    strategy,
    strategy_names,
)
from mrverify.design import load_design
from mrverify.falsify.attack import AttackSpace, TrialInput
from mrverify.falsify.robustness import PROPERTIES, Robustness, robustness
from mrverify.loop.batch import simulate_batch
from mrverify.loop.trajectory import Trajectory

__all__ = ["ENGINES", "Evaluator", "Setup", "TrialResult", "blas_on_one_thread", "campaign_engine",
           "campaign_strategies", "default_attacked", "evaluate", "limit_blas_for_process", "trajectory_digest"]

logger = logging.getLogger(__name__)


#: what a campaign may ask for (``"auto"`` is resolved by :func:`campaign_engine`)
ENGINES = ("auto", "python", "numba")


def campaign_engine(design, controller: str, requested: str = "auto") -> str:
    """The low-level engine a campaign on ``design`` runs, ``"python"`` or ``"numba"``.

    ``"auto"`` is ``"numba"`` when the compiled flow applies
    (:func:`mrverify.loop.compiled.available`: numba importable, the strategy's low level one
    that offers a kernel form -- the closed-form CBF QP -- or none) and the design declares no parameters, sensor noise or jitter (which
    the kernel does not model), else ``"python"``: the choice depends on the installation
    and the design only, never on the kernel cache. For ``"numba"`` the kernel is compiled
    (or loaded from the cache) here, once, so that workers started afterwards load it.

    Raises
    ------
    UsageError
        ``requested`` is not one of :data:`ENGINES`, or is ``"numba"`` where the compiled
        flow does not apply or does not build.
    """
    from mrverify.design.uncertainty import uncertainty_of
    from mrverify.errors import UsageError, excerpt
    from mrverify.loop import compiled

    if requested not in ENGINES:
        raise UsageError(f"engine: expected one of {', '.join(ENGINES)}, got {excerpt(requested)}")
    if requested == "python":
        return "python"
    unc = uncertainty_of(design)
    # the low level build_controller gives (the registry's, built the same way)
    low = build_low_level(design, controller,
                          sampled_data_margin=controller_margin(design, controller))
    ok, reason = compiled.available(design, low)
    if ok and (unc.parameters or unc.random):
        ok, reason = False, "the design declares parameters, sensor noise or jitter"
    if ok:
        try:
            compiled.kernel(design, low)
        except Exception as exc:  # noqa: BLE001 -- a kernel that does not build is not a result
            ok, reason = False, f"the kernel did not build: {type(exc).__name__}: {excerpt(str(exc))}"
    if ok:
        return "numba"
    if requested == "numba":
        raise UsageError(f"engine numba: {reason}")
    logger.info("campaign low-level flow in Python: %s", reason)
    return "python"


#: Planner kinds a campaign does not run (the nonlinear MPC: seconds per plan).
UNATTACKED_PLANNERS = ("nonlinear-mpc",)


def campaign_strategies() -> tuple[str, ...]:
    """The registered strategies a campaign attacks and a counterexample file may name.

    Examples
    --------
    >>> campaign_strategies()
    ('proposed', 'linear-mpc')
    """
    return tuple(n for n in strategy_names() if strategy(n).planner not in UNATTACKED_PLANNERS)


def default_attacked(controller: str) -> tuple[str, ...]:
    """The Properties the strategy's low level declares it keeps
    (:func:`mrverify.control.registry.low_level_traits`): 1-4 for the CLF-CBF QP of the
    proposed strategy; 1 and 3 (safety) without a low level, where the error e = x - x_bar
    has no controller keeping it in S_e.

    Raises
    ------
    BadInput
        On an unknown strategy, or a declared property that is not one of :data:`PROPERTIES`.
    """
    props = low_level_traits(controller).properties
    unknown = [p for p in props if p not in PROPERTIES]
    if unknown:
        from mrverify.errors import BadInput

        raise BadInput(f"controller {controller!r}: its low level declares properties {unknown}; "
                       f"expected some of {', '.join(PROPERTIES)}")
    return props


@dataclass(frozen=True)
class Setup:
    """Everything a worker needs to rebuild the evaluator (picklable)."""

    design_path: str
    controller: str
    duration: float
    lanes: int
    tol: float
    attacked: tuple[str, ...]
    #: attack e0 and a reset as well (default: where the low level has an error state)
    errors: bool | None = None
    #: ``(lower, upper)``: a box initial states are further restricted to
    box: tuple[tuple[float, ...], tuple[float, ...]] | None = None
    #: the low-level flow: ``"python"`` (default) or ``"numba"`` (:mod:`mrverify.loop.compiled`;
    #: agrees to 1e-9, not bit for bit, so a counterexample records it and its replay uses it;
    #: never ``"auto"``, whose choice depends on the kernel cache)
    engine: str = "python"
    #: a certificate file: the trials run its certified runtime (:mod:`mrverify.runtime`), each
    #: plan checked by the plan monitor; None runs the strategy ``controller`` as built today
    certificate: str | None = None

    @property
    def attacks_errors(self) -> bool:
        if self.errors is None:
            return low_level_traits(self.controller).error_state
        return bool(self.errors)


@dataclass(frozen=True)
class TrialResult:
    """One simulated trial."""

    index: int
    source: str
    theta: tuple[float, ...]
    inputs: TrialInput
    robustness: Robustness
    digest: str
    stopped: bool
    #: plans the certified runtime's monitor refused in this trial (0 without a certificate)
    refused: int = 0

    @property
    def objective(self) -> float:
        return self.robustness.objective


def trajectory_digest(traj: Trajectory) -> str:
    """SHA-256 of the logged states, planner states and inputs (bit for bit)."""
    h = hashlib.sha256()
    for arr in (traj.x, traj.xbar, traj.u, traj.v, traj.x_plus):
        h.update(np.ascontiguousarray(arr, dtype=np.float64).tobytes())
    return h.hexdigest()


class Evaluator:
    """Planners, low level and attack space of one :class:`Setup`, built once."""

    def __init__(self, setup: Setup) -> None:
        if setup.engine not in ("python", "numba"):
            raise ValueError(f"engine must be 'python' or 'numba' (a replay must take the same path), "
                             f"got {setup.engine!r}")
        self.setup = setup
        self.design = design = load_design(setup.design_path)
        if setup.certificate is not None:
            from mrverify.runtime import load_certified

            rt = load_certified(setup.certificate, setup.design_path)
            planner, self.low_level, self.label = rt.planner, rt.low_level, rt.label
            self.planners = [planner] + [rt.clone_planner() for _ in range(max(1, setup.lanes) - 1)]
        else:
            planner, self.low_level, self.label = build_controller(
                design, setup.controller, sampled_data_margin=controller_margin(design, setup.controller))
            self.planners = [planner] + [_clone(planner, design, setup.controller)
                                         for _ in range(max(1, setup.lanes) - 1)]
        self._space: AttackSpace | None = None

    @property
    def space(self) -> AttackSpace:
        """The attack space (built on first use: a replay needs none)."""
        if self._space is None:
            design, probe = self.design, self.planners[0]
            m = int(round(design.planner_period / design.low_level_period))
            total = int(round(self.setup.duration / design.low_level_period))
            self._space = AttackSpace(design, lambda x: probe.solve(x).ok,
                                      resets=(total + m - 1) // m,
                                      errors=self.setup.attacks_errors, box=self.setup.box,
                                      **_daqp_tests(probe))
        return self._space

    def simulate(self, inputs: list[TrialInput], *, vector_min: int = 1) -> list[Trajectory]:
        """The trajectories of ``inputs`` (at most ``lanes`` of them), one batch.

        ``vector_min=1`` (campaigns, replays): always the vectorised path, so a
        trial's numbers do not depend on the batch it ran in.
        """
        if len(inputs) > len(self.planners):
            raise ValueError(f"at most {len(self.planners)} trials per batch, got {len(inputs)}")
        n = self.design.n
        x0 = np.array([t.x0 for t in inputs], dtype=float).reshape(-1, n)
        e0 = np.array([t.e0 for t in inputs], dtype=float).reshape(-1, n)
        K = max([t.reset_k + 1 for t in inputs if t.reset_k is not None], default=0)
        reset = None
        if K:
            reset = np.full((len(inputs), K, n), np.nan)
            for b, t in enumerate(inputs):
                if t.reset_k is not None:
                    reset[b, t.reset_k] = t.reset_e
        dist = None
        if any(t.disturbance is not None for t in inputs):
            dist = np.array([t.disturbance or (0.0,) * self.design.d for t in inputs], dtype=float)
        return simulate_batch(self.design, self.planners, self.low_level, x0, initial_error=e0,
                              reset_error=reset, input_disturbance=dist,
                              duration=self.setup.duration, vector_min=vector_min,
                              engine=self.setup.engine, **_model_uncertainty(self.design, inputs))

    def run(self, jobs: list[tuple[int, str, tuple[float, ...]]]) -> list[TrialResult]:
        """Decode and simulate ``(index, source, theta)`` jobs, in batches of ``lanes``.

        The planners' and the loop's per-run warnings (fallbacks, QP events) are
        held back to errors only meanwhile: every one is an event in the trial's
        trajectory, and thousands of trials would bury the campaign's own output.
        """
        with _quiet("mrverify.control", "mrverify.loop"):
            return self._run(jobs)

    def _run(self, jobs):
        out: list[TrialResult] = []
        L = len(self.planners)
        for s in range(0, len(jobs), L):
            chunk = jobs[s:s + L]
            inputs = [self.space.decode(theta) for _, _, theta in chunk]
            for (i, src, theta), inp, traj in zip(chunk, inputs, self.simulate(inputs), strict=True):
                rob = robustness(traj, self.design, tol=self.setup.tol, attacked=self.setup.attacked)
                out.append(TrialResult(i, src, tuple(theta), inp, rob, trajectory_digest(traj),
                                       bool(traj.stopped), self._refused(traj)))
        return out


    def _refused(self, traj: Trajectory) -> int:
        """The plans the certified runtime's monitor refused in ``traj`` (0 without one)."""
        if self.setup.certificate is None:
            return 0
        from mrverify.runtime import monitor_counts

        return monitor_counts(traj).refused


def _model_uncertainty(design, inputs: list[TrialInput]) -> dict:
    """``simulate_batch``'s parameters, sensor_noise, jitter and seeds for ``inputs`` (one batch:
    the noise box and the jitter bound are the design's, hence the same for every trial)."""
    kw: dict = {}
    if any(t.parameters for t in inputs):
        params = design.parameters
        if params is None:
            raise ValueError("a trial sets parameters, but the design declares no [system.parameters]")
        nominal = [float(v) for v in params.nominal]
        rows = []
        for t in inputs:
            given = dict(t.parameters)
            unknown = set(given) - set(params.names)
            if unknown:
                raise ValueError(f"a trial sets parameters {sorted(unknown)} the design does not declare")
            rows.append([given.get(name, v) for name, v in zip(params.names, nominal, strict=True)])
        kw["parameters"] = np.array(rows, dtype=float)
    amplitudes = {(t.sensor_noise, t.jitter) for t in inputs}
    if len(amplitudes) > 1:
        raise ValueError("the trials of one batch must share the sensor-noise box and the jitter bound")
    noise, jitter = amplitudes.pop()
    if noise is not None or jitter:
        if any(t.seed is None for t in inputs):
            raise ValueError("a trial with sensor noise or jitter needs its seed")
        kw.update(sensor_noise=noise, jitter=float(jitter or 0.0), seeds=[t.seed for t in inputs])
    return kw


def _daqp_tests(planner) -> dict:
    """The decode's cheaper tests for the tube MPC on DAQP (none for other planners): DAQP's
    verified optimum without Clarabel (``quick``), the certificate of infeasibility without a
    solve (``refutes``) and the largest feasible step along a segment (``boundary``, an LP)."""
    from mrverify.control.planner.tube_mpc import TubeMpc

    if type(planner) is not TubeMpc or planner.solver != "daqp":
        return {}
    return dict(quick=lambda x: planner.solve(x, fallback=False).ok, refutes=planner.refutes,
                boundary=planner.max_step)


def _clone(planner, design, controller: str):
    """Another planner like ``planner`` without recomputing its sets (the tube MPC and the
    linear MPC baseline are rebuilt from their sets and weights; others through the registry)."""
    from mrverify.control.planner.baselines import LinearMpc
    from mrverify.control.planner.tube_mpc import TubeMpc

    def tube(p: TubeMpc) -> TubeMpc:
        w = p.weights
        return TubeMpc(p.sets, Q=w.Q, R=w.R, Q_F=w.Q_F, goal=w.goal, period=p.period,
                       backend=p.backend, convention=w.convention, name=p.name, solver=p.solver)

    if type(planner) is TubeMpc:
        return tube(planner)
    if type(planner) is LinearMpc:
        return LinearMpc(tube(planner._mpc), tightening=planner.tightening)
    return build_controller(design, controller, sampled_data_margin=controller_margin(design, controller))[0]


@contextlib.contextmanager
def _quiet(*names: str):
    loggers = [logging.getLogger(n) for n in names]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.ERROR)
    try:
        yield
    finally:
        for lg, level in zip(loggers, levels, strict=True):
            lg.setLevel(level)


_CACHE: dict[tuple[Setup, int], Evaluator] = {}


def evaluate(setup: Setup, jobs: list[tuple[int, str, tuple[float, ...]]]) -> list[TrialResult]:
    """Run ``jobs`` with this thread's evaluator for ``setup`` (built on first use; one per
    thread, since planners keep state), with BLAS on one thread (:func:`_one_blas_thread`,
    unless the process or the campaign already holds it there: :func:`limit_blas_for_process`,
    :func:`blas_on_one_thread`)."""
    key = (setup, threading.get_ident())
    ev = _CACHE.get(key)
    if ev is None:
        for old in [k for k in _CACHE if k[1] == key[1]]:
            del _CACHE[old]
        ev = _CACHE[key] = Evaluator(setup)
    if _BLAS_HELD:
        return ev.run(jobs)
    with _one_blas_thread():
        return ev.run(jobs)


#: True while BLAS is held on one thread for the whole process or campaign (evaluate then
#: does not set and restore the limit per batch, which cost a third of a worker's CPU)
_BLAS_HELD = False


def limit_blas_for_process() -> None:
    """BLAS on one thread for the rest of this process (a campaign's pool worker: the
    process pool's initializer). Without threadpoolctl nothing changes."""
    global _BLAS_HELD
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return
    threadpool_limits(1, user_api="blas")
    _BLAS_HELD = True


@contextlib.contextmanager
def blas_on_one_thread():
    """BLAS on one thread for the duration (a serial campaign), restored afterwards."""
    global _BLAS_HELD
    if _BLAS_HELD:
        yield
        return
    with _one_blas_thread():
        _BLAS_HELD = True
        try:
            yield
        finally:
            _BLAS_HELD = False


def _one_blas_thread():
    """BLAS limited to one thread (threadpoolctl, the ``fast`` extra; else nothing changes).

    A trial's products are of matrices of tens of rows, too small for BLAS threads, whose
    spinning took a quarter of a campaign's CPU time on 2 cores and more with 2 workers
    each starting its own; each product is the same on one thread.
    """
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return contextlib.nullcontext()
    return threadpool_limits(1, user_api="blas")
