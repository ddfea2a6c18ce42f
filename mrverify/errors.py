"""One exception hierarchy and one outcome vocabulary for the whole package.

This module is the lowest floor: it imports nothing of ``mrverify``, and every
other module may import it. The CLI maps the hierarchy to the exit codes of
the CLI reference (``docs/cli.md``): a :class:`BadInput` is exit 2; anything else that
escapes a command is an internal error (exit 4).

Hierarchy::

    MrverifyError
    ├── BadInput (ValueError)              exit 2
    │   ├── DesignError                    a design file says something invalid
    │   ├── UnsupportedDesign              valid, but not something mrverify can do
    │   └── UsageError                     bad command-line input
    ├── SetError (ValueError)              invalid input to, or failed computation on, a set
    └── SolverError (RuntimeError)         a solver did not return an optimal solution

The checker (``mrverify/check``) deliberately does not use this module: it
shares nothing with the generator but the file formats.

Examples
--------
>>> err = DesignError("d.toml", "planner.Q", "expected a symmetric matrix")
>>> str(err)
"d.toml: key 'planner.Q': expected a symmetric matrix"
>>> isinstance(err, BadInput), isinstance(err, ValueError)
(True, True)
>>> SolverStatus.parse("Solve_Succeeded") is SolverStatus.OPTIMAL
True
"""

from __future__ import annotations

import enum

__all__ = [
    "MrverifyError", "BadInput", "DesignError", "UnsupportedDesign", "UsageError",
    "SetError", "SolverError", "SolverStatus", "SetResult", "ClaimStatus", "LowLevelStatus",
    "excerpt",
]

#: Longest excerpt of user input quoted in a message.
EXCERPT_CHARS = 80


def excerpt(text: object, limit: int = EXCERPT_CHARS) -> str:
    """``repr`` of ``text`` cut to at most ``limit`` characters (with an ellipsis and the length).

    Examples
    --------
    >>> excerpt("x" * 1000, limit=10)
    "'xxxxxxxx... (1002 characters)"
    """
    shown = repr(text)
    if len(shown) <= limit:
        return shown
    return f"{shown[: limit - 1]}... ({len(shown)} characters)"


class MrverifyError(Exception):
    """Base of every error mrverify raises on purpose."""


class BadInput(MrverifyError, ValueError):
    """Input that a user can fix (exit code 2)."""


class DesignError(BadInput):
    """A design file is malformed.

    The message names the file, the key (dotted path) and what was expected, so
    the CLI prints it as is and exits with status 2.

    Parameters
    ----------
    file : str
        Path of the design file (or ``"<embedded>"``).
    key : str
        Dotted key path, e.g. ``"planner.Q"``.
    expected : str
        What was expected, and what was received.
    """

    def __init__(self, file: str, key: str, expected: str) -> None:
        self.file = file
        self.key = key
        self.expected = expected
        super().__init__(f"{file}: key '{key}': {expected}")


class UnsupportedDesign(BadInput):
    """The design is valid but asks for something mrverify cannot do (yet).

    Parameters
    ----------
    key : str
        Dotted key path of the design that asks for it.
    expected : str
        What mrverify supports, and what the design asked for.
    """

    def __init__(self, key: str, expected: str) -> None:
        self.key = key
        self.expected = expected
        super().__init__(f"key '{key}': {expected}")


class UsageError(BadInput):
    """Bad command-line input detected after argument parsing (exit 2)."""


class SetError(MrverifyError, ValueError):
    """Invalid input to, or failed computation on, a set.

    Subclasses :class:`ValueError` so callers that catch ``ValueError`` keep
    working.
    """


class SolverError(MrverifyError, RuntimeError):
    """A solver returned something other than an optimal solution.

    Parameters
    ----------
    what : str
        What was being solved, e.g. ``"tube MPC at t = 1.5 s"``.
    solver : str
        The solver's name.
    status : str
        The solver's own status string.
    """

    def __init__(self, what: str, solver: str, status: str) -> None:
        self.what = what
        self.solver = solver
        self.status = status
        super().__init__(f"{solver} did not solve {what}: status {status!r}")


class SolverStatus(enum.Enum):
    """Solver outcomes in one vocabulary, whatever the solver calls them."""

    OPTIMAL = "optimal"
    INFEASIBLE = "infeasible"
    UNBOUNDED = "unbounded"
    ERROR = "error"

    @classmethod
    def parse(cls, status: object) -> SolverStatus:
        """Map a solver's own status (Clarabel, OSQP, IPOPT, cvxpy, scipy) to the vocabulary.

        Only statuses that mean a solution to the stated accuracy map to
        :attr:`OPTIMAL`; "inaccurate" and "acceptable" levels map to
        :attr:`ERROR`, so they are never used as solutions.
        """
        key = str(status).strip().lower()
        return _STATUS_ALIASES.get(key, cls.ERROR)

    @property
    def ok(self) -> bool:
        """True when the status is :attr:`OPTIMAL`."""
        return self is SolverStatus.OPTIMAL


_STATUS_ALIASES = {
    # cvxpy, OSQP, Clarabel, IPOPT, scipy.optimize.linprog (by its message names)
    "optimal": SolverStatus.OPTIMAL,
    "solved": SolverStatus.OPTIMAL,
    "solve_succeeded": SolverStatus.OPTIMAL,
    "infeasible": SolverStatus.INFEASIBLE,
    "primal_infeasible": SolverStatus.INFEASIBLE,
    "primal infeasible": SolverStatus.INFEASIBLE,
    "primalinfeasible": SolverStatus.INFEASIBLE,
    "infeasible_problem_detected": SolverStatus.INFEASIBLE,
    "unbounded": SolverStatus.UNBOUNDED,
    "dual_infeasible": SolverStatus.UNBOUNDED,
    "dual infeasible": SolverStatus.UNBOUNDED,
    "dualinfeasible": SolverStatus.UNBOUNDED,
}


class SetResult(enum.Enum):
    """Outcome of a set computation (terminal set, tube) as users read it.

    ``SUSPECTED_*`` values come from floating-point evidence only; they are
    never reported as theorems.
    """

    CONVERGED = "converged"
    EMPTY = "empty"
    UNBOUNDED_MODE = "unbounded-mode"
    NOT_FINITELY_DETERMINED = "not-finitely-determined"
    SUSPECTED_NOT_FINITELY_DETERMINED = "suspected-not-finitely-determined"
    ITERATION_LIMIT = "iteration-limit"
    UNVERIFIED = "unverified"


class ClaimStatus(enum.StrEnum):
    """The status of a certificate's claim, as the certificate writes it.

    A :class:`enum.StrEnum`: each member equals, and serialises as, its value
    (``json.dumps(ClaimStatus.PROVED) == '"proved"'``).

    Examples
    --------
    >>> ClaimStatus.PROVED == "proved", ClaimStatus("failed") is ClaimStatus.FAILED
    (True, True)
    """

    PROVED = "proved"
    FAILED = "failed"
    INCONCLUSIVE = "inconclusive"


class LowLevelStatus(enum.StrEnum):
    """The outcome of one low-level solve; a member's position is its code in the compiled flow.

    Examples
    --------
    >>> [s.value for s in LowLevelStatus]
    ['optimal', 'infeasible', 'nonfinite', 'solver_error']
    >>> list(LowLevelStatus).index(LowLevelStatus.NONFINITE)
    2
    """

    OPTIMAL = "optimal"
    INFEASIBLE = "infeasible"
    NONFINITE = "nonfinite"
    SOLVER_ERROR = "solver_error"
