"""What the closed loop needs of a planner: :class:`Planner` and its :class:`PlanResult`.

Planners (tube MPC, the linear and nonlinear MPC baselines) return these
immutable results; the simulator logs every one of them, so no solve goes
unaccounted for.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

__all__ = ["PlanResult", "Planner"]


@dataclass(frozen=True)
class PlanResult:
    """One planner solve at a reset time t_k.

    Attributes
    ----------
    v : ndarray, shape (d,)
        The high-level input held over the next planner period.
    xbar : ndarray, shape (n,)
        The planner state after the reset (x_bar^+ = Delta(x^-) in the paper).
    status : str
        The solver's own status string (e.g. ``"optimal"``, ``"infeasible"``)
        or ``"fallback:<reason>"`` when a previous plan was used instead.
    ok : bool
        True only if the solver returned an optimal solution that was used.
    solve_time : float
        Seconds spent inside the solver.
    wall_time : float
        Seconds spent in the whole ``plan`` call.
    predicted : ndarray or None
        Nominal predicted states, shape (N + 1, n), when available.
    note : str
        Human-readable remark (why a fallback was taken, ...).
    """

    v: np.ndarray
    xbar: np.ndarray
    status: str
    ok: bool
    solve_time: float
    wall_time: float
    predicted: np.ndarray | None = None
    note: str = ""


class Planner(Protocol):
    """A high-level planner updated every ``period`` seconds."""

    period: float

    def plan(self, x: np.ndarray, t: float) -> PlanResult:
        """Plan from the (reset) state ``x`` at time ``t``."""
        ...
