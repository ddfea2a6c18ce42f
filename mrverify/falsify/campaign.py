"""Falsification campaigns: random search, then an optimiser minimising the margin.

``N`` trials (:func:`run_campaign`):

1. **Random search** (the first ``ceil(random_fraction * N)`` trials): trial
   i's point of the unit box is drawn from ``SeedSequence(seed,
   spawn_key=(i,))``, i.e. ``SeedSequence(seed).spawn(N)[i]``, so it does not
   depend on how trials are split among workers.
2. **Optimiser** on the remaining trials, started from the random trial with
   the smallest margin: CMA-ES (the ``cma`` package, extra ``falsify``;
   population ``2 * batch``, seeded from ``seed``), else scipy's
   Nelder-Mead, both on the unit box, minimising
   :attr:`~mrverify.falsify.robustness.Robustness.objective`.

This is the scheme of the field's falsifiers (S-TaLiRo, Breach, PSY-TaLiRo):
sample, then minimise the robustness. PSY-TaLiRo is not used as a backend:
its optimisers call one simulation at a time through its own model
interface, which would give up the batched simulator, and the problem here
needs no more than a box-constrained minimiser.

Trials are run in fixed batches of ``batch`` consecutive jobs; with
``workers > 1`` the batches go to a process pool (one evaluator per worker,
built once), or with ``dask`` to a Dask distributed cluster (extra ``dask``).
The same seed gives the same trials and the same report, serial or parallel,
for a given low-level engine (``engine``: ``"auto"``, the default, is the
compiled kernel wherever numba is installed and the design allows it,
compiled once before any worker starts; the report records which). A KeyboardInterrupt stops the campaign after the trials
already done; the report says so (``interrupted``).

A campaign is evidence: a violation it reports replays (see
:mod:`mrverify.falsify.replay`); finding none proves nothing.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import importlib.util
import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from mrverify.falsify.attack import AttackSpace
from mrverify.falsify.evaluate import (
    Setup,
    TrialResult,
    blas_on_one_thread,
    campaign_engine,
    default_attacked,
    evaluate,
    limit_blas_for_process,
)
from mrverify.loop.properties import DEFAULT_TOL
from mrverify.parallel import dask_installed, open_dask_client

__all__ = ["CampaignReport", "cma_installed", "dask_installed", "run_campaign"]

logger = logging.getLogger(__name__)

_CLIP = 1e6           # the optimiser sees margins clipped to [-_CLIP, _CLIP] (no infinities)


def cma_installed() -> bool:
    """Whether the optional CMA-ES package ``cma`` (extra ``falsify``) can be imported."""
    return importlib.util.find_spec("cma") is not None


@dataclass
class CampaignReport:
    """What a campaign ran and found (see :func:`run_campaign`)."""

    setup: Setup
    seed: int
    requested: int
    optimiser: str
    trials: list[TrialResult] = field(default_factory=list)
    interrupted: bool = False

    @property
    def violations(self) -> list[TrialResult]:
        return [t for t in self.trials if t.robustness.violated]

    def worst(self, prop: str) -> TrialResult | None:
        """The trial with the smallest margin of ``prop`` (the earliest index on ties)."""
        if not self.trials:
            return None
        return min(self.trials, key=lambda t: (t.robustness.properties[prop].margin, t.index))

    def worst_violation(self, prop: str) -> TrialResult | None:
        bad = [t for t in self.trials if prop in t.robustness.violated]
        return min(bad, key=lambda t: (t.robustness.properties[prop].margin, t.index)) if bad else None



class _Runner:
    """Evaluates job lists serially, on a process pool or on a Dask cluster, in fixed batches."""

    def __init__(self, setup: Setup, workers: int, dask: str | None = None) -> None:
        self.setup = setup
        self.pool = self.client = self.cluster = None
        if dask is not None:
            self.client, self.cluster = open_dask_client(dask)
            if self.cluster is not None:      # a local cluster of our own: its workers too
                self.client.run(limit_blas_for_process)
        elif workers > 1:
            self.pool = cf.ProcessPoolExecutor(max_workers=workers,
                                               initializer=limit_blas_for_process)

    @property
    def serial(self) -> bool:
        """Whether the batches run in this process."""
        return self.pool is None and self.client is None

    def __call__(self, jobs: list[tuple[int, str, tuple[float, ...]]]) -> list[TrialResult]:
        return self.gather(self.submit(jobs))

    def submit(self, jobs: list[tuple[int, str, tuple[float, ...]]]) -> tuple:
        """Start ``jobs`` (in batches of ``lanes``) on the pool or cluster; serially they wait
        for :meth:`gather`, so a submitted round that is then dropped costs nothing."""
        L = self.setup.lanes
        chunks = [jobs[s:s + L] for s in range(0, len(jobs), L)]
        if self.client is not None:
            return "dask", [self.client.submit(evaluate, self.setup, c, pure=False) for c in chunks]
        if self.serial:
            return "serial", chunks
        return "pool", [self.pool.submit(evaluate, self.setup, c) for c in chunks]

    def gather(self, handle: tuple) -> list[TrialResult]:
        """The results of a :meth:`submit`, in job order."""
        kind, parts = handle
        if kind == "dask":
            return [r for part in self.client.gather(parts) for r in part]
        if kind == "serial":
            return [r for c in parts for r in evaluate(self.setup, c)]
        return [r for f in parts for r in f.result()]

    def drop(self, handle: tuple | None) -> None:
        """Cancel a submitted round whose results are not wanted (a batch already running
        finishes and is ignored)."""
        if handle is not None and handle[0] != "serial":
            for f in handle[1]:
                f.cancel()

    def close(self, cancel: bool = False) -> None:
        if self.pool is not None:
            self.pool.shutdown(wait=not cancel, cancel_futures=cancel)
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()



def _random_theta(seed: int, index: int, dim: int) -> tuple[float, ...]:
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,)))
    return tuple(rng.random(dim).tolist())


def run_campaign(design_path: str, *, controller: str = "proposed", trials: int = 100,
                 seed: int = 0, workers: int = 1, duration: float | None = None,
                 batch: int = 16, random_fraction: float = 0.5, optimiser: str = "auto",
                 attacked: tuple[str, ...] | None = None, tol: float = DEFAULT_TOL,
                 stop_on_violation: bool = False, errors: bool | None = None,
                 dask: str | None = None, engine: str = "auto", progress: Callable[[CampaignReport], None] | None = None,
                 certificate: str | None = None) -> CampaignReport:
    """Run a falsification campaign of ``trials`` trials on the design file ``design_path``.

    Parameters
    ----------
    design_path : str
    controller : {"proposed", "linear-mpc"}
        ``"linear-mpc"`` is the baseline without the low level.
    trials : int
        Simulated trials in all.
    seed : int
    workers : int
        Processes; the report does not depend on it.
    duration : float, optional
        Seconds per trial (default: the design's ``simulation.duration``).
    batch : int
        Trials simulated together (the batch composition, and so every number, depends
        on it but not on ``workers``).
    random_fraction : float
        Share of the trials drawn at random before the optimiser.
    optimiser : {"auto", "cma", "nelder-mead", "none"}
    attacked : tuple of str, optional
        Properties whose margins are minimised (default
        :func:`~mrverify.falsify.evaluate.default_attacked`).
    tol : float
        Monitor tolerance (a margin below ``-tol`` is a violation).
    stop_on_violation : bool
        Stop after the batch in which the first violation is found.
    errors : bool, optional
        Attack the initial error and a reset point too (default: for ``"proposed"`` only).
    dask : str, optional
        A Dask scheduler address, or ``"local[:N]"`` for a local cluster of N processes;
        replaces ``workers``. The report is the same.
    engine : {"auto", "python", "numba"}
        The low-level flow (:func:`~mrverify.falsify.evaluate.campaign_engine`: ``"auto"``
        is the compiled kernel where it applies and numba is installed); the report records
        it (:attr:`Setup.engine`) and the same seed and engine give the same report.
    progress : callable, optional
        Called with the report after every round of batches.
    certificate : str, optional
        A certificate of the design: the trials run its certified runtime
        (:func:`mrverify.runtime.load_certified`, with ``controller`` ``"proposed"`` only), and
        the report counts the plans its monitor refused.
    """
    from mrverify.design import load_design

    if trials < 1 or batch < 1 or workers < 1:
        raise ValueError(f"trials, batch and workers must be positive; got {trials}, {batch}, "
                         f"{workers}")
    if not 0.0 < random_fraction <= 1.0:
        raise ValueError(f"random_fraction must be in (0, 1], got {random_fraction}")
    if optimiser == "auto":
        optimiser = "cma" if cma_installed() else "nelder-mead"
    if optimiser not in ("cma", "nelder-mead", "none"):
        raise ValueError(f"optimiser must be 'auto', 'cma', 'nelder-mead' or 'none', got {optimiser!r}")
    design = load_design(design_path)
    duration = float(design.duration if duration is None else duration)
    setup = Setup(str(design_path), controller, duration, batch, float(tol),
                  tuple(attacked) if attacked else default_attacked(controller), errors,
                  engine=campaign_engine(design, controller, engine),
                  certificate=None if certificate is None else str(certificate))
    if certificate is not None and controller != "proposed":
        raise ValueError(f"a certificate's runtime is the proposed controller; got {controller!r}")
    report = CampaignReport(setup, int(seed), int(trials), optimiser)
    runner = _Runner(setup, workers, dask)
    # serially the trials run here: BLAS on one thread for the whole campaign (pool and local
    # Dask workers hold it themselves, see _Runner)
    with blas_on_one_thread() if runner.serial else contextlib.nullcontext():
        return _campaign(report, design, runner, batch * max(1, workers), random_fraction,
                         stop_on_violation, progress)


def _campaign(report: CampaignReport, design, runner: _Runner, round_size: int,
              random_fraction: float, stop_on_violation: bool, progress) -> CampaignReport:
    """The rounds of :func:`run_campaign` on ``runner`` (closed at the end), ``round_size``
    random trials at a time."""
    setup, seed, trials, optimiser = report.setup, report.seed, report.requested, report.optimiser
    try:
        dim = AttackSpace.dimension(design, errors=setup.attacks_errors)
        n_random = trials if optimiser == "none" else max(1, math.ceil(random_fraction * trials))
        starts = list(range(0, n_random, round_size))

        def round_jobs(s: int) -> list:
            return [(i, "random", _random_theta(seed, i, dim))
                    for i in range(s, min(s + round_size, n_random))]

        # the next round is submitted before this one is gathered, so that a worker done
        # with its batch starts one of the next round (the rounds, hence the report, are
        # the same; a round after the one that stops the campaign is dropped)
        pending = runner.submit(round_jobs(starts[0]))
        for r in range(len(starts)):
            ahead = runner.submit(round_jobs(starts[r + 1])) if r + 1 < len(starts) else None
            report.trials.extend(runner.gather(pending))
            _progress(report, progress)
            if stop_on_violation and report.violations:
                runner.drop(ahead)
                return report
            pending = ahead
        if n_random < trials:
            _optimise(report, runner, dim, n_random, trials, progress, stop_on_violation)
    except KeyboardInterrupt:
        report.interrupted = True
        logger.warning("campaign interrupted after %d trials", len(report.trials))
        runner.close(cancel=True)
        runner = None
    finally:
        if runner is not None:
            runner.close()
    return report


def _progress(report: CampaignReport, progress) -> None:
    worst = min((t.objective for t in report.trials), default=math.inf)
    logger.info("falsify: %d/%d trials, %d violating, worst margin so far %.4g",
                len(report.trials), report.requested, len(report.violations), worst)
    if progress is not None:
        progress(report)


def _optimise(report: CampaignReport, runner: _Runner, dim: int, start: int, trials: int,
              progress, stop_on_violation: bool) -> None:
    best = min(report.trials, key=lambda t: (t.objective, t.index))
    x_start = np.array(best.theta)
    seed = report.seed
    counter = [start]

    def clipped(r: TrialResult) -> float:
        return float(np.clip(r.objective, -_CLIP, _CLIP))

    if report.optimiser == "cma":
        import cma

        popsize = 2 * report.setup.lanes
        opts = {"bounds": [0.0, 1.0], "popsize": popsize, "seed": int(seed) % (2**31 - 2) + 1,
                "verbose": -9, "maxfevals": trials - start}
        es = cma.CMAEvolutionStrategy(x_start.tolist(), 0.2, opts)
        while counter[0] < trials:
            cands = es.ask()[: trials - counter[0]]
            jobs = [(counter[0] + j, "cma", tuple(np.clip(c, 0.0, 1.0).tolist()))
                    for j, c in enumerate(cands)]
            counter[0] += len(jobs)
            results = runner(jobs)
            report.trials.extend(results)
            _progress(report, progress)
            if stop_on_violation and report.violations:
                return
            if len(results) < popsize:
                return
            es.tell(cands, [clipped(r) for r in results])
        return
    from scipy.optimize import minimize

    class _Done(Exception):
        pass

    def f(theta: np.ndarray) -> float:
        if counter[0] >= trials:
            raise _Done
        job = (counter[0], "nelder-mead", tuple(np.clip(theta, 0.0, 1.0).tolist()))
        counter[0] += 1
        (result,) = runner([job])
        report.trials.append(result)
        if counter[0] % report.setup.lanes == 0:
            _progress(report, progress)
        if stop_on_violation and result.robustness.violated:
            raise _Done
        return clipped(result)

    try:
        minimize(f, x_start, method="Nelder-Mead", bounds=[(0.0, 1.0)] * dim,
                 options={"maxfev": trials - start, "xatol": 1e-6, "fatol": 1e-9})
    except _Done:
        pass
    _progress(report, progress)
