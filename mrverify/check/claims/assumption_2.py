"""Checker of the ``assumption_2`` claim (SPEC.md, section assumption_2).

1. The condition is re-derived from the design (:mod:`mrverify.check.assumption2.derive`):
   the certificate's variables, U, rows (as text) must be the checker's, and its
   root box must contain D x (bounding box of S_e) x V.
2. The bisection tree is walked in preorder: every split point lies inside its
   box, every leaf's box is the one its place implies, and the tree covers the
   root exactly. Every closed leaf is re-evaluated with the checker's own arb code.
   ``evidence.domain`` is re-decided (:mod:`mrverify.check.assumption2.domain`): the
   claim covers all of I only where the checker proves I lies in D; otherwise
   ``trusted`` must say that the closed loop keeps x in D (not needed for ``failed``).
3. An SOS certificate, when present, is verified exactly (:mod:`mrverify.check.assumption2.sos`).
   With ``evidence.strict``, every closed leaf's rows must be proved ``> 0`` (the strict margin
   the regularity of the QP rests on; see :mod:`mrverify.check.claims.caveats`).
4. ``proved`` needs a tree with no open leaf or a verified SOS certificate; ``failed`` needs a witness (point or segment)
   that the checker proves; ``inconclusive`` needs a ``remaining`` text and no
   witness.
"""

from __future__ import annotations

import sympy

from mrverify.check._exact import CheckFailure, q, within
from mrverify.check.assumption2.condition import derived_for
from mrverify.check.assumption2.domain import check_domain
from mrverify.check.assumption2.leaves import Evaluator, root_problem, walk_tree, witness_problem
from mrverify.check.assumption2.sos import check_sos
from mrverify.check.claims._common import verdict_of
from mrverify.check.verdict import Verdict

__all__ = ["check", "verify"]


def check(claim: dict, design, *, workers: int = 1, dask: str | None = None) -> str:
    """The message for an ``assumption_2`` claim against ``design`` (leaves on ``workers`` or
    ``dask``); a :class:`CheckFailure` rejects it."""
    done, der = derived_for(claim, design)
    if done is not None:
        return done
    status, ev = claim.get("status"), claim["evidence"]
    cond = ev["condition"]
    root = [(q(lo, "box"), q(hi, "box")) for lo, hi in cond["box"]]
    with within(key="evidence.condition"):
        root_problem(der, root)
    in_d = check_domain(claim, der)
    evaluator = Evaluator(der)
    leaves = opened = 0
    strict = ev.get("strict") is True      # walk the tree with > 0 (without a tree: nothing to say)
    if "tree" in ev:
        with within(key="evidence"):
            leaves, opened = walk_tree(evaluator, ev["tree"], root, workers=workers, dask=dask,
                                       strict=strict)
    sos_ok = False
    if "sos" in ev:
        with within("sos: ", key="evidence"):
            check_sos(der, ev["sos"])
        sos_ok = True
    witness = ev.get("witness")
    domain = list(zip(der.lower, der.upper, strict=True))
    if status == "proved":
        tree_ok = "tree" in ev and not opened
        if witness or ev.get("at_rest_witness") or not (tree_ok or sos_ok):
            raise CheckFailure("proved needs a complete tree with no open leaf or an SOS certificate, "
                               "and no witness", key="evidence")
        said = ([f"{leaves} leaves verified; they cover the domain"] if tree_ok else [])
        said += (["the SOS identity and Gram matrices verified exactly"] if sos_ok else [])
        said += (["I lies in D (re-decided exactly), so it covers all of I"] if in_d
                 else ["it covers I within D; that x stays in D is trusted"])
        return "; ".join(said)
    if status == "failed":
        if not witness:
            raise CheckFailure("failed needs a witness", key="evidence.witness")
        with within(f"witness ({witness['kind']}): ", key="evidence.witness"):
            witness_problem(evaluator, witness, domain)
        rest = ev.get("at_rest_witness")
        if rest is None:
            return f"{witness['kind']} witness verified: the QP is infeasible there"
        with within(f"at_rest_witness ({rest['kind']}): ", key="evidence.at_rest_witness"):
            witness_problem(evaluator, rest, domain)
            zs = [rest["z"]] if rest["kind"] == "point" else [rest["z0"], rest["z1"]]
            if any(q(c, "at_rest_witness") != 0 for z in zs for n, c in zip(der.names, z, strict=True)
                   if n[0] in "xv"):
                raise CheckFailure("an x or v coordinate is not 0", key="z")
        return (f"{witness['kind']} witness verified: the QP is infeasible there; also at rest "
                "(x = 0, v = 0), so no scaled envelope of D and V exists")
    if witness or sos_ok or ev.get("at_rest_witness"):
        raise CheckFailure(f"an {status} claim carries a witness or an SOS proof", key="evidence")
    return f"{leaves} leaves verified, {opened} open"


#: Exceptions that mean evidence of the wrong shape (a rejection, not an internal error).
_MALFORMED = (KeyError, TypeError, ValueError, ZeroDivisionError, IndexError, sympy.SympifyError)


def verify(claim: dict, ctx) -> Verdict:
    """SPEC.md interface: the Verdict on ``claim`` (never raises for a bad certificate)."""
    return verdict_of(check, claim, ctx, _MALFORMED)
