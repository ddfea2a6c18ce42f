"""The ``assumption_2_envelope`` claim: where Assumption 2 holds, when not on all of D x V.

Written only with ``certify --envelope``; no other claim depends on it. The chosen
x and v variables (:func:`resolve_scaled`: all of them by default, or those of V, or
of D, or a list) have their ranges shrunk by s towards their centres (the point of the
range nearest 0; ``|v| <= s v_max`` when 0 is inside), and :func:`.envelope.envelope`
bisects s. The claim states "Assumption 2 holds on D_s x S_e x V_s" with the largest
scaling proved:

* ``proved``: s_proved > 0, with its evidence (the SOS certificate or the closed tree of
  the scaled condition); below 1, the next scaling tried, s_failed, carries a proved
  witness (the envelope is tight to the bisection's resolution) or none (not decided there);
* ``failed``: a proved witness with the chosen variables at their centres (s = 0), so no
  envelope of this form exists;
* ``inconclusive``: otherwise (not proved at s = 0, or no s > 0 proved).
"""

from __future__ import annotations

import logging
import time
from fractions import Fraction

from mrverify.certify.assumption2.bnb import Budget, SearchResult
from mrverify.certify.assumption2.claims import _condition_json, _witness_json
from mrverify.certify.assumption2.condition import Condition, derive_condition
from mrverify.certify.assumption2.envelope import Bisection, Step, envelope, scaled_box
from mrverify.certify.assumption2.witness import Witness
from mrverify.errors import ClaimStatus, UnsupportedDesign, UsageError
from mrverify.exact import qs

__all__ = ["CLAIM_ID", "envelope_claim", "resolve_scaled", "step_budget"]

log = logging.getLogger(__name__)

CLAIM_ID = "assumption_2_envelope"

_TRUSTED = [
    "the design file's f and g model the plant (x_dot = f(x) + g(x) w)",
    "the closed loop keeps x in D_s and the planner keeps v in V_s (the claim says where Assumption 2 "
    "holds, not that the loop stays there; nothing here proves it)",
    "python-flint's arb ball arithmetic is correct",
    "regularity (not proved): the QP's solution is locally Lipschitz, as the CBF "
    "invariance argument needs",
]



def step_budget(seconds: float = 20.0) -> dict:
    """The budget of ``seconds`` per step: 1,000 boxes a second, and three steps' time in all.

    The boxes bind first on this machine, so the bisection does not depend on its speed then.
    """
    if not seconds > 0:
        raise UsageError(f"--envelope-seconds: expected a positive number of seconds, got {seconds}")
    return {"budget": Budget(boxes=max(1, int(1000 * seconds)), seconds=float(seconds)),
            "seconds": 3.0 * float(seconds)}


def resolve_scaled(cond: Condition, what: str = "all") -> tuple[str, ...]:
    """The variables to scale: ``"all"`` (every kept x and v), ``"V"`` (v), ``"D"`` (x) or ``"x_a,v_b"``.

    Raises
    ------
    UsageError
        A name that is not a kept x or v variable of the condition, or nothing to scale.
    """
    kept = [n for n in cond.names if n[0] in "xv"]
    if what == "all":
        out = kept
    elif what in ("V", "D"):
        out = [n for n in kept if n[0] == ("v" if what == "V" else "x")]
    else:
        out = [t.strip() for t in what.split(",") if t.strip()]
        bad = [n for n in out if n not in kept]
        if bad or len(set(out)) != len(out):
            raise UsageError(f"--envelope-scale {what[:80]}: expected 'all', 'V', 'D' or distinct names "
                             f"among {', '.join(kept) or '(none)'}; {', '.join(bad) or 'a name repeats'}")
    if not out:
        raise UsageError(f"--envelope-scale {what[:80]}: the condition depends on none of these variables "
                         f"(kept: {', '.join(kept) or 'none'}; dropped: {', '.join(cond.dropped) or 'none'})")
    return tuple(out)


def _ranges(cond: Condition, names, s: Fraction) -> dict:
    return {n: [qs(a) for a in scaled_box(lo, hi, s)]
            for n, lo, hi in zip(cond.names, cond.lower, cond.upper, strict=True) if n in names}


