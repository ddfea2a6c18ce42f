"""``tube``: the stated supports s_k(c) bound h(E_k, c) from above, k = 0..N.

h(E_k, c) = Σ_{j<k} h(W, (A_K^j)' c), W = T_r S_e_bar + p. For each j the
evidence gives lambda_j >= 0; with d_j = T_r' (A_K^j)' c enclosed in arb and
r_j = d_j - G' lambda_j, h(S_e_bar, d_j) <= lambda_j' g + Σ_i |r_j,i| M_i,
where M bounds |e_i| on S_e_bar (a certified box). The ``ellipsoid`` form
(``S_e_outer.kind = "exact"``, W = T_r S_e + p): u_j >= 0 and u_j^2 >= the arb upper end of
d_j' Q_e^{-1} d_j. See SPEC.md, ``tube``.

The form is the design's, never the evidence's: the ellipsoid form exactly when the design's
``S_e_outer.kind`` is ``"exact"``, else the polytope form over the stated S_e_bar; a piece of
evidence of the other form (``Q_e_inverse``, ``ellipsoid_support`` in the polytope form;
``S_e_outer_box``, ``multipliers`` in the ellipsoid form) is a rejection naming the key.
"""

from __future__ import annotations

from fractions import Fraction

from flint import arb, arb_mat, fmpq

from mrverify.check._exact import (
    CheckFailure,
    arb_matrix,
    as_fmpq,
    as_fraction,
    column,
    entries,
    fmt,
    matmul,
    qmat,
    qmat_fmpq,
    qvec,
    short,
    to_arb,
    transpose,
    upper,
    upper_fmpq,
    verify_box,
)
from mrverify.check.claims._common import run
from mrverify.check.verdict import Verdict

Mat = tuple
__all__ = ["ellipsoid_form", "form_problem", "q_e_inverse", "required_rows", "stated_supports",
           "verify"]


def ellipsoid_form(ctx) -> bool:
    """Whether the design's disturbance is the ellipsoid itself (``S_e_outer.kind = "exact"``).

    Read from the design only; the evidence's shape never decides the form.
    """
    kind = getattr(getattr(ctx.design, "S_e_outer", None), "kind", None)
    if kind not in ("box", "polytope", "given", "exact"):
        raise CheckFailure(f"design: S_e_outer.kind {kind!r} is not one the checker knows")
    return kind == "exact"


def form_problem(evidence: dict, ctx, ellipsoid_keys: tuple[str, ...],
                 polytope_keys: tuple[str, ...]) -> None:
    """Reject evidence keys of the form the design does not give (naming the key)."""
    ellipsoid = ellipsoid_form(ctx)
    kind = ctx.design.S_e_outer.kind
    wrong = polytope_keys if ellipsoid else ellipsoid_keys
    for key in wrong:
        if key in evidence:
            raise CheckFailure(f"evidence.{key}: the design's S_e_outer.kind = {kind!r} gives the "
                               f"{'ellipsoid' if ellipsoid else 'polytope'} form, which has no {key}")


def required_rows(ctx) -> list[tuple[str, int]]:
    """Every row the planner tightens: X, V, and X_F when there is one."""
    d = ctx.data
    rows = [("X", i) for i in range(len(d.X_A))] + [("V", i) for i in range(len(d.V_A))]
    rows += [("X_F", i) for i in range(len(d.XF_A or ()))]
    return rows


