"""``mpc_initial_feasibility``: a rational plan at the initial state satisfies the FTOCP.

x_0 = initial_state, x_{k+1} = A_K x_k + B_K v_k in arb; for k = 0..N every
tightened row (supports stated in the ``tube`` claim) holds, and x_N ∈ X_F ⊖ E_N.
``failed``: the initial state violates a row of X (E_0 = {0}: no input helps).
"""

from __future__ import annotations

from mrverify.check._exact import (
    CheckFailure,
    arb_matrix,
    column,
    dot,
    entries,
    fmt,
    qmat,
    short,
    upper,
)
from mrverify.check.claims._common import run
from mrverify.check.claims.tube import stated_supports
from mrverify.check.design_data import state_rows_complete
from mrverify.check.verdict import Verdict

__all__ = ["verify"]


def _proved(evidence: dict, ctx) -> str:
    d = ctx.data
    if d.XF_A is None:
        raise CheckFailure("data.X_F is null: the FTOCP has no terminal set")
    if not state_rows_complete(ctx.design):
        raise CheckFailure("S_x is not a half-space (h_x is not affine): data.X holds X_d only, "
                           "so 'proved' cannot be checked")
    supports = stated_supports(ctx.claims["tube"]["evidence"], ctx)
    if "inputs" not in evidence:
        raise CheckFailure("evidence.inputs is missing")
    v = qmat(evidence["inputs"], "evidence.inputs", (d.N + 1, d.d))
    x = column(d.x0)
    VA = arb_matrix(d.V_A) if d.V_A else None
    K = arb_matrix(d.K)
    least = None

    def check(value, rhs, what):
        nonlocal least
        hi = upper(value)
        if hi > rhs:
            raise CheckFailure(f"{what}: {short(hi)} > tightened bound {fmt(rhs)}")
        least = rhs - hi if least is None else min(least, rhs - hi)

    XA = arb_matrix(d.X_A) if d.X_A else None
    for k in range(d.N + 1):
        if XA is not None:
            for i, (value, b) in enumerate(zip(entries(XA * x), d.X_b, strict=True)):
                check(value, b - supports[("X", i)][k], f"k = {k}, row X[{i}]")
        if VA is not None:
            applied = entries(VA * (column(v[k]) + K * x))
            for i, b in enumerate(d.V_b):
                check(applied[i], b - supports[("V", i)][k], f"k = {k}, row V[{i}]")
        if k < d.N:
            x = ctx.A_K * x + ctx.B_K * column(v[k])
    for i, (value, b) in enumerate(zip(entries(arb_matrix(d.XF_A) * x), d.XF_b, strict=True)):
        check(value, b - supports[("X_F", i)][d.N], f"terminal row X_F[{i}]")
    return f"plan of {d.N + 1} inputs feasible; least slack {short(least or 0, 3)}"


def _failed(evidence: dict, ctx) -> str:
    d = ctx.data
    ref = evidence.get("refutation")
    if not isinstance(ref, dict):
        raise CheckFailure("a 'failed' claim needs evidence.refutation")
    if ref["violates"]["set"] != "X":
        raise CheckFailure("refutation.violates: must name a row of X")
    a, b = ctx.row(ref["violates"], "refutation.violates")
    if not dot(a, d.x0) > b:
        raise CheckFailure(f"the initial state satisfies X[{ref['violates']['row']}]")
    return f"the initial state violates X[{ref['violates']['row']}]"


def verify(claim: dict, ctx) -> Verdict:
    return run(claim, ctx, proved=_proved, failed=_failed)
