"""The certified runtime: a controller built from a certificate, whose every plan is monitored.

:func:`load_certified` refuses (:class:`~mrverify.errors.BadInput`, naming the file) a design
file whose SHA-256 differs from the certificate's, a certificate the independent checker
(:func:`mrverify.check.check_certificate`) does not verify, and one whose ``theorem_1`` (or
``theorem_1_sampled_data``, when asked) is not proved and verified. It then builds:

* the planner, :class:`CertifiedPlanner`: the tube MPC QP of
  :class:`~mrverify.control.planner.tube_mpc.TubeMpc` on the certificate's float data
  (:func:`mrverify.runtime.data.planner_data`: the certified model, rows and right-hand sides,
  these lowered by a back-off so that an optimal plan lies strictly inside the certified rows),
  the cost Q, R, Q_F, goal of the design (which the certificate's hash pins; the cost does not
  enter any claim);
* the plan monitor (:func:`mrverify.runtime.monitor.check_plan`) on the certificate's row table;
* the low level: the strategy ``"proposed"``'s low level from the registry (the CLF-CBF QP),
  its CBF rows tightened by the certificate's sampled-data margin nu where the certificate states
  one (the largest nu, rounded up; a larger numeric margin of the design is kept), else the
  design's numeric margin.

A plan the monitor refuses is never applied: the planner falls back to the certified shifted
plan (:class:`~mrverify.control.planner.tube_mpc.TubeMpc`'s fallback: the last *accepted* plan's
shifted nominal input with the tube feedback on the current reset state, then the terminal law;
before any accepted plan, at the design's initial state, the certificate's own verified initial
plan of ``mpc_initial_feasibility`` takes the place of the last accepted one),
the plan's status is :data:`REFUSED` and its note names the row (k, kind, row, upper bound,
rhs); a warning is logged. :func:`monitor_counts` counts the refusals of a run.
"""

from __future__ import annotations

import dataclasses
import hashlib
import logging
import math
import time
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from mrverify.control.planner.protocol import PlanResult
from mrverify.control.planner.tube_mpc import TubeMpc, _Plan
from mrverify.errors import BadInput
from mrverify.runtime.data import (
    BACKOFF,
    CertificateData,
    MonitorTable,
    PlannerData,
    certificate_data,
    monitor_table,
    planner_data,
    round_up,
)
from mrverify.runtime.monitor import Decision, check_plan

__all__ = ["REFUSED", "CertifiedPlanner", "CertifiedRuntime", "MonitorCounts", "Refusal",
           "load_certified", "monitor_counts"]

logger = logging.getLogger(__name__)

#: The status of a plan the monitor refused (the loop logs it as a ``planner_fallback`` event).
REFUSED = "fallback:monitor"
#: Theorems the runtime may be asked to run under.
THEOREMS = ("theorem_1", "theorem_1_sampled_data")


@dataclass(frozen=True)
class Refusal:
    """One refused plan: time, the monitor's decision (its ``row`` and bounds)."""

    t: float
    decision: Decision

    def __str__(self) -> str:
        d = self.decision
        if d.row is None:
            return f"t={self.t:g}: plan refused: {d.reason}"
        return (f"t={self.t:g}: plan refused at k={d.row.k}, {d.row.kind} row {d.row.index}: "
                f"upper bound {d.upper!r} > rhs {d.rhs!r}")


