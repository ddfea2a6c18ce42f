"""Refutations of a terminal set (SPEC.md, "Refutations"): ``mode``, ``width``, ``point``."""

from __future__ import annotations

from fractions import Fraction

from mrverify.check._exact import (
    CheckFailure,
    arb_matrix,
    column,
    dot,
    entries,
    fmt,
    in_polytope,
    lower,
    q,
    qmat,
    qvec,
    to_arb,
    upper,
    verify_bound,
    verify_box,
)

__all__ = ["verify_refutation"]

#: Longest horizon a width refutation may ask the checker to propagate.
MAX_K = 5000


def _point_in_S_bar(ctx, w, what: str) -> None:
    i = in_polytope(ctx.data.G, ctx.data.g, w)
    if i is not None:
        raise CheckFailure(f"{what}: not in S_e_bar (row {i} violated)")


def _mode(ref: dict, ctx) -> str:
    d = ctx.data
    n = d.n
    F, f = d.C
    ell = qvec(ref["l"], "refutation.l", n)
    lam = q(ref["lambda"], "refutation.lambda")
    if lam < 1:
        raise CheckFailure(f"refutation.lambda = {fmt(lam)} < 1")
    M = verify_box(F, f, ref["C_box"], n, "refutation.C_box", complete=True)
    wp = qvec(ref["w_plus"], "refutation.w_plus", n)
    wm = qvec(ref["w_minus"], "refutation.w_minus", n)
    _point_in_S_bar(ctx, wp, "refutation.w_plus")
    _point_in_S_bar(ctx, wm, "refutation.w_minus")
    eps = entries(ctx.A_K.transpose() * column(ell) - column(tuple(lam * t for t in ell)))
    eta = to_arb(0)
    for e, Mi in zip(eps, M, strict=True):
        eta += abs(e) * to_arb(Mi)
    Trl = tuple(sum((ell[i] * d.reset_T[i][j] for i in range(n)), Fraction(0)) for j in range(n))
    width = dot(Trl, [a - b for a, b in zip(wp, wm, strict=True)])
    if not width > 2 * upper(eta):
        raise CheckFailure(f"refutation (mode): width of W along l {float(width):.6g} is not above "
                           f"2 eta = {float(2 * upper(eta)):.6g}")
    return (f"no RPI set in C: mode lambda = {fmt(lam)}, W moves l'x by {float(width):.4g} > "
            f"2 eta = {float(2 * upper(eta)):.3g}")


def _width(ref: dict, ctx) -> str:
    d = ctx.data
    n = d.n
    F, f = d.C
    c = qvec(ref["c"], "refutation.c", n)
    k = ref["k"]
    if k > MAX_K:
        raise CheckFailure(f"refutation.k = {k} exceeds {MAX_K}")
    up = verify_bound(F, f, c, ref["C_upper"], "refutation.C_upper")
    lo = verify_bound(F, f, [-t for t in c], ref["C_lower"], "refutation.C_lower")
    ep = qmat(ref["e_plus"], "refutation.e_plus", (k, n))
    em = qmat(ref["e_minus"], "refutation.e_minus", (k, n))
    for j in range(k):
        _point_in_S_bar(ctx, ep[j], f"refutation.e_plus[{j}]")
        _point_in_S_bar(ctx, em[j], f"refutation.e_minus[{j}]")
    powers = ctx.A_K_powers(k - 1)
    Tr = arb_matrix(d.reset_T)
    cc = column(c)
    total = to_arb(0)
    for j in range(k):
        delta = column(tuple(a - b for a, b in zip(ep[j], em[j], strict=True)))
        total += entries(cc.transpose() * powers[j] * Tr * delta)[0]
    if not lower(total) > up + lo:
        raise CheckFailure(f"refutation (width): E_{k} width along c >= {float(lower(total)):.6g} "
                           f"is not above the width of C, {float(up + lo):.6g}")
    return (f"no RPI set in C: E_{k} is wider along c ({float(lower(total)):.4g}) than C "
            f"({float(up + lo):.4g})")


def _point(ref: dict, ctx) -> str:
    d = ctx.data
    if d.XF_A is None:
        raise CheckFailure("refutation (point): there is no X_F")
    x = qvec(ref["x"], "refutation.x", d.n)
    i = in_polytope(d.XF_A, d.XF_b, x)
    if i is not None:
        raise CheckFailure(f"refutation.x: not in X_F (row {i} violated)")
    ref_row = ref["violates"]
    if ref_row["set"] == "X_F":
        raise CheckFailure("refutation.violates: must name a row of X or V")
    a, b = ctx.row(ref_row, "refutation.violates")
    if not dot(a, x) > b:
        raise CheckFailure(f"refutation.x satisfies {ref_row['set']}[{ref_row['row']}]")
    return f"a point of X_F violates {ref_row['set']}[{ref_row['row']}]"


def verify_refutation(evidence: dict, ctx, *, allow_point: bool) -> str:
    ref = evidence.get("refutation")
    if not isinstance(ref, dict):
        raise CheckFailure("a 'failed' claim needs evidence.refutation")
    kind = ref.get("kind")
    if kind in ("mode", "width") and ctx.data.XF_A is not None:
        raise CheckFailure(f"a '{kind}' refutation shows that no nonempty RPI set lies in C; it "
                           "refutes the existence of a terminal set, so data.X_F must be null")
    if kind in ("mode", "width") and getattr(ctx.design.S_e_outer, "kind", None) == "exact":
        raise CheckFailure(f"a '{kind}' refutation takes its points in S_e_bar, but with "
                           "S_e_outer.kind = \"exact\" the disturbance is W = T_r S_e + p")
    if kind == "mode":
        return _mode(ref, ctx)
    if kind == "width":
        return _width(ref, ctx)
    if kind == "point" and allow_point:
        return _point(ref, ctx)
    raise CheckFailure(f"refutation kind {kind!r} is not accepted here")
