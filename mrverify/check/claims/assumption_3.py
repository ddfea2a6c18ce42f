"""``assumption_3``: X_F is RPI (``terminal_set_rpi``), X_F ⊆ X_d ∩ S_x and K X_F ⊆ V.

Each containment by one LP-duality bound per row, over X_F. ``failed``: a
refutation of kind ``mode``/``width`` (no RPI set in C for the design's K and W, data.X_F null).
A ``point`` refutation (a point of the stated X_F outside C) refutes only the stated X_F, a
choice of the certificate, not Assumption 3 for the design (another terminal set may exist): it
is rejected under ``failed`` and, when present, verified under ``inconclusive``.
"""

from __future__ import annotations

from mrverify.check._exact import CheckFailure, fmt, verify_bound
from mrverify.check.claims._common import run
from mrverify.check.claims.refutation import point_outside_C, verify_refutation
from mrverify.check.design_data import state_rows_complete
from mrverify.check.verdict import Verdict

__all__ = ["verify"]


def _proved(evidence: dict, ctx) -> str:
    d = ctx.data
    if d.XF_A is None:
        raise CheckFailure("data.X_F is null")
    if not state_rows_complete(ctx.design):
        raise CheckFailure("S_x is not a half-space (h_x is not affine): data.X holds X_d only, "
                           "so 'proved' cannot be checked")
    for key, A, b in (("X", d.X_A, d.X_b), ("V", d.VK, d.V_b)):
        bounds = evidence.get(key)
        if not isinstance(bounds, list) or len(bounds) != len(A):
            raise CheckFailure(f"evidence.{key}: expected one bound per row of {key} ({len(A)})")
        for i, (a, rhs) in enumerate(zip(A, b, strict=True)):
            value = verify_bound(d.XF_A, d.XF_b, a, bounds[i], f"evidence.{key}[{i}]")
            if value > rhs:
                raise CheckFailure(f"evidence.{key}[{i}]: h(X_F, row) <= {fmt(value)} exceeds "
                                   f"the bound {fmt(rhs)}")
    return (f"X_F inside X_d ∩ S_x ({len(d.X_A)} rows) and K X_F inside V ({len(d.V_A)} rows); "
            "X_F RPI by terminal_set_rpi")


def _failed(evidence: dict, ctx) -> str:
    return verify_refutation(evidence, ctx)


def _point_ref(evidence) -> dict | None:
    ref = evidence.get("refutation") if isinstance(evidence, dict) else None
    return ref if isinstance(ref, dict) and ref.get("kind") == "point" else None


def _inconclusive(evidence: dict, ctx) -> str:
    return "not proved: " + point_outside_C(_point_ref(evidence), ctx)


def verify(claim: dict, ctx) -> Verdict:
    point = _point_ref(claim.get("evidence"))
    return run(claim, ctx, proved=_proved, failed=_failed,
               inconclusive=_inconclusive if point is not None else None)
