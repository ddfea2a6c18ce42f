"""What the closed loop needs of a planner and of a low-level controller.

Planners (tube MPC, the linear and nonlinear MPC baselines) and low-level
controllers (the CLF-CBF QP) return these immutable results; the simulator
logs every one of them, so no solve goes unaccounted for.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np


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


@dataclass(frozen=True)
class LowLevelResult:
    """One low-level solve.

    ``ok`` is False when the QP is infeasible or the solver failed; ``u`` is
    then what the controller applies instead (documented by the controller)
    and ``status`` says what happened.
    """

    u: np.ndarray
    gamma: float
    status: str
    ok: bool
    solve_time: float


class LowLevel(Protocol):
    """A low-level controller u = pi^u(x, x_bar, v)."""

    def solve(self, x: np.ndarray, xbar: np.ndarray, v: np.ndarray) -> LowLevelResult:
        """The input u for the current state, planner state and high-level input."""
        ...