def _full(cond: Condition, names, w: Witness, s: Fraction) -> Witness:
    """A witness of the condition scaled at s in the full condition's variables."""
    if s != 0:
        return w
    short = [n for n in cond.names if n not in names]
    centres = {n: scaled_box(lo, hi, Fraction(0))[0]
               for n, lo, hi in zip(cond.names, cond.lower, cond.upper, strict=True) if n in names}

    def full(z):
        vals = {**centres, **dict(zip(short, z, strict=True))}
        return tuple(vals[n] for n in cond.names)

    return Witness(w.kind, full(w.z), None if w.z1 is None else full(w.z1), w.row, w.pieces)


def _proof(cond: Condition, names, step: Step) -> dict:
    sc = _ranges(cond, names, step.s)
    box = [sc.get(n, [qs(lo), qs(hi)]) for n, lo, hi in zip(cond.names, cond.lower, cond.upper, strict=True)]
    if step.sos is not None:
        return {"box": box, "sos": step.sos}
    res = step.search
    return {"box": box, "tree": list(res.nodes), "counts": dict(res.counts)}


def _says(cond: Condition, names, s: Fraction) -> str:
    """``x_theta in [-105/64, 105/64] (about [-1.641, 1.641])``: exact, then in decimals."""
    return ", ".join(f"{n} in [{a}, {b}] (about [{float(Fraction(a)):.4g}, {float(Fraction(b)):.4g}])"
                     for n, (a, b) in _ranges(cond, names, s).items())


def _claim(status: str, words: str, method: str, evidence: dict, remaining: str | None, start: float,
           trusted: list[str]) -> dict:
    return {"id": CLAIM_ID,
            "statement": {"words": words,
                          "symbols": ("forall (x, e, v) in (D_s x R^n x V_s) with h_e(e) >= 0, h_x(x) >= 0: "
                                      "exists u in U: psi_i + a_i u >= 0 for every row i; D_s, V_s: D, V with "
                                      "evidence.scaled shrunk by s_proved towards evidence.centre")},
            "status": status, "method": method, "depends_on": [], "trusted": trusted,
            "seconds": time.perf_counter() - start, "evidence": evidence, "remaining": remaining}


def _inconclusive(why: str, start: float) -> dict:
    return _claim(ClaimStatus.INCONCLUSIVE, "the envelope of Assumption 2 (not computed)", "none", {},
                  f"the envelope was not computed: {why}", start, list(_TRUSTED))


def _from_assumption_2(cond: Condition, a2: dict | None) -> Step | None:
    """The step s = 1 proved by a proved ``assumption_2`` claim of the same condition, or None.

    Its branch and bound has a larger budget than a bisection step, so reusing its proof
    keeps the two claims consistent (the envelope is then all of D x V).
    """
    if a2 is None or a2.get("status") != ClaimStatus.PROVED:
        return None
    ev = a2.get("evidence", {})
    if ev.get("condition", {}).get("variables") != list(cond.names) or ev["condition"].get("box") != [
            [qs(lo), qs(hi)] for lo, hi in zip(cond.lower, cond.upper, strict=True)]:
        return None
    if "sos" in ev:
        return Step(Fraction(1), ClaimStatus.PROVED, "the assumption_2 claim's sum of squares", 0.0, sos=ev["sos"])
    if "tree" in ev and ev.get("counts", {}).get("open", 1) == 0:
        res = SearchResult(nodes=tuple(ev["tree"]), counts=dict(ev["counts"]), witness=None, seconds=0.0)
        return Step(Fraction(1), ClaimStatus.PROVED, "the assumption_2 claim's branch and bound", 0.0, search=res)
    return None


def envelope_claim(design, *, scale: str = "all", steps: int = 6, budget: Budget | None = None,
                   seconds: float = 60.0, workers: int = 1, dask: str | None = None,
                   assumption_2: dict | None = None) -> dict:
    """The ``assumption_2_envelope`` claim of ``design`` (see the module docstring).

    ``assumption_2``: the certificate's ``assumption_2`` claim; when it is proved (SOS or a
    closed tree of the same condition) the envelope is s = 1 with that proof, not bisected.
    """
    start = time.perf_counter()
    try:
        cond = derive_condition(design)
        if len(cond.u_lower) != 1:
            raise UnsupportedDesign("system.inputs", "one input (the Assumption 2 methods handle d = 1)")
    except UnsupportedDesign as exc:
        return _inconclusive(str(exc), start)
    names = resolve_scaled(cond, scale)
    whole = _from_assumption_2(cond, assumption_2)
    if whole is not None:
        log.info("%s: assumption_2 is proved on all of D x V: s = 1", CLAIM_ID)
        return _from_bisection(cond, Bisection(names, whole, None, (whole,)), steps, start)
    log.info("%s: bisecting the scaling of %s (%d steps)", CLAIM_ID, ", ".join(names), steps)
    bis = envelope(cond, names=names, steps=steps, budget=budget or step_budget()["budget"],
                   seconds=seconds, workers=workers, dask=dask)
    return _from_bisection(cond, bis, steps, start)


