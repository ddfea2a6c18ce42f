"""The ``assumption_2`` and ``sampled_data`` claims of the certificate.

``assumption_2`` is decided by interval branch and bound (:mod:`.bnb`): proved
when every leaf of the bisection tree is closed, failed when a counterexample
is proved (:mod:`.witness`), inconclusive otherwise, with the open boxes
listed. The tree covers ``I`` within the verification domain D. Where every
point of I lies in D on the kept coordinates (:mod:`.domain`: no x variable is
kept, or S_x lies in D, proved exactly) that is all of I and ``evidence.domain``
says so; otherwise "the closed loop keeps x in D" is listed under ``trusted``.
A refutation never needs it (a counterexample in I ∩ D is one in I).

Regularity: where every closed leaf of a complete tree has every row's enclosure strictly
positive (``evidence.strict``; a ``u`` leaf's u in U, U with interior), the QP has a strictly
feasible point at every point of I ∩ D (Slater's condition), and its objective
``|u|^2 + c1 gamma^2`` is strongly convex (c1 > 0); with rows smooth in (x, x_bar, v), its
solution is then locally Lipschitz (Hager 1979, "Lipschitz continuity for constrained
processes"; Morris, Powell and Ames 2013 for CLF-CBF QPs). The claim then lists regularity
as proved, not as trusted, when the low level enforces exactly these rows (its
``sampled_data_margin`` is 0).
"""

from __future__ import annotations

import logging
import time
from fractions import Fraction

from mrverify.certify.assumption2.arbeval import Enclosure
from mrverify.certify.assumption2.bnb import Budget, branch_and_bound, layout
from mrverify.certify.assumption2.condition import STAYS_IN_DOMAIN, Condition, derive_condition
from mrverify.certify.assumption2.domain import DomainFact, decide_domain
from mrverify.certify.assumption2.propose import propose_witness
from mrverify.certify.assumption2.sampled import sampled_data_claim
from mrverify.certify.assumption2.sos import sos_certificate
from mrverify.certify.assumption2.witness import Witness
from mrverify.errors import ClaimStatus, UnsupportedDesign
from mrverify.exact import qs

__all__ = ["claims", "assumption_2_claim", "trusted_items"]

log = logging.getLogger(__name__)

REGULARITY = ("regularity (not proved): the QP's solution is locally Lipschitz in (x, x_bar, v), "
              "as the CBF invariance argument needs; grad h_e != 0 where h_e = 0 holds for the "
              "ellipsoid (h_e = 0 gives e != 0, and grad h_e = -2 Q_e e)")
_TRUSTED = [
    "the design file's f and g model the plant (x_dot = f(x) + g(x) w)",
    STAYS_IN_DOMAIN,
    "python-flint's arb ball arithmetic is correct",
    REGULARITY,
]
#: What the method says when regularity is proved (``evidence.strict`` and the design's QP).
REGULARITY_PROVED = ("; every row is strictly positive on every closed leaf (a strictly feasible u: "
                     "Slater's condition on I ∩ D) and |u|^2 + c1 gamma^2 is strongly convex "
                     "(c1 > 0), so the QP's solution is locally Lipschitz (Hager 1979, Lipschitz "
                     "continuity for constrained processes; Morris, Powell and Ames 2013)")
_STATEMENT = {
    "words": ("for every x in the verification domain D, every e with h_e(e) >= 0 (and h_x(x) >= 0), "
              "and every v in V, some u in U satisfies every CBF row of the CLF-CBF QP "
              "(the CLF row always holds through its slack), so the QP is feasible"),
    "symbols": ("forall (x, e, v) in (D x R^n x V) with h_e(e) >= 0, h_x(x) >= 0: exists u in U: "
                "psi_i(x, e, v) + a_i(x, e) u >= 0 for every row i"),
}


def _trusted(fact: DomainFact | None, status: str, *, regular: bool = False) -> list[str]:
    """The trusted list: STAYS_IN_DOMAIN only where the status rests on I ∩ D and D is not proved;
    REGULARITY unless ``regular`` (proved: :func:`regularity_proved`)."""
    drop = {REGULARITY} if regular else set()
    if status == ClaimStatus.FAILED or (fact is not None and fact.proved):
        drop.add(STAYS_IN_DOMAIN)
    return [t for t in _TRUSTED if t not in drop]


