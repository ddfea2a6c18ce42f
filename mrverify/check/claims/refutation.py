"""Refutations of a terminal set (SPEC.md, "Refutations"): ``mode``, ``width``, ``point``.

A ``mode`` or ``width`` refutation shows that no nonempty RPI set lies in C for the design's
W = T_r S_e_bar + p (``exact``: T_r S_e + p). Its points must lie in a set R contained in every
S_e_bar the design can mean, whatever rows the certificate states (SPEC.md, "Refutations"):

- ``given``: the design's own rows (derived): R = S_e_bar, G e <= g;
- ``box``: the design's S_e_bar is a box containing S_e, so it contains S_e's tight bounding box:
  R = {e : e_i^2 <= (Q_e^{-1})_ii, i = 1..n};
- ``polytope``, ``exact``: R = S_e = {e : e' Q_e e <= 1}.

Every point is also checked to lie in the stated S_e_bar (G e <= g). With Q_e null (S_e given by
an expression), only ``given`` admits such a refutation. The refutations use the design's K:
with a stated K (``planner.K.lqr``, computed in floating point) none is accepted, since a
refutation for the stated gain refutes nothing of the design. ``point`` refutes the stated X_F
only and is never accepted as a refutation (``assumption_3``: inconclusive).
"""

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
    matvec,
    q,
    qmat,
    qvec,
    short,
    to_arb,
    upper,
    verify_bound,
    verify_box,
)
from mrverify.check.design_data import q_e_inverse_exact

__all__ = ["verify_refutation", "point_outside_C"]

#: Longest horizon a width refutation may ask the checker to propagate.
MAX_K = 5000


def _point_in_S_bar(ctx, w, what: str) -> None:
    """``w`` lies in the set R of the design's S_e_outer kind (module docstring), exactly."""
    i = in_polytope(ctx.data.G, ctx.data.g, w)
    if i is not None:
        raise CheckFailure(f"{what}: not in S_e_bar (row {i} violated)")
    kind = ctx.design.S_e_outer.kind
    if kind == "given":
        return
    d = ctx.data
    if d.Q_e is None:      # unreachable: _region rejects first
        raise CheckFailure(f"{what}: S_e is given by an expression")
    if kind == "box":
        P = _q_e_inverse(ctx)
        for j, x in enumerate(w):
            if x * x > P[j][j]:
                raise CheckFailure(f"{what}: coordinate {j} is outside the tight bounding box of "
                                   f"S_e (e_j^2 = {short(x * x)} > (Q_e^-1)_jj = {short(P[j][j])})")
        return
    quad = dot(w, matvec(d.Q_e, w))
    if quad > 1:
        raise CheckFailure(f"{what}: not in S_e (e' Q_e e = {short(quad)} > 1)")


def _q_e_inverse(ctx) -> tuple:
    return q_e_inverse_exact(ctx.data.Q_e)


def _region(ctx, kind: str) -> None:
    """Reject a mode/width refutation the design cannot support (SPEC.md, "Refutations")."""
    if ctx.data.XF_A is not None:
        raise CheckFailure(f"a '{kind}' refutation shows that no nonempty RPI set lies in C; it "
                           "refutes the existence of a terminal set, so data.X_F must be null")
    if "planner.K.gain" not in ctx.design.exact:
        raise CheckFailure(f"a '{kind}' refutation is about the stated K (data.K, an LQR gain "
                           "computed in floating point), not the design's: not accepted")
    outer = ctx.design.S_e_outer.kind
    if outer != "given" and ctx.data.Q_e is None:
        raise CheckFailure(f"a '{kind}' refutation takes its points in S_e (S_e_outer.kind = "
                           f"{outer!r}), but S_e is given by an expression (data.Q_e null)")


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
        raise CheckFailure(f"refutation (mode): width of W along l {short(width)} is not above "
                           f"2 eta = {short(2 * upper(eta))}")
    return (f"no RPI set in C: mode lambda = {fmt(lam)}, W moves l'x by {short(width, 4)} > "
            f"2 eta = {short(2 * upper(eta), 3)}")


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
        raise CheckFailure(f"refutation (width): E_{k} width along c >= {short(lower(total))} "
                           f"is not above the width of C, {short(up + lo)}")
    return (f"no RPI set in C: E_{k} is wider along c ({short(lower(total), 4)}) than C "
            f"({short(up + lo, 4)})")


def point_outside_C(ref: dict, ctx) -> str:
    """A ``point`` refutation, verified: a point of the stated X_F outside C. It shows only that
    the stated X_F is not inside C, so it supports ``inconclusive`` (never ``failed``)."""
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
    return (f"the stated X_F is not inside C (a point of it violates {ref_row['set']}"
            f"[{ref_row['row']}]); another terminal set may exist")


def verify_refutation(evidence: dict, ctx) -> str:
    """A ``mode`` or ``width`` refutation in ``evidence``, verified (the message), or a
    CheckFailure."""
    ref = evidence.get("refutation")
    if not isinstance(ref, dict):
        raise CheckFailure("a 'failed' claim needs evidence.refutation")
    kind = ref.get("kind")
    if kind in ("mode", "width"):
        _region(ctx, kind)
    if kind == "mode":
        return _mode(ref, ctx)
    if kind == "width":
        return _width(ref, ctx)
    if kind == "point":
        raise CheckFailure("a 'point' refutation shows only that the stated X_F (a choice of the "
                           "certificate) is not inside C; it refutes nothing of the design (another "
                           "terminal set may exist): state the claim 'inconclusive'")
    raise CheckFailure(f"refutation kind {kind!r} is not accepted here")
