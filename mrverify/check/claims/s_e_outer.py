"""``S_e_outer``: the ellipsoid S_e = {e'Q_e e <= 1} lies in S_e_bar = {G e <= g}.

Per facet: h(S_e, g_i) = sqrt(g_i' Q_e^{-1} g_i) <= b_i, checked as b_i >= 0 and
g_i' Q_e^{-1} g_i <= b_i^2 in rationals, with Q_e^{-1} from the evidence and
Q_e Q_e^{-1} = I verified exactly.

``failed`` only for ``S_e_outer.kind = "given"``, where the design file gives the polytope
itself (its rows derived by the checker): a given S_e_bar may well cut S_e. For ``box``,
``exact`` and ``polytope`` the design defines S_e_bar as a set containing S_e (a bounding box, or
supporting half-spaces), and the stated rows are checked to contain S_e when ``data`` is compared
(:func:`mrverify.check.design_data.outer_containment_problem`): the claim cannot fail.
"""

from __future__ import annotations

from mrverify.check._exact import CheckFailure, dot, fmt, matvec
from mrverify.check.claims._common import run
from mrverify.check.claims.tube import q_e_inverse
from mrverify.check.verdict import Verdict

__all__ = ["verify"]


def _inverse(evidence: dict, ctx) -> tuple:
    return q_e_inverse(evidence, ctx,
                       no_ellipsoid="S_e is given by an expression: only 'inconclusive' is accepted here",
                       missing="evidence.Q_e_inverse is missing")


def _facet_ok(P, a, b) -> bool:
    return b >= 0 and dot(a, matvec(P, a)) <= b * b


def _proved(evidence: dict, ctx) -> str:
    P = _inverse(evidence, ctx)
    d = ctx.data
    for i, (a, b) in enumerate(zip(d.G, d.g, strict=True)):
        if not _facet_ok(P, a, b):
            raise CheckFailure(f"facet {i}: g'Q_e^-1 g = {fmt(dot(a, matvec(P, a)))} exceeds "
                               f"b^2 = {fmt(b * b)} (or b < 0)")
    return f"{len(d.g)} facets: g_i' Q_e^-1 g_i <= b_i^2 exactly"


def _failed(evidence: dict, ctx) -> str:
    kind = ctx.design.S_e_outer.kind
    if kind != "given":
        raise CheckFailure(f"S_e_outer.kind = {kind!r} defines S_e_bar as a set containing S_e "
                           "(the stated rows must contain it, data.S_e_outer): 'failed' is never "
                           "accepted for this kind")
    P = _inverse(evidence, ctx)
    d = ctx.data
    i = evidence.get("failing_facet")
    if not isinstance(i, int) or not 0 <= i < len(d.g):
        raise CheckFailure(f"evidence.failing_facet: expected a facet index < {len(d.g)}")
    if _facet_ok(P, d.G[i], d.g[i]):
        raise CheckFailure(f"facet {i} does contain S_e: the refutation does not hold")
    return f"facet {i} cuts S_e: g'Q_e^-1 g = {fmt(dot(d.G[i], matvec(P, d.G[i])))} > b^2"


def verify(claim: dict, ctx) -> Verdict:
    return run(claim, ctx, proved=_proved, failed=_failed)
