"""Checker: a certificate's stated Assumption 2 condition against the checker's own derivation.

The stated text is compared, never parsed (:mod:`mrverify.check.assumption2.derive`). Used by
the ``assumption_2`` and ``assumption_2_envelope`` checkers.
"""

from __future__ import annotations

from fractions import Fraction

from mrverify.check._exact import CheckFailure, q, within
from mrverify.check.assumption2.derive import Derived, derive

__all__ = ["condition_problem", "derived_for"]


def _side(s) -> Fraction | None:
    return None if s is None else q(s, "condition.U")


def condition_problem(cond: dict, der: Derived) -> None:
    """Check that ``cond`` (``evidence.condition``) states the checker's variables, U, rows and
    barriers; a :class:`CheckFailure` names what differs."""
    if tuple(cond["variables"]) != der.names:
        raise CheckFailure(f"condition.variables {cond['variables']} differ from the design's {list(der.names)}",
                           key="condition.variables")
    if [[_side(a), _side(b)] for a, b in cond["U"]] != [[der.u_lower, der.u_upper]]:
        raise CheckFailure("condition.U differs from the design's U", key="condition.U")
    rows = cond["rows"]
    if tuple(r["name"] for r in rows) != der.row_names:
        raise CheckFailure("condition.rows name other rows than the design's", key="condition.rows")
    for r, a, psi in zip(rows, der.row_a, der.row_psi, strict=True):
        if r["a"] != [str(a)] or r["psi"] != str(psi):
            raise CheckFailure(f"condition.rows[{r['name']}] is not the row the design gives",
                               key=f"condition.rows[{r['name']}]")
    if cond["h_e"] != str(der.h_e) or cond["h_x"] != (None if der.h_x is None else str(der.h_x)):
        raise CheckFailure("condition.h_e or h_x differs from the design's", key="condition.h_e")


def derived_for(claim: dict, design) -> tuple[str | None, Derived | None]:
    """The checker's derivation for a claim that states ``evidence.condition``.

    Returns ``(message, None)`` when the claim is accepted at once (an inconclusive claim with
    no evidence), else ``(None, derived)``; a :class:`CheckFailure` when it is rejected at once
    (a missing condition, a design the checker cannot derive, a stated condition that is not
    the design's).
    """
    status, ev = claim.get("status"), claim.get("evidence", {})
    if status == "inconclusive" and not ev:
        if not claim.get("remaining"):
            raise CheckFailure("inconclusive with no evidence", key="remaining")
        return "inconclusive with no evidence", None
    if "condition" not in ev:
        raise CheckFailure(f"a {status} claim needs evidence.condition", key="evidence.condition")
    try:
        der = derive(design)
    except (ValueError, ZeroDivisionError, TypeError) as exc:
        raise CheckFailure(f"the checker cannot re-derive the condition: {exc}", key="design") from None
    with within(key="evidence"):
        condition_problem(ev["condition"], der)
    return None, der
