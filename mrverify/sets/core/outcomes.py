"""scipy's ``linprog`` outcomes by name, in one place (as cvxpy's ``settings.py`` names its own).

``scipy.optimize.linprog`` reports its outcome as an integer
``OptimizeResult.status``; the package compares it only with these names, and
maps it to the package's vocabulary with :func:`linprog_status`.
"""

from __future__ import annotations

from typing import Any

from mrverify.errors import SolverStatus

__all__ = ["LINPROG_OPTIMAL", "LINPROG_ITERATION_LIMIT", "LINPROG_INFEASIBLE",
           "LINPROG_UNBOUNDED", "LINPROG_NUMERICAL", "linprog_status"]

#: ``status`` codes of :func:`scipy.optimize.linprog` (its documentation, "Returns").
LINPROG_OPTIMAL = 0          # optimisation terminated successfully
LINPROG_ITERATION_LIMIT = 1  # iteration or time limit reached
LINPROG_INFEASIBLE = 2       # the problem appears to be infeasible
LINPROG_UNBOUNDED = 3        # the problem appears to be unbounded
LINPROG_NUMERICAL = 4        # numerical difficulties encountered

_MAP = {LINPROG_OPTIMAL: SolverStatus.OPTIMAL, LINPROG_INFEASIBLE: SolverStatus.INFEASIBLE,
        LINPROG_UNBOUNDED: SolverStatus.UNBOUNDED}


def linprog_status(res: Any) -> SolverStatus:
    """The :class:`~mrverify.errors.SolverStatus` of a ``linprog`` result (ERROR if undecided).

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> linprog_status(SimpleNamespace(status=LINPROG_INFEASIBLE)).value
    'infeasible'
    >>> linprog_status(SimpleNamespace(status=LINPROG_NUMERICAL)).value
    'error'
    """
    return _MAP.get(int(res.status), SolverStatus.ERROR)
