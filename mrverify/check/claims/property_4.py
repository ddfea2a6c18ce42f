"""``property_4``: Delta_e(z) = 0 ∈ S_e for every z (the reset sets x_bar^+ = x^+).

Own check: h_e(0) >= 0, recomputed exactly from the design (1 for an ellipsoid);
the status combines it with the dependencies' (see :mod:`.derived`).
"""

from __future__ import annotations

from fractions import Fraction

from mrverify.check._exact import CheckFailure, fmt, q
from mrverify.check.claims.derived import recompute
from mrverify.check.verdict import Verdict

__all__ = ["verify"]


def h_e_at_zero(design) -> Fraction:
    spec = design.S_e
    if spec.kind == "ellipsoid":
        return Fraction(1)
    value = spec.h_e.subs({s: 0 for s in spec.h_e.free_symbols})
    if not value.is_Rational:            # sympy's own evaluation of the numbers; no simplify
        raise CheckFailure(f"h_e(0) = {str(value)[:60]} is not a rational number")
    return Fraction(int(value.p), int(value.q))


def verify(claim: dict, ctx) -> Verdict:
    try:
        h0 = h_e_at_zero(ctx.design)
        stated = claim["evidence"].get("h_e_at_zero")
        if stated is None or q(stated, "evidence.h_e_at_zero") != h0:
            raise CheckFailure(f"evidence.h_e_at_zero: expected {fmt(h0)} (h_e at e = 0)")
    except CheckFailure as exc:
        return Verdict(False, "inconclusive", str(exc), 0.0)
    v = recompute(claim, ctx, own=["proved" if h0 >= 0 else "failed"])
    if v.ok:
        return Verdict(True, v.status, f"h_e(0) = {fmt(h0)}; {v.message}", v.seconds)
    return v
