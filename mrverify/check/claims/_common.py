"""The status policy every claim verifier shares (SPEC.md, "Common rules of the checker")."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from mrverify.check._exact import CheckFailure, precision
from mrverify.check.verdict import Verdict

__all__ = ["run", "combine", "remaining_problem", "verdict_of"]

Check = Callable[[dict, Any], str]


def remaining_problem(claim: dict) -> None:
    """Check ``claim``'s ``remaining`` for its status (every claim kind); a
    :class:`CheckFailure` says what is wrong.

    ``inconclusive`` needs a non-empty text saying what is left; ``proved`` and ``failed``
    need null (SPEC.md, "Claims").
    """
    status, remaining = claim.get("status"), claim.get("remaining")
    if status == "inconclusive":
        if not remaining:
            raise CheckFailure("inconclusive without a 'remaining' statement", key="remaining")
    elif remaining is not None:
        raise CheckFailure(f"'remaining' must be null for a {status} claim", key="remaining")


def verdict_of(check: Callable[..., str], claim: dict, ctx: Any,
               malformed: tuple[type[BaseException], ...]) -> Verdict:
    """The Verdict of ``check(claim, design, workers=, dask=) -> message``.

    For the claims whose checkers take the whole claim and the design (``assumption_2`` and
    its kin): a :class:`CheckFailure` is a rejection, and so is an exception of ``malformed``
    (evidence of the wrong shape), not an internal error. A CheckFailure with no ``key`` (a
    rational :func:`~mrverify.check._exact.q` cannot read) is left to the dispatcher, which
    reports it as malformed evidence.
    """
    start = time.perf_counter()
    try:
        msg = check(claim, ctx.design, workers=int(getattr(ctx, "workers", 1) or 1),
                    dask=getattr(ctx, "dask", None))
    except CheckFailure as exc:
        if exc.key is None:
            raise
        exc.claim = claim.get("id")
        return Verdict(False, "inconclusive", str(exc), time.perf_counter() - start)
    except malformed as exc:
        return Verdict(False, "inconclusive", f"malformed evidence: {type(exc).__name__}: {exc}",
                       time.perf_counter() - start)
    return Verdict(True, claim.get("status", "inconclusive"), msg, time.perf_counter() - start)


def run(claim: dict, ctx: Any, *, proved: Check | None = None, failed: Check | None = None,
        inconclusive: Check | None = None) -> Verdict:
    """Verify ``claim`` with the check of its stated status; a CheckFailure becomes a rejection.

    ``proved`` / ``failed`` receive the evidence and return a one-line message; a status with
    no check is never accepted (the ``remaining`` rule is :func:`remaining_problem`'s, applied
    to every claim before its verifier runs).
    """
    start = time.perf_counter()
    status = claim["status"]
    try:
        with precision():
            if status == "inconclusive":
                message = (inconclusive(claim["evidence"], ctx) if inconclusive
                           else f"not proved: {claim['remaining']}")
            else:
                check = proved if status == "proved" else failed
                if check is None:
                    raise CheckFailure(f"status '{status}' is never accepted for this claim")
                message = check(claim["evidence"], ctx)
    except CheckFailure as exc:
        exc.claim = claim.get("id")
        return Verdict(False, "inconclusive", str(exc), time.perf_counter() - start)
    return Verdict(True, status, message, time.perf_counter() - start)


def combine(statuses: list[str]) -> str:
    """proved iff all proved; failed if one failed; else inconclusive.

    Examples
    --------
    >>> combine(["proved", "inconclusive"]), combine(["failed", "inconclusive"]), combine([])
    ('inconclusive', 'failed', 'proved')
    """
    if all(s == "proved" for s in statuses):
        return "proved"
    return "failed" if "failed" in statuses else "inconclusive"