def _from_bisection(cond: Condition, bis: Bisection, steps: int, start: float) -> dict:
    names = bis.names
    centre = [qs(scaled_box(lo, hi, Fraction(0))[0])
              for n, lo, hi in zip(cond.names, cond.lower, cond.upper, strict=True) if n in names]
    ev = {"condition": _condition_json(cond), "scaled": list(names), "centre": centre,
          "resolution": qs(Fraction(1, 2**steps)),
          "steps": [{"s": qs(st.s), "status": st.status, "method": st.method, "seconds": round(st.seconds, 3)}
                    for st in bis.steps]}
    what = ", ".join(names)
    base = (f"bisection of the scaling s of {what} towards their centres, each step decided by a proved "
            "witness (SLSQP proposes, arb proves), else sum of squares, else interval branch and bound")
    above, proved = bis.above, bis.proved
    ev["s_proved"] = None if proved is None else qs(proved.s)
    ev["s_failed"] = None if above is None else qs(above.s)
    ev["witness"] = (None if above is None or above.witness is None
                     else _witness_json(_full(cond, names, above.witness, above.s)))
    refuted = bis.refuted
    if refuted is not None and refuted is not above:
        ev["refuted"] = {"s": qs(refuted.s), "witness": _witness_json(_full(cond, names, refuted.witness, refuted.s))}
    if proved is not None and proved.s > 0:
        ev["ranges"] = _ranges(cond, names, proved.s)
        ev["proof"] = _proof(cond, names, proved)
        words = (f"Assumption 2 holds on D_s x S_e x V_s with this S_e for {_says(cond, names, proved.s)} "
                 f"(s = {qs(proved.s)} of their ranges) and every other variable over D and V")
        method = base + f"; at s = {qs(proved.s)}: {proved.method}"
        if above is not None:
            tail = ("fails (" + above.method + "): the envelope is tight to the bisection's resolution"
                    if above.witness is not None else f"not decided ({above.method})")
            method += f"; at s = {qs(above.s)} ({_says(cond, names, above.s)}) it {tail}"
            words += f"; at s = {qs(above.s)} it {'fails' if above.witness is not None else 'is not proved'}"
        if "refuted" in ev:
            method += f"; refuted at s = {ev['refuted']['s']} ({refuted.method})"
            words += f"; it fails at s = {ev['refuted']['s']}"
        return _claim(ClaimStatus.PROVED, words, method, ev, None, start, list(_TRUSTED))
    if above is not None and above.s == 0 and above.status == ClaimStatus.FAILED:
        words = (f"no envelope of the form D_s x S_e x V_s scaling {what} exists: Assumption 2 fails with "
                 f"{what} at their centres ({', '.join(centre)})")
        return _claim(ClaimStatus.FAILED, words, base + f"; refuted at s = 0 ({above.method})", ev, None, start,
                      [t for t in _TRUSTED if not t.startswith("the closed loop keeps")])
    if above is not None and above.s == 0:
        why = f"Assumption 2 is not decided even with {what} at their centres (s = 0: {above.method})"
    else:
        why = (f"Assumption 2 is proved at s = 0 only; at s = {ev['s_failed']} ({_says(cond, names, above.s)}) "
               f"it is {'refuted' if above.witness is not None else 'not decided'} ({above.method}), and the "
               "bisection stopped there")
        if "refuted" in ev:
            why += f"; it is refuted at s = {ev['refuted']['s']} ({refuted.method})"
    return _claim(ClaimStatus.INCONCLUSIVE, f"the envelope of Assumption 2 scaling {what}", base, ev, why, start,
                  list(_TRUSTED))
