"""Derived claims (``property_3``, ``theorem_1``, ``theorem_1_sampled_data``).

The status is recomputed from the claim's dependencies taken transitively:
proved iff all are proved, failed if one failed, else inconclusive; it must equal
the stated status. Evidence is ``{}``. Its ``trusted`` list must contain every
item its dependencies (transitively) list, and every item of the checker's own lists of
those claims (:mod:`.caveats`, applied by :mod:`mrverify.check.verify`): a derived claim
cannot rest on less than its hypotheses do (``x stays in D``, for example, reaches theorem_1),
except where the theorem proves the item itself: ``x stays in D`` for ``theorem_1`` and
``theorem_1_sampled_data`` when one planner period's reach lies strictly inside D
(:func:`.caveats.stays_in_d_proved`).
"""

from __future__ import annotations

import time

from mrverify.check.claims._common import combine
from mrverify.check.claims.caveats import STAYS_IN_D, THEOREMS, stays_in_d_proved
from mrverify.check.verdict import Verdict

__all__ = ["verify", "closure"]


def closure(cid: str, claims: dict) -> list[str]:
    """Every claim ``cid`` rests on, transitively (the graph is acyclic by then)."""
    seen: list[str] = []
    stack = list(claims[cid]["depends_on"])
    while stack:
        c = stack.pop()
        if c not in seen:
            seen.append(c)
            stack.extend(claims[c]["depends_on"])
    return sorted(seen)


def recompute(claim: dict, ctx, own: list[str] | None = None) -> Verdict:
    start = time.perf_counter()
    deps = closure(claim["id"], ctx.claims)
    statuses = [ctx.claims[c]["status"] for c in deps] + (own or [])
    expected = combine(statuses)
    stated = claim["status"]
    waiting = [c for c in deps if ctx.claims[c]["status"] != "proved"]
    if stated != expected:
        return Verdict(False, expected, f"stated '{stated}' but its dependencies give "
                       f"'{expected}' (not proved: {', '.join(waiting) or 'none'})",
                       time.perf_counter() - start)
    refuted = [c for c in deps if ctx.claims[c]["status"] == "failed"]
    if expected == "proved":
        text = f"follows from {len(deps)} proved claim{'s' if len(deps) != 1 else ''}"
    elif expected == "failed":
        text = f"failed: refuted hypotheses: {', '.join(refuted)}"
        if set(waiting) - set(refuted):
            text += f"; also not proved: {', '.join(c for c in waiting if c not in refuted)}"
    else:
        text = f"inconclusive: not proved: {', '.join(waiting)}"
    return Verdict(True, expected, text, time.perf_counter() - start)


def verify(claim: dict, ctx) -> Verdict:
    start = time.perf_counter()
    deps = closure(claim["id"], ctx.claims)
    have = set(claim.get("trusted", []))
    if claim["id"] in THEOREMS and stays_in_d_proved(ctx):
        have.add(STAYS_IN_D)        # Theorem 1 keeps x in D: proved, not inherited (caveats.py)
    dropped = list(dict.fromkeys(t for c in deps for t in ctx.claims[c].get("trusted", [])
                                 if t not in have))
    if dropped:
        return Verdict(False, "inconclusive", f"trusted: omits {dropped[0]!r}"
                       + (f" and {len(dropped) - 1} more" if len(dropped) > 1 else "")
                       + " (listed by the claims it rests on)",
                       time.perf_counter() - start)
    return recompute(claim, ctx)
