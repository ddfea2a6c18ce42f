"""Checker: a certificate's stated Assumption 2 condition against the checker's own derivation.

The stated text is compared, never parsed (:mod:`mrverify.check.assumption2.derive`). Used by
the ``assumption_2`` and ``assumption_2_envelope`` checkers.
"""

from __future__ import annotations

from fractions import Fraction

from mrverify.check._exact import q
from mrverify.check.assumption2.derive import Derived, derive

__all__ = ["condition_problem", "derived_for"]


def _side(s) -> Fraction | None:
    return None if s is None else q(s, "condition.U")


def condition_problem(cond: dict, der: Derived) -> str | None:
    """None when ``cond`` (``evidence.condition``) states the checker's variables, U, rows and barriers."""
    if tuple(cond["variables"]) != der.names:
        return f"condition.variables {cond['variables']} differ from the design's {list(der.names)}"
    if [[_side(a), _side(b)] for a, b in cond["U"]] != [[der.u_lower, der.u_upper]]:
        return "condition.U differs from the design's U"
    rows = cond["rows"]
    if tuple(r["name"] for r in rows) != der.row_names:
        return "condition.rows name other rows than the design's"
    for r, a, psi in zip(rows, der.row_a, der.row_psi, strict=True):
        if r["a"] != [str(a)] or r["psi"] != str(psi):
            return f"condition.rows[{r['name']}] is not the row the design gives"
    if cond["h_e"] != str(der.h_e) or cond["h_x"] != (None if der.h_x is None else str(der.h_x)):
        return "condition.h_e or h_x differs from the design's"
    return None


def derived_for(claim: dict, design) -> tuple[tuple[bool, str] | None, Derived | None]:
    """The checker's derivation for a claim that states ``evidence.condition``.

    Returns ``(answer, None)`` when the answer is known at once (an inconclusive claim with
    no evidence, a missing condition, a design the checker cannot derive, a stated condition
    that is not the design's), else ``(None, derived)``.
    """
    status, ev = claim.get("status"), claim.get("evidence", {})
    if status == "inconclusive" and not ev:
        return (bool(claim.get("remaining")), "inconclusive with no evidence"), None
    if "condition" not in ev:
        return (False, f"a {status} claim needs evidence.condition"), None
    try:
        der = derive(design)
    except (ValueError, ZeroDivisionError, TypeError) as exc:
        return (False, f"the checker cannot re-derive the condition: {exc}"), None
    why = condition_problem(ev["condition"], der)
    if why:
        return (False, why), None
    return None, der