def stated_supports(evidence: dict, ctx) -> dict[tuple[str, int], tuple[Fraction, ...]]:
    """The supports s_0..s_N of each direction, by row (shapes and coverage checked)."""
    N = ctx.data.N
    dirs = evidence.get("directions")
    if not isinstance(dirs, list):
        raise CheckFailure("evidence.directions is missing")
    out = {}
    for t, entry in enumerate(dirs):
        what = f"directions[{t}]"
        c_expected, _ = ctx.row(entry["source"], f"{what}.source")
        key = (entry["source"]["set"], entry["source"]["row"])
        if key in out:
            raise CheckFailure(f"{what}: row {key[0]}[{key[1]}] appears twice")
        if qvec(entry["c"], f"{what}.c", ctx.data.n) != tuple(c_expected):
            raise CheckFailure(f"{what}.c: differs from the row {key[0]}[{key[1]}] it names")
        out[key] = qvec(entry["support"], f"{what}.support", N + 1)
    missing = [r for r in required_rows(ctx) if r not in out]
    if missing:
        raise CheckFailure(f"row {missing[0][0]}[{missing[0][1]}] has no stated support")
    return out


def q_e_inverse(evidence: dict, ctx, *,
                no_ellipsoid: str = "the ellipsoid form needs data.Q_e (S_e is given by an expression)",
                missing: str = "evidence.Q_e_inverse is missing (the ellipsoid form needs it)") -> Mat:
    """``evidence.Q_e_inverse``, verified: Q_e times it is the identity, exactly.

    ``no_ellipsoid`` and ``missing`` are the rejections when S_e has no Q_e or the evidence
    lacks the inverse (each claim words them for its own rule).
    """
    d = ctx.data
    if d.Q_e is None:
        raise CheckFailure(no_ellipsoid)
    if "Q_e_inverse" not in evidence:
        raise CheckFailure(missing)
    P = qmat(evidence["Q_e_inverse"], "evidence.Q_e_inverse", (d.n, d.n))
    eye = tuple(tuple(Fraction(int(i == j)) for j in range(d.n)) for i in range(d.n))
    if matmul(d.Q_e, P) != eye:
        raise CheckFailure("evidence.Q_e_inverse: Q_e times it is not the identity")
    return P


def _least_slack(worst, slack):
    if slack is None:
        return worst
    return slack if worst is None else min(worst, slack)


def _sums_bounded(what: str, c, s, powers, N: int, step) -> Fraction | None:
    """Check s_0 >= 0 and s_k >= Σ_{j<k} h(W, (A_K^j)' c) for k = 1..N; returns the least slack.

    ``step(j, v)`` with v = (A_K^j)' c (arb) returns the bound of h(W, v) as a rational part
    (Fraction or fmpq), kept exact, and a ball part, whose upper end is taken on the running
    sum. The sums and comparisons are exact (``fmpq``).
    """
    if s[0] < 0:
        raise CheckFailure(f"{what}: s_0 = {fmt(s[0])} < 0 = h(E_0, c)")
    exact, balls, worst = fmpq(0), to_arb(0), None
    for j in range(N):
        q, ball = step(j, powers[j].transpose() * c)
        exact += as_fmpq(q)
        balls += ball
        bound = upper_fmpq(balls)
        total = exact + bound
        sj = as_fmpq(s[j + 1])
        if total > sj:
            raise CheckFailure(f"{what}, k = {j + 1}: stated support {fmt(s[j + 1])} is below "
                               f"the certified bound {short(as_fraction(total))}")
        worst = _least_slack(worst, sj - total)
    return None if worst is None else as_fraction(worst)


