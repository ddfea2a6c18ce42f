"""Checker: does I lie in the verification domain D on the kept x variables?

The checker's own decision, from its own derivation (:mod:`.derive`),
sharing nothing with the generator. The bisection tree covers I ∩ D; it is all
of I when

* no ``x`` variable is kept (``not_needed``), or
* ``h_x = r - (x - c)' P (x - c)`` exactly, with P positive definite (exact
  rational LDL'), involves every kept ``x`` variable, and the ellipsoid's extent
  ``c_i ± sqrt(r (P^-1)_ii)`` lies within D's bounds, compared in rationals
  (``implied_by_S_x``).

Otherwise the claim rests on "the closed loop keeps x in D", which its
``trusted`` list must then say (:data:`STAYS_PHRASE`).
"""

from __future__ import annotations

from fractions import Fraction

import sympy

from mrverify.check._exact import CheckFailure, q

__all__ = ["STAYS_PHRASE", "decide", "check_domain", "domain_proved"]

#: The words a trusted item must contain when D is not proved to hold on I.
STAYS_PHRASE = "keeps x in the verification domain D"


def _fr(value) -> Fraction:
    value = sympy.Rational(value)
    return Fraction(int(value.p), int(value.q))


def _q(s: str) -> Fraction:
    return q(s, "domain")


def _ldl_positive(P: list[list[Fraction]]) -> bool:
    n = len(P)
    M = [row[:] for row in P]
    for k in range(n):
        if M[k][k] <= 0:
            return False
        for i in range(k + 1, n):
            m = M[i][k] / M[k][k]
            for j in range(k, n):
                M[i][j] -= m * M[k][j]
    return True


def decide(der) -> tuple[str, dict]:
    """``(holds, data)``: ``"not_needed"``, ``"implied_by_S_x"`` (data: r, center, half_width_sq
    per needed name) or ``"trusted"`` (data: ``{"why": ...}``)."""
    needed = [n for n in der.names if n.startswith("x_")]
    if not needed:
        return "not_needed", {}
    if der.h_x is None:
        return "trusted", {"why": "no h_x"}
    syms = sorted(der.h_x.free_symbols, key=lambda s: s.name)
    if not syms:
        return "trusted", {"why": "h_x is constant"}
    try:
        poly = sympy.Poly(der.h_x, *syms, domain="QQ")
    except sympy.PolynomialError:
        return "trusted", {"why": "h_x is not a polynomial"}
    if poly.total_degree() != 2:
        return "trusted", {"why": "h_x is not quadratic"}
    names = [s.name for s in syms]
    if any(n not in names for n in needed):
        return "trusted", {"why": "h_x does not involve every kept x variable"}
    k = len(syms)
    P = sympy.Matrix(k, k, lambda i, j: -sympy.diff(der.h_x, syms[i], syms[j]) / 2)
    if not _ldl_positive([[_fr(P[i, j]) for j in range(k)] for i in range(k)]):
        return "trusted", {"why": "-hessian(h_x)/2 is not positive definite"}
    zero = dict.fromkeys(syms, 0)
    grad0 = sympy.Matrix([sympy.diff(der.h_x, s).xreplace(zero) for s in syms])
    Pinv = P.inv()
    c = Pinv * grad0 / 2
    r = der.h_x.xreplace(zero) + (grad0.T * Pinv * grad0)[0, 0] / 4
    dev = sympy.Matrix(syms) - c
    if sympy.expand(der.h_x - r + (dev.T * P * dev)[0, 0]) != 0 or r < 0:
        return "trusted", {"why": "h_x is not r - (x - c)' P (x - c) with r >= 0"}
    bounds = dict(zip(der.names, zip(der.lower, der.upper, strict=True), strict=True))
    centre, wsq = [], []
    for n in needed:
        i = names.index(n)
        ci, w2 = _fr(c[i]), _fr(r * Pinv[i, i])
        lo, hi = bounds[n]
        if not (lo <= ci <= hi and (ci - lo) ** 2 >= w2 and (hi - ci) ** 2 >= w2):
            return "trusted", {"why": f"S_x reaches beyond D on {n}"}
        centre.append(ci)
        wsq.append(w2)
    return "implied_by_S_x", {"r": _fr(r), "center": centre, "half_width_sq": wsq}


def check_domain(claim: dict, der, *, flows: bool = False) -> bool:
    """``proved`` for the claim's ``evidence.domain`` and its ``trusted`` list; a problem is a
    :class:`CheckFailure`.

    ``proved`` is True when the checker itself proved that I lies in D on the kept
    x variables (from its own decision; a claim with no ``evidence.domain``, such as
    ``sampled_data`` on the same root box, is judged by that decision alone). A
    ``domain`` that says more than the checker proves is a problem;
    one that says ``trusted`` where the checker could prove more is accepted (it
    claims less). Unless the status is ``failed`` (a counterexample in I ∩ D is one
    in I), a claim without a proved domain must list :data:`STAYS_PHRASE` as trusted.
    With ``flows`` (``sampled_data``, whose margin bounds the kept variables' flows over D),
    an x variable those flows use that is not kept makes D trusted as well.
    """
    proved, failure = _judged(claim, der, flows)
    if failure is not None:
        raise failure
    return proved


def domain_proved(claim: dict, der, *, flows: bool = False) -> bool:
    """The ``proved`` of :func:`check_domain`, also where it rejects the claim (for the caveats)."""
    return _judged(claim, der, flows)[0]


def _judged(claim: dict, der, flows: bool) -> tuple[bool, CheckFailure | None]:
    """``(proved, the rejection or None)`` of :func:`check_domain`."""
    holds, data = decide(der)
    if flows and holds != "trusted":      # sampled_data bounds the kept variables' flows over D too
        kept = set(der.names)
        extra = sorted({s.name for n in der.names if n in der.flow for s in der.flow[n].free_symbols
                        if s.name.startswith("x_") and s.name not in kept})
        if extra:
            holds, data = "trusted", {"why": "the flows use the range in D of " + ", ".join(extra)}
    proved = holds != "trusted"
    stated = claim.get("evidence", {}).get("domain")
    needed = [n for n in der.names if n.startswith("x_")]
    if stated is not None:
        if stated["needed"] != needed:
            return proved, CheckFailure(f"domain.needed {stated['needed']} differs from the kept x variables "
                                        f"{needed}", key="evidence.domain.needed")
        if stated["holds"] != "trusted" and stated["holds"] != holds:
            return proved, CheckFailure(f"domain.holds is '{stated['holds']}' but the checker finds '{holds}'"
                                        + (f" ({data['why']})" if "why" in data else ""),
                                        key="evidence.domain.holds")
        if stated["holds"] == "implied_by_S_x":
            given = (_q(stated["r"]), [_q(s) for s in stated["center"]], [_q(s) for s in stated["half_width_sq"]])
            if given != (data["r"], data["center"], data["half_width_sq"]):
                return proved, CheckFailure("domain: r, center or half_width_sq is not the checker's (exact)",
                                            key="evidence.domain")
        proved = proved and stated["holds"] != "trusted"
    listed = any(STAYS_PHRASE in str(t) for t in claim.get("trusted", []))
    if claim.get("status") != "failed" and not proved and not listed:
        return proved, CheckFailure(f"I is not proved to lie in D ({data.get('why', 'evidence.domain says trusted')}), "
                                    f"so 'trusted' must list that the closed loop {STAYS_PHRASE}", key="trusted")
    return proved, None