def regularity_proved(design, cond: Condition, *, strict: bool) -> bool:
    """Whether regularity of the QP is proved: a strict tree (``strict``), U with interior, the
    objective strongly convex (c1 > 0, exactly) and the low level's rows those of the condition
    (``low_level.sampled_data_margin`` exactly 0)."""
    margin = design.low_level.sampled_data_margin
    exact_margin = design.exact.get("low_level.sampled_data_margin", Fraction(0))
    c1 = design.exact.get("low_level.c1")
    interior = all(lo is None or hi is None or lo < hi for lo, hi in zip(cond.u_lower, cond.u_upper,
                                                                           strict=True))
    return (strict and interior and c1 is not None and c1 > 0 and margin != "auto"
            and exact_margin == 0)


#: What an ``assumption_2`` claim takes on trust, given the domain decision and its status.
trusted_items = _trusted


def _statement(fact: DomainFact | None) -> dict:
    if fact is None or not fact.proved:
        return _STATEMENT
    why = ("no x variable is kept" if fact.holds == "not_needed"
           else "h_x(x) >= 0 implies x in D on " + ", ".join(fact.needed))
    return {"words": _STATEMENT["words"] + f"; every point of I lies in D ({why}), so this is Assumption 2 on all of I",
            "symbols": _STATEMENT["symbols"] + "; I within D x R^n x V is I (evidence.domain)"}



def _side(x) -> str | None:
    return None if x is None else qs(x)


def _condition_json(cond: Condition) -> dict:
    return {
        "variables": list(cond.names),
        "dropped": list(cond.dropped),
        "box": [[qs(a), qs(b)] for a, b in zip(cond.lower, cond.upper, strict=True)],
        "U": [[_side(a), _side(b)] for a, b in zip(cond.u_lower, cond.u_upper, strict=True)],
        "rows": [{"name": r.name, "a": [str(a) for a in r.a], "psi": str(r.psi)} for r in cond.rows],
        "h_e": str(cond.h_e),
        "h_x": None if cond.h_x is None else str(cond.h_x),
    }


def _witness_json(w: Witness | None) -> dict | None:
    if w is None:
        return None
    if w.kind == "point":
        return {"kind": "point", "z": [qs(q) for q in w.z]}
    return {"kind": "segment", "z0": [qs(q) for q in w.z], "z1": [qs(q) for q in w.z1],
            "row": w.row, "pieces": w.pieces}


def _at_rest(cond: Condition) -> dict | None:
    """A proved witness with every x and v at 0, in the condition's full variables, or None."""
    from mrverify.certify.assumption2.envelope import equilibrium_witness

    if any(n[0] in "xv" and not (lo <= 0 <= hi) for n, lo, hi in zip(cond.names, cond.lower, cond.upper,
                                                                       strict=True)):
        return None
    w = equilibrium_witness(cond)
    if w is None:
        return None
    e_names = [n for n in cond.names if n[0] not in "xv"]

    def full(z):
        vals = dict(zip(e_names, z, strict=True))
        return tuple(vals.get(n, Fraction(0)) for n in cond.names)

    return _witness_json(Witness(w.kind, full(w.z), None if w.z1 is None else full(w.z1), w.row, w.pieces))


def _inconclusive(what: str, seconds: float, method: str) -> dict:
    return {"id": "assumption_2", "statement": _STATEMENT, "status": ClaimStatus.INCONCLUSIVE,
            "method": method,
            "depends_on": [], "trusted": list(_TRUSTED), "seconds": seconds, "evidence": {},
            "remaining": what}