class CertifiedPlanner(TubeMpc):
    """The tube MPC on the certificate's data, each plan checked by the monitor before use.

    Parameters
    ----------
    table : MonitorTable
    data : PlannerData
    Q, R, Q_F, goal : array_like
        The cost (the design's).
    convention : {"paper", "published"}
    solver : {"auto", "clarabel", "daqp"}

    Attributes
    ----------
    checked, refused : int
        Plans checked and refused since the last :meth:`reset`.
    refusals : list of Refusal
    monitor_time : float
        Seconds spent in the monitor since the last :meth:`reset`.
    """

    def __init__(self, table: MonitorTable, data: PlannerData, *, Q: Any, R: Any, Q_F: Any,
                 goal: Any, convention: str = "paper", solver: str = "auto",
                 name: str = "certified tube-mpc"):
        super().__init__(data.sets, Q=Q, R=R, Q_F=Q_F, goal=goal, period=data.period,
                         convention=convention, name=name, solver=solver)
        self.table = table
        self.data = data
        self._counters()

    def _counters(self) -> None:
        self.checked = 0
        self.refused = 0
        self.refusals: list[Refusal] = []
        self.monitor_time = 0.0

    def reset(self) -> None:
        """Forget the previous plan and the monitor's counts."""
        super().reset()
        self._counters()

    def check(self, x: Any, v: Any) -> Decision:
        """The monitor's decision on the plan ``v`` from ``x`` (timed and counted)."""
        tic = time.perf_counter()
        decision = check_plan(self.table, x, v)
        self.monitor_time += time.perf_counter() - tic
        self.checked += 1
        return decision

    def _certified_start(self, x: np.ndarray, t: float) -> None:
        """Before any accepted plan, at the design's initial state: the certificate's verified
        initial plan (``mpc_initial_feasibility``) is the previous plan the fallback shifts."""
        d = self.data
        if self._last is None and d.initial_inputs is not None and np.array_equal(
                x, d.initial_state):
            self._last = _Plan(t, d.initial_inputs.copy())

    def plan(self, x: Any, t: float) -> PlanResult:
        """Plan from the reset state ``x``; apply it only if the monitor accepts it."""
        start = time.perf_counter()
        x = self._state(x)
        t = float(t)
        sol = self._qp.solve(x)
        if not sol.ok:
            self._certified_start(x, t)
            return self._fallback(x, t, sol, start)
        decision = self.check(x, sol.v)
        if not decision.accepted:
            self._certified_start(x, t)
            self.refused += 1
            refusal = Refusal(t, decision)
            self.refusals.append(refusal)
            logger.warning("%s: %s", self.name, refusal)
            why = (f"monitor refused {decision.row.label} (upper {decision.upper!r} > rhs "
                   f"{decision.rhs!r})" if decision.row is not None
                   else f"monitor refused: {decision.reason}")
            res = self._fallback(x, t, dataclasses.replace(sol, status=why), start)
            return dataclasses.replace(res, status=REFUSED)
        self._last = _Plan(t, sol.v.copy())
        v = sol.v[0] + self.K @ x          # the input the monitor checked (x_bar_0 = x)
        note = "solver: daqp" if sol.solver == "daqp" else sol.note
        return PlanResult(v=v, xbar=x.copy(), status=sol.status, ok=True,
                          solve_time=sol.solve_time, wall_time=time.perf_counter() - start,
                          predicted=sol.x, note=note)

    def __repr__(self) -> str:
        return f"CertifiedPlanner(backoff={self.data.backoff:g}, {self.table!r}, {super().__repr__()})"


@dataclass(frozen=True)
class MonitorCounts:
    """What the monitor did in one run: plans checked and refused, and the refusals' notes."""

    checked: int
    refused: int
    notes: tuple[str, ...] = ()

    def summary(self) -> str:
        return f"plan monitor: {self.checked} plans checked, {self.refused} refused"


def monitor_counts(traj: Any) -> MonitorCounts:
    """The monitor's counts of a certified run, read from its Trajectory (any engine, any
    process): a plan was checked when the QP returned one (``plan_ok``, or refused)."""
    status = np.asarray(traj.plan_status).astype(str)
    refused = status == REFUSED
    notes = tuple(str(n) for n in np.asarray(traj.plan_note)[refused])
    return MonitorCounts(int(np.sum(np.asarray(traj.plan_ok)) + np.sum(refused)),
                         int(np.sum(refused)), notes)


@dataclass
class CertifiedRuntime:
    """The controller a certificate describes: planner, monitor and low level.

    Built by :func:`load_certified`. :meth:`simulate` runs it in the closed loop.
    """

    certificate: str
    design_file: str
    design: Any
    theorem: str
    table: MonitorTable
    planner: CertifiedPlanner
    low_level: Any
    margin: float

    @property
    def label(self) -> str:
        return (f"certified runtime ({1 / self.planner.period:g} Hz, N = {self.planner.horizon})")

    def controllers(self) -> tuple[CertifiedPlanner, Any]:
        """``(planner, low level)``, the planner's previous plan and counts forgotten."""
        self.planner.reset()
        return self.planner, self.low_level

    def clone_planner(self) -> CertifiedPlanner:
        """Another planner on the same certified data (its own previous plan and counts)."""
        p, w = self.planner, self.planner.weights
        return CertifiedPlanner(p.table, p.data, Q=w.Q, R=w.R, Q_F=w.Q_F, goal=w.goal,
                                convention=w.convention, solver=p.solver, name=p.name)

    def simulate(self, *, duration: float | None = None, x0: Any = None,
                 integrator: str = "rk4", progress: Any = None, engine: str = "auto"):
        """One closed-loop run (:func:`mrverify.loop.hybrid.simulate`) of the certified runtime."""
        from mrverify.loop.hybrid import simulate

        planner, low = self.controllers()
        return simulate(self.design, planner, low, duration=duration, x0=x0,
                        integrator=integrator, progress=progress, engine=engine)

    def __repr__(self) -> str:
        return (f"CertifiedRuntime({self.design.name!r}, {self.theorem}, margin={self.margin:g}, "
                f"{self.table!r})")


def _design_bytes(path: Path) -> bytes:
    from mrverify.format import read_design_file

    try:
        return read_design_file(path)
    except OSError as exc:
        raise BadInput(f"{path}: the design file cannot be read: {exc.strerror or exc}") from None


