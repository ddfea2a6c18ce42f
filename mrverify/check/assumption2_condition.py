"""Checker: a certificate's stated Assumption 2 condition against the checker's own derivation.

The stated text is compared, never parsed (:mod:`mrverify.check.assumption2_derive`). Used by
the ``assumption_2`` and ``assumption_2_envelope`` checkers.
"""

from __future__ import annotations

from fractions import Fraction

from mrverify.check.assumption2_derive import Derived

__all__ = ["condition_problem"]


def _side(s) -> Fraction | None:
    return None if s is None else Fraction(s)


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
