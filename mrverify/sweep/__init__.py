"""Rate sweep: which claims hold at which planner (and low-level) periods.

:func:`sweep` certifies the design at every combination of planner period T and
low-level period dt (in parallel), and with ``simulate=True`` also runs the proposed
strategy's closed loop there. The design at a combination is the design file's
tables with ``timing`` replaced, loaded by the loader (so a period that is not a
whole multiple of dt is refused exactly as in a file); everything else (the horizon
N in steps, the gain or its LQR weights, the sets) is kept. A row records each
claim's status as :func:`mrverify.certify.certify` gives it, and, with simulation,
whether the monitored Properties 1-4 held in that one run (evidence, not proof).
"""

from __future__ import annotations

import logging
import tomllib
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from decimal import Decimal

from mrverify.design import Design, design_from_tables
from mrverify.errors import ClaimStatus

__all__ = ["SweepResult", "SweepRow", "design_at", "sweep", "sweep_point"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class SweepRow:
    """One combination: its periods, every claim's status, and the simulation's verdict."""

    planner_period: Decimal
    low_level_period: Decimal
    claims: tuple[tuple[str, str], ...]
    simulated_safe: bool | None = None
    simulation_note: str = ""
    error: str = ""
    planner_failures: int | None = None

    @property
    def status(self) -> dict[str, str]:
        return dict(self.claims)

    @property
    def theorem_1(self) -> str:
        return self.status.get("theorem_1", "not run")


@dataclass(frozen=True)
class SweepResult:
    """All rows, in the order of the periods asked for (T major, dt minor)."""

    design: str
    rows: tuple[SweepRow, ...]
    simulated: bool = False
    claim_ids: tuple[str, ...] = field(default=())

    def slowest_proved(self) -> Decimal | None:
        """The largest planner period at which theorem_1 is proved (any dt), or None."""
        proved = [r.planner_period for r in self.rows if r.theorem_1 == ClaimStatus.PROVED]
        return max(proved) if proved else None

    def slowest_safe_in_simulation(self) -> Decimal | None:
        """The largest planner period whose simulated run kept Properties 1-4, or None."""
        safe = [r.planner_period for r in self.rows if r.simulated_safe]
        return max(safe) if safe else None


def design_at(design: Design, planner_period: Decimal, low_level_period: Decimal) -> Design:
    """``design`` with its timing replaced, validated by the loader."""
    tables = tomllib.loads(design.to_toml(), parse_float=Decimal)
    tables["timing"] = {"planner_period": planner_period, "low_level_period": low_level_period}
    label = f"{design.path} (planner_period = {planner_period}, low_level_period = {low_level_period})"
    return design_from_tables(tables, label=label)


def sweep_point(toml_text: str, path: str, planner_period: str, low_level_period: str,
                simulate: bool, duration: float | None, engine: str = "auto") -> SweepRow:
    """Certify (and simulate) one combination; runs in a worker process."""
    from mrverify.certify import certify
    from mrverify.design import design_from_toml
    from mrverify.errors import BadInput

    T, dt = Decimal(planner_period), Decimal(low_level_period)
    base = design_from_toml(toml_text, label=path)
    try:
        design = design_at(base, T, dt)
    except BadInput as exc:
        return SweepRow(T, dt, (), None, "", f"not a valid design at this rate: {exc}")
    cert = certify(design, workers=1, design_path=path)
    claims = tuple((c["id"], c["status"]) for c in cert["claims"])
    safe, note, failures = None, "", None
    if simulate:
        safe, note, failures = _simulate(design, duration, engine)
    return SweepRow(T, dt, claims, safe, note, planner_failures=failures)


def _simulate(design: Design, duration: float | None, engine: str = "auto") -> tuple[bool, str, int]:
    from mrverify.loop.properties import all_passed, monitor_properties
    from mrverify.studies import run_one

    traj, _ = run_one(design, "proposed", duration=duration, engine=engine)
    props = monitor_properties(traj, design)
    failed = [name for name, res in props.items() if not res.passed]
    ok = all_passed(props) and not traj.stopped
    failures = int((~traj.plan_ok).sum())
    note = "Properties 1-4 held" if ok else f"violated: {', '.join(map(str, failed)) or traj.stop_reason}"
    if failures:
        note += f"; {failures} of {len(traj.plan_ok)} planner solves not optimal (fallback plans)"
    return ok, note, failures


def sweep(design: Design, planner_periods: Sequence[str], low_level_periods: Sequence[str] | None = None,
          *, simulate: bool = False, duration: float | None = None, workers: int = 1,
          dask: str | None = None, engine: str = "auto") -> SweepResult:
    """Certify ``design`` at every (T, dt); ``workers`` processes (1: in this process).

    Periods are decimal strings (kept exact). ``low_level_periods`` defaults to the
    design's. ``duration`` bounds each simulation (default: the design's). ``dask``: a
    scheduler address, or ``local[:N]`` for a local cluster (as ``check --falsify``), in
    place of ``workers``; the rows are the same. ``engine`` is the simulations' low-level
    flow (:func:`mrverify.loop.hybrid.simulate`'s).
    """
    lows = list(low_level_periods) if low_level_periods else [_decimal_of(design)]
    jobs = [(design.to_toml(), design.path, str(T), str(dt), simulate, duration, engine)
            for T in planner_periods for dt in lows]
    if dask is not None:
        from mrverify.parallel import dask_client

        with dask_client(dask) as client:
            rows = client.gather(client.map(sweep_point, *zip(*jobs, strict=True), pure=False))
    elif workers <= 1:
        rows = [sweep_point(*job) for job in jobs]
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            rows = list(pool.map(sweep_point, *zip(*jobs, strict=True)))
    from mrverify.certify.claims import CLAIMS

    made = list(dict.fromkeys(cid for row in rows for cid, _ in row.claims))
    ids = [s.id for s in CLAIMS if s.id in made]            # the claim table's order
    ids += [cid for cid in made if cid not in ids]          # (none: certify makes table claims)
    return SweepResult(design.name, tuple(rows), simulate, tuple(ids))


def _decimal_of(design: Design) -> str:
    """The design's low-level period as the decimal the file wrote."""
    from mrverify.design.toml_text import exact_decimal

    return exact_decimal(design.exact["timing.low_level_period"])
