"""Checker of the ``assumption_2`` claim (issue 10; SPEC.md, section assumption_2).

1. The condition is re-derived from the design (:mod:`mrverify.check.assumption2_derive`):
   the certificate's variables, U, rows (as text) must be the checker's, and its
   root box must contain D x (bounding box of S_e) x V.
2. The bisection tree is walked in preorder: every split point lies inside its
   box, every leaf's box is the one its place implies, and the tree covers the
   root exactly. Every closed leaf is re-evaluated with the checker's own arb code.
   ``evidence.domain`` is re-decided (:mod:`mrverify.check.assumption2_domain`): the
   claim covers all of I only where the checker proves I lies in D; otherwise
   ``trusted`` must say that the closed loop keeps x in D (not needed for ``failed``).
3. An SOS certificate, when present, is verified exactly (:mod:`mrverify.check.assumption2_sos`).
4. ``proved`` needs a tree with no open leaf or a verified SOS certificate; ``failed`` needs a witness (point or segment)
   that the checker proves; ``inconclusive`` needs a ``remaining`` text and no
   witness.
"""

from __future__ import annotations

import time
from fractions import Fraction

import sympy

from mrverify.check.assumption2_condition import condition_problem
from mrverify.check.assumption2_derive import derive
from mrverify.check.assumption2_domain import check_domain
from mrverify.check.assumption2_leaves import (
    Evaluator,
    check_point,
    check_segment,
    root_problem,
    walk_tree,
)
from mrverify.check.assumption2_sos import check_sos
from mrverify.check.verdict import Verdict

__all__ = ["check", "verify"]


def _witness_problem(evaluator, witness: dict, domain) -> str | None:
    if witness["kind"] == "point":
        return check_point(evaluator, [Fraction(s) for s in witness["z"]], domain)
    return check_segment(evaluator, [Fraction(s) for s in witness["z0"]], [Fraction(s) for s in witness["z1"]],
                         witness["row"], int(witness["pieces"]), domain)


def check(claim: dict, design, *, workers: int = 1, dask: str | None = None) -> tuple[bool, str]:
    """``(ok, message)`` for an ``assumption_2`` claim against ``design`` (leaves on ``workers`` or ``dask``)."""
    status, ev = claim.get("status"), claim.get("evidence", {})
    if status == "inconclusive" and not ev:
        return bool(claim.get("remaining")), "inconclusive with no evidence"
    if "condition" not in ev:
        return False, f"a {status} claim needs evidence.condition"
    try:
        der = derive(design)
    except (ValueError, ZeroDivisionError, TypeError) as exc:
        return False, f"the checker cannot re-derive the condition: {exc}"
    cond = ev["condition"]
    why = condition_problem(cond, der)
    if why:
        return False, why
    root = [(Fraction(lo), Fraction(hi)) for lo, hi in cond["box"]]
    why = root_problem(der, root)
    if why:
        return False, why
    why, in_d = check_domain(claim, der)
    if why:
        return False, why
    evaluator = Evaluator(der)
    leaves = opened = 0
    if "tree" in ev:
        why, leaves, opened = walk_tree(evaluator, ev["tree"], root, workers=workers, dask=dask)
        if why:
            return False, why
    sos_ok = False
    if "sos" in ev:
        why = check_sos(der, ev["sos"])
        if why:
            return False, f"sos: {why}"
        sos_ok = True
    witness = ev.get("witness")
    domain = list(zip(der.lower, der.upper, strict=True))
    if status == "proved":
        tree_ok = "tree" in ev and not opened
        if witness or not (tree_ok or sos_ok):
            return False, "proved needs a complete tree with no open leaf or an SOS certificate, and no witness"
        said = ([f"{leaves} leaves verified; they cover the domain"] if tree_ok else [])
        said += (["the SOS identity and Gram matrices verified exactly"] if sos_ok else [])
        said += (["I lies in D (re-decided exactly), so it covers all of I"] if in_d
                 else ["it covers I within D; that x stays in D is trusted"])
        return True, "; ".join(said)
    if status == "failed":
        if not witness:
            return False, "failed needs a witness"
        why = _witness_problem(evaluator, witness, domain)
        if why:
            return False, f"witness ({witness['kind']}): {why}"
        rest = ev.get("at_rest_witness")
        if rest is None:
            return True, f"{witness['kind']} witness verified: the QP is infeasible there"
        why = _witness_problem(evaluator, rest, domain)
        zs = [rest["z"]] if rest["kind"] == "point" else [rest["z0"], rest["z1"]]
        if why is None and any(Fraction(q) != 0 for z in zs for n, q in zip(der.names, z, strict=True)
                               if n[0] in "xv"):
            why = "an x or v coordinate is not 0"
        if why:
            return False, f"at_rest_witness ({rest['kind']}): {why}"
        return True, (f"{witness['kind']} witness verified: the QP is infeasible there; also at rest "
                      "(x = 0, v = 0), so no scaled envelope of D and V exists")
    if witness or sos_ok or ev.get("at_rest_witness"):
        return False, f"an {status} claim carries a witness or an SOS proof"
    if not claim.get("remaining"):
        return False, "inconclusive needs a remaining text"
    return True, f"{leaves} leaves verified, {opened} open"


def verify(claim: dict, ctx) -> Verdict:
    """SPEC.md interface: the Verdict on ``claim`` (never raises for a bad certificate)."""
    start = time.perf_counter()
    try:
        ok, msg = check(claim, ctx.design, workers=int(getattr(ctx, "workers", 1) or 1),
                        dask=getattr(ctx, "dask", None))
    except (KeyError, TypeError, ValueError, ZeroDivisionError, IndexError, sympy.SympifyError) as exc:
        ok, msg = False, f"malformed evidence: {type(exc).__name__}: {exc}"
    status = claim.get("status", "inconclusive")
    return Verdict(ok, status if ok else "inconclusive", msg, time.perf_counter() - start)