def _margin(cd: CertificateData, design: Any) -> float:
    own = design.low_level.sampled_data_margin
    if cd.nu is not None:
        nu = round_up(Fraction(cd.nu))
        return nu if own == "auto" else max(float(own), nu)
    if own == "auto":
        raise BadInput(f"{cd.file}: the design's low_level.sampled_data_margin is \"auto\" and "
                       "the certificate states no margin nu (claims.sampled_data.evidence.nu)")
    return float(own)


def load_certified(certificate: str | Path, design: str | Path | None = None, *,
                   theorem: str = "theorem_1", backoff: float = BACKOFF,
                   solver: str = "auto", report: Any = None) -> CertifiedRuntime:
    """The certified runtime of ``certificate`` (design file: ``design``, else the recorded one).

    Parameters
    ----------
    certificate : path
    design : path, optional
    theorem : {"theorem_1", "theorem_1_sampled_data"}
        The claim that must be proved (and verified by the checker).
    backoff : float
        The planner's right-hand-side back-off (:func:`mrverify.runtime.data.planner_data`).
    solver : {"auto", "clarabel", "daqp"}
    report : mrverify.check.Report, optional
        The checker's report on these same two files, when the caller has it (``check``):
        the checker is then not run a second time.

    Raises
    ------
    BadInput
        Naming the file: the design's SHA-256 differs from the certificate's; the checker
        does not verify the certificate (exit 2 or 3 of ``check``); ``theorem`` is not proved;
        the certificate lacks what the runtime needs.

    Examples
    --------
    >>> from pathlib import Path
    >>> import mrverify
    >>> rt = load_certified(Path(mrverify.__file__).parents[1] / "certificates" / "scalar-floor.json")
    >>> rt.theorem, len(rt.table.rows)
    ('theorem_1', 35)
    """
    from mrverify.check import CheckInputError, check_certificate
    from mrverify.check.verify import resolve_design
    from mrverify.control.registry import build_low_level
    from mrverify.design import load_design_bytes

    if theorem not in THEOREMS:
        raise BadInput(f"theorem {theorem!r}: expected one of {', '.join(THEOREMS)}")
    cpath = Path(certificate)
    cd = certificate_data(cpath)
    dpath = Path(design) if design is not None else resolve_design(cd.cert["design"]["path"], cpath)
    raw = _design_bytes(dpath)
    digest, recorded = hashlib.sha256(raw).hexdigest(), str(cd.cert["design"]["sha256"])
    if digest != recorded:
        raise BadInput(f"{dpath}: SHA-256 {digest[:16]}... differs from the {recorded[:16]}... "
                       f"that the certificate {cpath} records: the runtime runs only the design "
                       "that was certified")
    if report is not None and (Path(report.certificate).resolve() != cpath.resolve()
                               or report.design is None
                               or Path(report.design).resolve() != dpath.resolve()):
        report = None               # a report on other files proves nothing here
    if report is None:
        try:
            report = check_certificate(cpath, dpath)
        except CheckInputError as exc:
            raise BadInput(f"{cpath}: the checker cannot read it: {exc}") from None
    if report.exit_code == 3:
        raise BadInput(f"{cpath}: the checker rejects the certificate: {report.rejected}")
    result = next((r for r in report.results if r.id == theorem), None)
    if result is None or result.status != "proved" or result.verdict.status != "proved" \
            or (theorem == "theorem_1" and report.exit_code != 0):
        status = "absent" if result is None else result.status
        raise BadInput(f"{cpath}: {theorem} is {status}, not proved: the runtime runs only a "
                       "controller whose theorem is proved")
    if certificate_data(cpath).sha256 != cd.sha256 or _design_bytes(dpath) != raw:
        raise BadInput(f"{cpath}: the certificate or its design file {dpath} changed while the "
                       "runtime was being built")
    loaded = load_design_bytes(raw, str(dpath))     # the bytes whose hash was compared
    table = monitor_table(cd)
    pdata = planner_data(cd, backoff=backoff)
    if table.horizon != loaded.horizon or not math.isclose(pdata.period, loaded.planner_period):
        raise BadInput(f"{cpath}: data.horizon / data.period differ from the design's")
    planner = CertifiedPlanner(table, pdata, Q=loaded.Q, R=loaded.R, Q_F=loaded.Q_F,
                               goal=loaded.goal, convention=loaded.cost_convention, solver=solver)
    margin = _margin(cd, loaded)
    low = build_low_level(loaded, "proposed", sampled_data_margin=margin)
    logger.info("certified runtime of %s (%s proved): %d monitored rows, margin nu = %g",
                cpath, theorem, len(table.rows), margin)
    return CertifiedRuntime(str(cpath), str(dpath), loaded, theorem, table, planner, low, margin)