def _proved_ellipsoid(evidence: dict, ctx) -> str:
    """W = T_r S_e + p: u_j >= 0 with u_j^2 >= upper(d_j' Q_e^{-1} d_j), d_j = T_r' (A_K^j)' c in
    arb; s_k >= Σ_{j<k} (u_j + c' A_K^j p)."""
    d = ctx.data
    n, N = d.n, d.N
    Pinv = arb_matrix(q_e_inverse(evidence, ctx))
    supports = stated_supports(evidence, ctx)
    powers = ctx.A_K_powers(max(N - 1, 0))
    TrT = arb_matrix(transpose(d.reset_T))
    p = column(d.reset_p)
    worst = None
    for t, entry in enumerate(evidence["directions"]):
        what = f"directions[{t}] ({entry['source']['set']}[{entry['source']['row']}])"
        if "ellipsoid_support" not in entry or "multipliers" in entry:
            raise CheckFailure(f"{what}: expected ellipsoid_support (and no multipliers) in the "
                               "ellipsoid form (S_e_outer.kind = 'exact')")
        c = column(qvec(entry["c"], what, n))
        us = qvec(entry["ellipsoid_support"], f"{what}.ellipsoid_support", N)
        s = supports[(entry["source"]["set"], entry["source"]["row"])]

        def step(j, v, us=us, what=what):
            dj = TrT * v
            quad = upper(entries(dj.transpose() * Pinv * dj)[0])
            if us[j] < 0 or us[j] * us[j] < quad:
                raise CheckFailure(f"{what}, j = {j}: ellipsoid_support {fmt(us[j])} is not an upper "
                                   f"bound of sqrt(d' Q_e^-1 d) (d' Q_e^-1 d <= {short(quad)})")
            return us[j], entries(p.transpose() * v)[0]

        worst = _least_slack(worst, _sums_bounded(what, c, s, powers, N, step))
    return (f"{len(supports)} directions x {N} steps bounded by the ellipsoid's support; least "
            f"slack {short(worst or 0, 3)}")


def _proved(evidence: dict, ctx) -> str:
    d = ctx.data
    form_problem(evidence, ctx, ("Q_e_inverse",), ("S_e_outer_box",))
    if ellipsoid_form(ctx):
        return _proved_ellipsoid(evidence, ctx)
    n, N, m = d.n, d.N, len(d.G)
    M = verify_box(d.G, d.g, evidence.get("S_e_outer_box"), n, "evidence.S_e_outer_box",
                   complete=True)
    supports = stated_supports(evidence, ctx)
    powers = ctx.A_K_powers(max(N - 1, 0))
    TrT = arb_matrix(transpose(d.reset_T))
    GT = arb_matrix(transpose(d.G))
    p = column(d.reset_p)
    M_arb = [to_arb(Mi) for Mi in M]
    g_q = [as_fmpq(t) for t in d.g]
    worst = None
    for t, entry in enumerate(evidence["directions"]):
        what = f"directions[{t}] ({entry['source']['set']}[{entry['source']['row']}])"
        if "multipliers" not in entry or "ellipsoid_support" in entry:
            raise CheckFailure(f"{what}: expected multipliers (and no ellipsoid_support) in the "
                               f"polytope form (S_e_outer.kind = {ctx.design.S_e_outer.kind!r})")
        c = column(qvec(entry["c"], what, n))
        lam = qmat_fmpq(entry["multipliers"], f"{what}.multipliers", (N, m))
        neg = next(((j, i) for j, row in enumerate(lam) for i, t in enumerate(row) if t < 0), None)
        if neg is not None:      # weak duality needs lambda >= 0; checked here, not left to the schema
            raise CheckFailure(f"{what}: multiplier [{neg[0]}][{neg[1]}] is negative")
        s = supports[(entry["source"]["set"], entry["source"]["row"])]
        def step(j, v, lam=lam):
            lam_j = arb_mat(m, 1)
            for i, t in enumerate(lam[j]):
                lam_j[i, 0] = arb(t)
            r = entries(TrT * v - GT * lam_j)
            ball = entries(p.transpose() * v)[0]
            for ri, Mi in zip(r, M_arb, strict=True):
                ball += abs(ri) * Mi
            lam_g = fmpq(0)
            for t, gi in zip(lam[j], g_q, strict=True):     # lambda_j' g, exact
                if t:
                    lam_g += t * gi
            return lam_g, ball

        worst = _least_slack(worst, _sums_bounded(what, c, s, powers, N, step))
    return (f"{len(supports)} directions x {N} steps bounded; least slack "
            f"{short(worst or 0, 3)}")


def verify(claim: dict, ctx) -> Verdict:
    return run(claim, ctx, proved=_proved)
