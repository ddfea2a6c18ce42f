"""``terminal_set_rpi``: A_K X_F ⊕ W ⊆ X_F for every A_K in ``data.A_K`` (center A~, radius R).

Per facet (H_i, h_i): mu >= 0 with H' mu = A~' H_i and nu >= 0 with G' nu = T_r' H_i
(exactly); then mu'h + pert_i + nu'g + H_i'p <= h_i (the ellipsoid form, W = T_r S_e + p:
w >= 0 with w^2 >= d' Q_e^{-1} d, d = T_r' H_i, in place of nu'g), where
pert_i = Σ_j (Σ_l |H_il| R_lj) M_j and M bounds |x_j| on X_F (a certified box).
``failed``: a refutation (no nonempty RPI set inside C). See SPEC.md.

The form follows the design's ``S_e_outer.kind`` (the ellipsoid form exactly for ``"exact"``),
never the evidence's keys: ``Q_e_inverse`` or a facet's ``w`` in the polytope form, or a facet's
``nu`` in the ellipsoid form, is a rejection naming the key.
"""

from __future__ import annotations

from fractions import Fraction

from mrverify.check._exact import (
    CheckFailure,
    dot,
    dual_value,
    fmt,
    matvec,
    q,
    short,
    transpose,
    verify_box,
)
from mrverify.check.claims._common import run
from mrverify.check.claims.refutation import verify_refutation
from mrverify.check.claims.tube import ellipsoid_form, form_problem, q_e_inverse
from mrverify.check.verdict import Verdict

__all__ = ["verify"]


def _proved(evidence: dict, ctx) -> str:
    d = ctx.data
    if d.XF_A is None:
        raise CheckFailure("data.X_F is null: there is no terminal set to be invariant")
    n, H, h = d.n, d.XF_A, d.XF_b
    M = verify_box(H, h, evidence.get("X_F_box"), n, "evidence.X_F_box")
    facets = evidence.get("facets")
    if not isinstance(facets, list) or len(facets) != len(H):
        raise CheckFailure(f"evidence.facets: expected one entry per row of X_F ({len(H)})")
    AcT, TrT, R = transpose(d.AK_center), transpose(d.reset_T), d.AK_radius
    form_problem(evidence, ctx, ("Q_e_inverse",), ())
    Pinv = q_e_inverse(evidence, ctx) if ellipsoid_form(ctx) else None
    least = None
    for i, (Hi, hi) in enumerate(zip(H, h, strict=True)):
        what = f"facet {i}"
        if not isinstance(facets[i], dict):
            raise CheckFailure(f"evidence.facets[{i}]: expected an object")
        wrong = "nu" if Pinv is not None else "w"
        if wrong in facets[i]:
            raise CheckFailure(f"evidence.facets[{i}].{wrong}: the design's S_e_outer.kind = "
                               f"{ctx.design.S_e_outer.kind!r} gives the "
                               f"{'ellipsoid' if Pinv is not None else 'polytope'} form, which has "
                               f"no {wrong}")
        mu_h = dual_value(H, h, [dot(r, Hi) for r in AcT], facets[i]["mu"], f"{what}.mu")
        dT = [dot(r, Hi) for r in TrT]
        if Pinv is not None:     # W = T_r S_e + p: h(T_r S_e, H_i) = sqrt(d' Q_e^-1 d) <= w
            if "w" not in facets[i]:
                raise CheckFailure(f"{what}: w is missing (the ellipsoid form)")
            nu_g = q(facets[i]["w"], f"{what}.w")
            quad = dot(dT, matvec(Pinv, dT))
            if nu_g < 0 or nu_g * nu_g < quad:
                raise CheckFailure(f"{what}: w = {fmt(nu_g)} is not an upper bound of "
                                   f"sqrt(d' Q_e^-1 d) = sqrt({fmt(quad)})")
        else:
            if "nu" not in facets[i]:
                raise CheckFailure(f"{what}: nu is missing")
            nu_g = dual_value(d.G, d.g, dT, facets[i]["nu"], f"{what}.nu")
        pert = Fraction(0)
        for j in range(n):
            coef = sum((abs(Hi[l_]) * R[l_][j] for l_ in range(n)), Fraction(0))
            if coef:
                if M[j] is None:
                    raise CheckFailure(f"{what}: X_F is not bounded along coordinate {j}, where "
                                       f"the enclosure radius enters")
                pert += coef * M[j]
        lhs = mu_h + pert + nu_g + dot(Hi, d.reset_p)
        if lhs > hi:
            raise CheckFailure(f"{what}: h(A_K X_F ⊕ W, H_i) <= {fmt(lhs)} is not <= h_i = {fmt(hi)}")
        least = hi - lhs if least is None else min(least, hi - lhs)
    return (f"{len(H)} facets invariant for every A_K in the enclosure; least slack "
            f"{short(least or 0, 3)}")


def _failed(evidence: dict, ctx) -> str:
    return verify_refutation(evidence, ctx)


def verify(claim: dict, ctx) -> Verdict:
    return run(claim, ctx, proved=_proved, failed=_failed)
