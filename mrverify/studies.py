"""Side-by-side closed-loop runs (the paper's comparisons) and their figures of merit.

A :class:`RunSpec` names a controller, its rate and horizon; :func:`compare`
runs several on one design; :func:`metrics` gives the overshoot, settling
time and constraint figures the docs report.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mrverify.design import Design

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class RunSpec:
    """One closed-loop run: ``controller`` in proposed / linear-mpc / nonlinear-mpc."""

    controller: str
    rate_hz: float | None = None
    horizon: int | None = None
    weights: str = "per-time"

    def label(self, design: Design) -> str:
        rate = 1 / design.planner_period if self.rate_hz is None else self.rate_hz
        N = design.horizon if self.horizon is None else self.horizon
        name = {"proposed": "proposed", "linear-mpc": "linear MPC",
                "nonlinear-mpc": "nonlinear MPC"}[self.controller]
        return f"{name} {rate:g} Hz, N = {N}"


def run_one(design: Design, controller: str, *, rate_hz: float | None = None,
            horizon: int | None = None, duration: float | None = None,
            integrator: str = "rk4", weights: str = "per-time", engine: str = "auto"):
    """Build ``controller`` (:func:`mrverify.control.registry.build_controller`) and simulate it.

    ``engine`` is :func:`mrverify.loop.hybrid.simulate`'s. Returns ``(trajectory, label)``;
    progress is reported on stderr or the log.
    """
    from mrverify.certify.assumption2.sampled import controller_margin
    from mrverify.control.registry import build_controller
    from mrverify.loop.hybrid import simulate
    from mrverify.progress import Progress

    margin = controller_margin(design, controller)   # "auto": the certified nu (control cannot import certify)
    planner, low, label = build_controller(design, controller, rate_hz=rate_hz, horizon=horizon,
                                           weights=weights, sampled_data_margin=margin)
    logger.info("simulating %s for %g s: %s", design.name, duration or design.duration, label)
    traj = simulate(design, planner, low, duration=duration, integrator=integrator,
                    progress=Progress(label, logger=logger), engine=engine)
    return traj, label


def compare(design: Design, specs: Sequence[RunSpec], *, duration: float | None = None,
            integrator: str = "rk4") -> dict:
    """Run every spec on ``design``; returns {label: Trajectory} in order."""
    runs = {}
    for spec in specs:
        traj, _ = run_one(design, spec.controller, rate_hz=spec.rate_hz, horizon=spec.horizon,
                          duration=duration, integrator=integrator, weights=spec.weights)
        runs[spec.label(design)] = traj
    return runs


@dataclass(frozen=True)
class RunMetrics:
    """Figures of merit of one run for a goal in one state (the Segway's position)."""

    overshoot: float          # max over t of (x_i - goal_i) * sign(goal_i - x_i(0)), >= 0
    settling_time: float      # first t after which |x_i - goal_i| <= band for the rest of the run
    final_error: float        # |x_i(t_end) - goal_i|
    max_abs: dict             # max |x_j| per state
    first_exceed: dict        # first t with |x_j| > bound_j (None if never), for given bounds
    planner_failures: int
    qp_failures: int


def metrics(traj, design: Design, *, state: str = "p_x", band: float = 0.01,
            bounds: dict | None = None) -> RunMetrics:
    """Overshoot and settling of ``state`` towards ``design.goal``; first constraint crossings."""
    i = design.states.index(state)
    goal = float(design.goal[i])
    x = traj.x[:, i]
    direction = np.sign(goal - x[0]) or 1.0
    overshoot = float(max(0.0, np.max((x - goal) * direction)))
    outside = np.abs(x - goal) > band
    if not outside.any():
        settling = 0.0
    elif outside[-1]:
        settling = float("inf")
    else:
        settling = float(traj.t[np.flatnonzero(outside)[-1] + 1])
    first = {}
    for name, bound in (bounds or {}).items():
        j = design.states.index(name)
        over = np.flatnonzero(np.abs(traj.x[:, j]) > bound)
        first[name] = float(traj.t[over[0]]) if over.size else None
    return RunMetrics(
        overshoot=overshoot, settling_time=settling, final_error=float(abs(traj.x_end[i] - goal)),
        max_abs={s: float(np.max(np.abs(traj.x[:, j]))) for j, s in enumerate(design.states)},
        first_exceed=first, planner_failures=int(np.sum(~traj.plan_ok)),
        qp_failures=int(np.sum(~traj.qp_ok)) if traj.qp_ok.size else 0)


def metrics_table(runs: dict, design: Design, **kwargs) -> str:
    """A Markdown table of :func:`metrics` for each run."""
    rows = ["| run | overshoot [m] | settling (1 cm) [s] | final error [m] | max abs theta | "
            "first abs theta > bound [s] | planner failures | QP failures |",
            "|---|---|---|---|---|---|---|---|"]
    for label, traj in runs.items():
        m = metrics(traj, design, **kwargs)
        first = next(iter(m.first_exceed.values()), None) if m.first_exceed else None
        rows.append(f"| {label} | {m.overshoot:.4f} | {m.settling_time:.2f} | {m.final_error:.4f} | "
                    f"{m.max_abs.get('theta', float('nan')):.3f} | "
                    f"{'never' if first is None else f'{first:.3f}'} | {m.planner_failures} | "
                    f"{m.qp_failures} |")
    return "\n".join(rows)