def assumption_2_claim(design, *, budget: Budget | None = None, workers: int = 1,
                       dask: str | None = None) -> dict:
    """The ``assumption_2`` claim of ``design`` (see the module docstring)."""
    start = time.perf_counter()
    method = "interval branch and bound (python-flint arb, natural extension meet mean-value form)"
    try:
        cond = derive_condition(design)
        if len(cond.u_lower) != 1:
            raise UnsupportedDesign("system.inputs", "one input (the Assumption 2 methods handle d = 1)")
        proposals = propose_witness(cond, Enclosure(cond.symbols, layout(cond)))
    except UnsupportedDesign as exc:
        return _inconclusive(f"Assumption 2 was not attempted: {exc}", time.perf_counter() - start, method)
    fact = decide_domain(cond)
    log.info("assumption_2: domain %s (%s)", fact.holds, fact.reason)
    search = {p.row: p.value for p in proposals}
    found = next((p.witness for p in proposals if p.witness is not None), None)
    if found is not None:
        method = ("local search (SLSQP, floats) for the least margin, the counterexample proved with "
                  f"python-flint arb ({found.kind} witness)")
        evidence = {"condition": _condition_json(cond), "domain": fact.evidence(),
                    "witness": _witness_json(found), "float_minimum": search}
        at_rest = _at_rest(cond)
        if at_rest is not None:
            evidence["at_rest_witness"] = at_rest
            method += ("; also refuted at rest (x = 0, v = 0), so no envelope |v| <= s v_max, "
                       "|x_i| <= s_i D_i exists")
        return {"id": "assumption_2", "statement": _statement(fact), "status": ClaimStatus.FAILED,
                "method": method,
                "depends_on": [], "trusted": _trusted(fact, ClaimStatus.FAILED), "seconds": time.perf_counter() - start,
                "evidence": evidence, "remaining": None}
    sos, sos_msg = sos_certificate(cond)
    log.info("assumption_2: %s", sos_msg)
    bud = budget or Budget()
    if sos is not None:       # SOS proves it; branch and bound still runs (briefly), for comparison
        bud = Budget(boxes=min(bud.boxes, 20_000), seconds=min(bud.seconds, 10.0))
    res = branch_and_bound(cond, bud, workers=workers, dask=dask)
    evidence = {"condition": _condition_json(cond), "domain": fact.evidence(), "tree": list(res.nodes),
                "counts": dict(res.counts),
                "witness": _witness_json(res.witness), "float_minimum": search,
                "open_region": [[[qs(a), qs(b)] for a, b in box] for box in res.open_boxes[:200]]}
    if sos is not None:
        evidence["sos"] = sos
    bnb_done = res.counts["open"] == 0 and res.witness is None
    keep_tree = bnb_done and not (sos is not None and len(res.nodes) > _TREE_KEEP)
    strict = keep_tree and res.nonstrict == 0
    if strict:
        evidence["strict"] = True
    if res.witness is not None:
        status, remaining = ClaimStatus.FAILED, None
        method += f"; refuted by a {res.witness.kind} witness"
    elif sos is not None or bnb_done:
        status, remaining = ClaimStatus.PROVED, None
        parts = (["sum of squares (cvxpy + Clarabel, rounded and verified exactly)"] if sos is not None else [])
        parts += (["interval branch and bound (every leaf closed)"] if bnb_done else [])
        method = " and ".join(parts)
        if regularity_proved(design, cond, strict=strict):
            method += REGULARITY_PROVED
    else:
        status = ClaimStatus.INCONCLUSIVE
        remaining = (f"{res.counts['open']} boxes of the bisection tree are open (budget or the width "
                     f"limit reached; the first {min(200, len(res.open_boxes))} are listed in "
                     f"evidence.open_region) and SOS gave no certificate ({sos_msg}): on them "
                     "Assumption 2 is neither proved nor refuted")
    # The tree is kept only where a status rests on it, or small: a refuted or inconclusive
    # claim does not need it, and a large one would swell the certificate (tens of MB).
    if not keep_tree:
        del evidence["tree"]
    regular = status == ClaimStatus.PROVED and regularity_proved(design, cond, strict=strict)
    return {"id": "assumption_2", "statement": _statement(fact), "status": status, "method": method,
            "depends_on": [], "trusted": _trusted(fact, status, regular=regular),
            "seconds": time.perf_counter() - start,
            "evidence": evidence, "remaining": remaining}


#: Largest tree stored next to an SOS proof (for comparison only).
_TREE_KEEP = 20_000


def claims(design, sets=None, *, budget: Budget | None = None, workers: int = 1,
           dask: str | None = None) -> list[dict]:
    """The ``assumption_2`` and ``sampled_data`` claim dicts for the certificate's claim assembly.

    ``sets`` (the design's ``DesignSets``) is not needed: the condition depends on
    the design only. ``workers`` processes run the branch-and-bound subtrees (the
    tree is the same for any number when the box budget binds); ``dask`` names a Dask
    scheduler (``"local:N"``: a local cluster) to run them on instead.
    """
    try:
        cond = derive_condition(design)
    except UnsupportedDesign:
        cond = None
    return [assumption_2_claim(design, budget=budget, workers=workers, dask=dask),
            sampled_data_claim(design, cond, budget=budget)]
