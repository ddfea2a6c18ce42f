"""The planner's side conditions that the certified runtime checks (``checked_at_run_time``).

A design with ``[runtime] monitor = true`` is run by the certified runtime
(:mod:`mrverify.runtime`), which checks every plan against the certified constraints before
applying it: the plan's tightened constraints and terminal set (the planner's problem and
the constraints it enforces) and its first state against the measured one (the reset). For
such a design each claim lists these items under ``checked_at_run_time`` instead of
``trusted`` (SPEC.md, "What is checked at run time"); for any other design they stay trusted.
The independent checker derives the same split from the design.
"""

from __future__ import annotations

from mrverify.certify.tube import PLANNER_ENFORCES

__all__ = ["PLANNER_ENFORCES", "PLANNER_PROBLEM", "RESET", "RUN_TIME_ITEMS", "split_run_time"]

PLANNER_PROBLEM = ("the planner's problem is the one stated: the tightened constraints of the tube "
                   "claim with the terminal set X_F of the certificate")
RESET = ("the planner resets its state to the measured state at every t_k "
         "(x_bar^+ = Δ(x^-) = x^+, paper eq. errorDynForCLF-CBF), so e^+ = 0")

#: The trusted items the certified runtime checks before applying each plan.
RUN_TIME_ITEMS = (PLANNER_ENFORCES, PLANNER_PROBLEM, RESET)


def split_run_time(claims: list[dict], design) -> None:
    """Move :data:`RUN_TIME_ITEMS` from ``trusted`` to ``checked_at_run_time`` in every claim
    (in place) when ``design`` declares the certified runtime; otherwise leave them trusted.

    Examples
    --------
    >>> class D:
    ...     runtime_monitor = True
    >>> c = {"trusted": ["a", RESET]}
    >>> split_run_time([c], D()); c["trusted"], c["checked_at_run_time"] == [RESET]
    (['a'], True)
    """
    if not getattr(design, "runtime_monitor", False):
        return
    for c in claims:
        moved = [t for t in c["trusted"] if t in RUN_TIME_ITEMS]
        if moved:
            c["trusted"] = [t for t in c["trusted"] if t not in RUN_TIME_ITEMS]
            c["checked_at_run_time"] = list(dict.fromkeys(moved))
