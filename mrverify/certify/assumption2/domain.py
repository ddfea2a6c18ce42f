"""Does the Assumption 2 claim cover all of I, or only I within the verification domain D?

The bisection tree's root box bounds every kept ``x`` variable by D. The claim
"Assumption 2 holds on I ∩ D" is Assumption 2 itself (every z in I) when every
point of I already lies in D on the kept coordinates. Three cases, decided here
(:func:`decide_domain`) and re-decided by the checker on its own:

``not_needed``
    no ``x`` variable is kept: the rows and barriers do not depend on x, so D
    bounds nothing the proof uses.
``implied_by_S_x``
    ``{x : h_x(x) >= 0}`` lies in D on every kept ``x`` variable, proved exactly:
    ``h_x`` is a concave quadratic ``r - (x - c)' P (x - c)`` (P positive definite,
    found by exact rational LDL'), its sublevel set an ellipsoid whose extent
    along ``x_i`` is ``c_i ± sqrt(r (P^-1)_ii)``, compared with D's bounds in
    rationals (``(c_i - lo_i)^2 >= r (P^-1)_ii`` and ``c_i >= lo_i``, the same above).
``trusted``
    otherwise: the claim holds on I ∩ D, and "the closed loop keeps x in D" is
    listed as trusted (``reason`` says why the inclusion was not proved; for an
    affine ``h_x`` it is false, a half-space is unbounded).

This is only about where the pointwise condition is proved. That the closed loop
stays in ``S_x`` (Property 1) is Theorem 1's deduction from Assumption 2 (and the
trusted regularity), not something assumed or proved here.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import sympy

from mrverify.certify.assumption2.condition import Condition
from mrverify.exact import from_sympy, inverse_pd, is_pd, qs, to_sympy

__all__ = ["DomainFact", "decide_domain", "flows_use_dropped_x", "NOT_NEEDED", "IMPLIED", "TRUSTED"]

NOT_NEEDED, IMPLIED, TRUSTED = "not_needed", "implied_by_S_x", "trusted"


@dataclass(frozen=True)
class DomainFact:
    """The outcome of :func:`decide_domain` (``center``/``half_width_sq`` per ``needed`` name)."""

    holds: str
    needed: tuple[str, ...]
    reason: str
    r: Fraction | None = None
    center: tuple[Fraction, ...] = ()
    half_width_sq: tuple[Fraction, ...] = ()

    @property
    def proved(self) -> bool:
        return self.holds in (NOT_NEEDED, IMPLIED)

    def evidence(self) -> dict:
        out = {"holds": self.holds, "needed": list(self.needed), "reason": self.reason}
        if self.holds == IMPLIED:
            out.update(r=qs(self.r), center=[qs(c) for c in self.center],
                       half_width_sq=[qs(w) for w in self.half_width_sq])
        return out



def flows_use_dropped_x(cond: Condition) -> list[str]:
    """The dropped x variables the flows of the kept variables involve (sorted).

    The sampled-data margin bounds those flows over D, so for ``sampled_data`` D must
    also hold on these; :func:`decide_domain` alone covers the kept variables only.
    """
    kept = set(cond.names)
    used = set().union(*(cond.flow[n].free_symbols for n in cond.names if n in cond.flow))
    return sorted(s.name for s in used if s.name.startswith("x_") and s.name not in kept)


def decide_domain(cond: Condition) -> DomainFact:
    """Which of the three cases of the module docstring holds for ``cond`` (exact)."""
    needed = tuple(n for n in cond.names if n.startswith("x_"))
    if not needed:
        return DomainFact(NOT_NEEDED, needed, "no x variable is kept: the condition does not depend on x")
    if cond.h_x is None:
        return DomainFact(TRUSTED, needed, "the design has no h_x, so only D bounds " + ", ".join(needed))
    syms = sorted(cond.h_x.free_symbols, key=lambda s: s.name)
    if not syms:
        return DomainFact(TRUSTED, needed, "h_x is constant: S_x does not bound " + ", ".join(needed))
    try:
        poly = sympy.Poly(cond.h_x, *syms, domain="QQ")
    except sympy.PolynomialError:
        return DomainFact(TRUSTED, needed, "h_x is not a polynomial: the inclusion of S_x in D is not decided")
    if poly.total_degree() <= 1:
        return DomainFact(TRUSTED, needed, "h_x is affine: S_x is a half-space, unbounded in every "
                                           "coordinate it constrains, so it does not lie in D")
    if poly.total_degree() > 2:
        return DomainFact(TRUSTED, needed, "h_x has degree > 2: the inclusion of S_x in D is not decided")
    names = [s.name for s in syms]
    missing = [n for n in needed if n not in names]
    if missing:
        return DomainFact(TRUSTED, needed, "h_x does not involve " + ", ".join(missing)
                          + ", so S_x does not bound it")
    P = sympy.Matrix(len(syms), len(syms), lambda i, j: -sympy.diff(cond.h_x, syms[i], syms[j]) / 2)
    P_exact = [[from_sympy(P[i, j]) for j in range(P.cols)] for i in range(P.rows)]
    if not is_pd(P_exact):
        return DomainFact(TRUSTED, needed, "h_x is not a concave quadratic (-hessian/2 is not positive "
                                           "definite): the inclusion of S_x in D is not decided")
    at0 = dict.fromkeys(syms, 0)
    b = sympy.Matrix([sympy.diff(cond.h_x, s).xreplace(at0) for s in syms])
    Pi = sympy.Matrix([[to_sympy(v) for v in row] for row in inverse_pd(P_exact)])
    c = Pi * b / 2
    r = cond.h_x.xreplace(at0) + (b.T * Pi * b)[0, 0] / 4
    y = sympy.Matrix(syms) - c
    if sympy.expand(cond.h_x - (r - (y.T * P * y)[0, 0])) != 0:      # cannot happen; checked anyway
        return DomainFact(TRUSTED, needed, "h_x did not reduce to r - (x - c)' P (x - c)")
    if r < 0:
        return DomainFact(TRUSTED, needed, "S_x is empty (r < 0): nothing to decide")
    box = dict(zip(cond.names, zip(cond.lower, cond.upper, strict=True), strict=True))
    centre, wsq, outside = [], [], []
    for n in needed:
        i = names.index(n)
        ci, w2 = from_sympy(c[i]), from_sympy(r * Pi[i, i])
        lo, hi = box[n]
        if not (ci >= lo and (ci - lo) ** 2 >= w2 and hi >= ci and (hi - ci) ** 2 >= w2):
            outside.append(n)
        centre.append(ci)
        wsq.append(w2)
    if outside:
        return DomainFact(TRUSTED, needed, "S_x reaches beyond D on " + ", ".join(outside))
    return DomainFact(IMPLIED, needed, "h_x = r - (x - c)' P (x - c) with P positive definite; the ellipsoid "
                                       "S_x lies in D on " + ", ".join(needed),
                      r=from_sympy(r), center=tuple(centre), half_width_sq=tuple(wsq))
