"""Claims on the error set: ``S_e_outer`` (S_e ⊆ S_e_bar) and ``property_4`` (Δ_e maps into S_e).

S_e = {e : e' Q_e e <= 1}. A half-space ``a'e <= b`` contains it iff ``b >= 0`` and
``a' Q_e^{-1} a <= b^2`` (the support of S_e along ``a`` is ``sqrt(a' Q_e^{-1} a)``),
decided in rationals. When a facet fails, the point ``e* = Q_e^{-1} a / sqrt(a'Q_e^{-1}a)``
of S_e violates it; a rational point just inside S_e near ``e*`` is the counterexample.
``failed`` only for ``S_e_outer.kind = "given"`` (the design's own polytope); for ``box``,
``polytope`` and ``exact`` the design's S_e_bar contains S_e by definition (SPEC.md).
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any

import numpy as np
import sympy

from mrverify.certify.exact import design_array
from mrverify.certify.model import exact_expr
from mrverify.certify.record import claim
from mrverify.errors import ClaimStatus
from mrverify.exact import dot, from_sympy, inverse, qs

__all__ = ["exact_Q_e", "claim_property_4", "claim_S_e_outer"]


def exact_Q_e(design: Any) -> list | None:
    """The error ellipsoid's exact Q_e from the file's numbers (None when S_e is an expression):
    ``diag(1/a_i^2)`` for ``semi_axes`` a, else the matrix ``Q`` as written."""
    spec = design.S_e
    if spec.kind != "ellipsoid":
        return None
    exact = getattr(design, "exact", None) or {}
    axes = exact.get("sets.S_e.ellipsoid.semi_axes")
    n = len(design.states)
    if axes is not None:
        return [[Fraction(1) / Fraction(axes[i]) ** 2 if i == j else Fraction(0) for j in range(n)]
                for i in range(n)]
    return design_array(design, "sets.S_e.ellipsoid.Q", np.asarray(spec.Q_e, dtype=float))


def claim_S_e_outer(ctx: Any) -> dict:
    """``S_e ⊆ S_e_bar`` per facet, exactly."""
    words = "the error set S_e is contained in the polytope S_e_bar"
    symbols = "S_e = {e : e' Q_e e <= 1} ⊆ S_e_bar = {e : G e <= g}"
    Q, S_bar = ctx.Q_e, ctx.S_bar
    if Q is None:
        return claim("S_e_outer", words=words, symbols=symbols, status=ClaimStatus.INCONCLUSIVE,
                     method="none (S_e is given by an expression)",
                     remaining="S_e is given by an expression h_e; the containment of "
                               "{h_e >= 0} in S_e_bar needs the Assumption 2 methods (sums of "
                               "squares or branch and bound)")
    Qinv = inverse(Q)
    bad = None
    for i, (a, b) in enumerate(zip(S_bar.H, S_bar.b, strict=True)):
        lhs = dot(a, [dot(row, a) for row in Qinv])
        if not (b >= 0 and lhs <= b * b):
            bad = i
            break
    ev = {"Q_e_inverse": [[qs(v) for v in r] for r in Qinv]}
    if bad is None:
        return claim("S_e_outer", words=words, symbols=symbols, status=ClaimStatus.PROVED,
                     method="exact ellipsoid-in-half-space test g_i' Q_e^{-1} g_i <= g_i^2, "
                            "g_i >= 0 per facet", evidence=ev)
    kind = getattr(getattr(getattr(ctx, "design", None), "S_e_outer", None), "kind", None)
    if kind in ("box", "polytope", "exact"):
        # box / polytope / exact define S_e_bar as a set containing S_e: rows that cut S_e are
        # not the design's (the checker rejects them, data.S_e_outer), never a refutation
        return claim("S_e_outer", words=words, symbols=symbols, status=ClaimStatus.INCONCLUSIVE,
                     method="exact ellipsoid-in-half-space test per facet", evidence=ev,
                     remaining=f"row {bad} of the computed S_e_bar (S_e_outer.kind = {kind!r}) "
                               "does not contain S_e exactly: the outward rounding of the outer "
                               "bound fell short, so these rows are not the design's")
    ev["failing_facet"] = bad
    return claim("S_e_outer", words=words, symbols=symbols, status=ClaimStatus.FAILED,
                 method=f"facet {bad} of S_e_bar cuts S_e: g' Q_e^{{-1}} g > b^2 or b < 0",
                 evidence=ev)


def claim_property_4(ctx: Any) -> dict:
    """Δ_e = 0 (x_bar^+ = x^+): the error after a reset is 0, so 0 ∈ S_e must hold."""
    words = "high level tracking: the error reset Δ_e maps into S_e"
    symbols = "Δ_e(z) = 0 ∈ S_e for every z  ⇔  h_e(0) >= 0"
    kw = {"words": words, "symbols": symbols, "depends_on": ["assumption_1"],
          "method": "exact evaluation of h_e at e = 0",
          "trusted": ["the planner resets its state to the measured state at every t_k "
                      "(x_bar^+ = Δ(x^-) = x^+, paper eq. errorDynForCLF-CBF), so e^+ = 0"]}
    h = exact_expr(ctx.design.S_e.h_e)
    val = sympy.simplify(h.subs({s: 0 for s in h.free_symbols}))
    if not val.is_Rational:
        return claim("property_4", status=ClaimStatus.INCONCLUSIVE, **kw,
                     remaining=f"h_e(0) = {val} is not a rational number; decide its sign")
    v = from_sympy(val)
    return claim("property_4", status=ClaimStatus.PROVED if v >= 0 else ClaimStatus.FAILED,
                 evidence={"h_e_at_zero": qs(v)}, **kw)
