"""Checker of the ``assumption_2_envelope`` claim (SPEC.md, section assumption_2_envelope).

The condition is re-derived from the design (:mod:`mrverify.check.assumption2.derive`)
and compared with the stated one. The scaling is applied here, in exact rationals: each
scaled variable's range [lo, hi] of D or V becomes [c + s (lo - c), c + s (hi - c)], c the
point of [lo, hi] nearest 0. Then, with the checker's own functions of ``assumption_2``:

* ``proved``: the proof at s_proved (0 < s_proved <= 1) verifies for the scaled condition: its
  root box contains D_s x (box of S_e) x V_s and its tree has every leaf closed and verified,
  or its SOS identity verifies with the scaled box constraints; below 1, s_failed lies in
  (s_proved, 1], and a witness there, if given, is proved within D_{s_failed} x V_{s_failed};
  ``trusted`` must say that the closed loop stays in D_s and V_s (nothing proves it);
* ``failed``: s_failed = 0 and the witness is proved with every scaled variable at its centre;
* ``inconclusive``: a ``remaining`` text, no proof, and a witness (if any) proved at s_failed > 0.

An optional ``refuted`` (the least scaling refuted, above s_proved and s_failed) is proved the
same way, within D and V scaled at its s.
"""

from __future__ import annotations

import dataclasses
from fractions import Fraction

import sympy

from mrverify.check._exact import CheckFailure, q, within
from mrverify.check.assumption2.condition import derived_for
from mrverify.check.assumption2.derive import Derived
from mrverify.check.assumption2.leaves import Evaluator, root_problem, walk_tree, witness_problem
from mrverify.check.assumption2.sos import check_sos
from mrverify.check.claims._common import verdict_of
from mrverify.check.verdict import Verdict

__all__ = ["check", "scale", "verify"]


def _centre(lo: Fraction, hi: Fraction) -> Fraction:
    return min(max(Fraction(0), lo), hi)


def scale(der: Derived, names: list[str], s: Fraction) -> Derived:
    """``der`` with the named x and v ranges shrunk by s towards their centres (exactly)."""
    lower, upper = list(der.lower), list(der.upper)
    for n in names:
        i = der.names.index(n)
        c = _centre(lower[i], upper[i])
        lower[i], upper[i] = c + s * (lower[i] - c), c + s * (upper[i] - c)
    return dataclasses.replace(der, lower=tuple(lower), upper=tuple(upper))


def _q(x: Fraction) -> str:
    return f"{x.numerator}/{x.denominator}" if x.denominator != 1 else str(x.numerator)


def _opt(s) -> Fraction | None:
    return None if s is None else q(s)


def _witness_problem(der: Derived, witness: dict) -> None:
    witness_problem(Evaluator(der), witness, list(zip(der.lower, der.upper, strict=True)))


def _proof_problem(der: Derived, proof: dict, workers: int, dask: str | None) -> str:
    """What the proof at one scaling verifies; a :class:`CheckFailure` names what fails."""
    root = [(q(lo, "proof.box"), q(hi, "proof.box")) for lo, hi in proof["box"]]
    with within("proof.box: ", key="proof"):
        root_problem(der, root)
    said = []
    if "tree" in proof:
        with within("proof.tree: ", key="proof"):
            leaves, opened = walk_tree(Evaluator(der), proof["tree"], root, workers=workers, dask=dask)
        if opened:
            raise CheckFailure(f"proof.tree: {opened} leaves are open", key="proof.tree")
        said.append(f"{leaves} leaves verified; they cover the scaled domain")
    if "sos" in proof:
        with within("proof.sos: ", key="proof"):
            check_sos(der, proof["sos"])
        said.append("the SOS identity and Gram matrices verified exactly")
    if not said:
        raise CheckFailure("proof needs a tree or an SOS certificate", key="proof")
    return "; ".join(said)


def _scaled_names(ev: dict, der: Derived) -> list[str]:
    names = list(ev["scaled"])
    if not names or len(set(names)) != len(names):
        raise CheckFailure("scaled must name distinct variables", key="evidence.scaled")
    for n in names:
        if n not in der.names or n[0] not in "xv":
            raise CheckFailure(f"scaled: {n!r} is not an x or v variable of the condition",
                               key="evidence.scaled")
    centres = [_q(_centre(der.lower[der.names.index(n)], der.upper[der.names.index(n)])) for n in names]
    if [_q(q(c, "centre")) for c in ev["centre"]] != centres:
        raise CheckFailure(f"centre {ev['centre']} is not the points nearest 0 of the ranges ({centres})",
                           key="evidence.centre")
    return names


def check(claim: dict, design, *, workers: int = 1, dask: str | None = None) -> str:
    """The message for an ``assumption_2_envelope`` claim against ``design`` (leaves on
    ``workers`` or ``dask``); a :class:`CheckFailure` rejects it."""
    done, der = derived_for(claim, design)
    if done is not None:
        return done
    status, ev = claim.get("status"), claim["evidence"]
    names = _scaled_names(ev, der)
    s_p, s_f, witness, proof = _opt(ev["s_proved"]), _opt(ev["s_failed"]), ev["witness"], ev.get("proof")
    if status == "proved":
        if s_p is None or not 0 < s_p <= 1 or proof is None:
            raise CheckFailure("proved needs 0 < s_proved <= 1 and its proof", key="evidence.s_proved")
        if not any("D_s" in t and "V_s" in t for t in claim.get("trusted", [])):
            raise CheckFailure("a proved envelope must list under trusted that the loop stays in D_s and V_s",
                               key="trusted")
        if s_p == 1 and (s_f is not None or witness is not None):
            raise CheckFailure("s_proved = 1 leaves no s_failed and no witness", key="evidence.s_failed")
        if s_p < 1 and (s_f is None or not s_p < s_f <= 1):
            raise CheckFailure("s_failed must lie in (s_proved, 1]", key="evidence.s_failed")
    elif proof is not None or ev.get("ranges") is not None or s_p is not None:
        raise CheckFailure(f"a {status} claim carries no s_proved, ranges or proof", key="evidence")
    elif status == "failed" and (s_f != 0 or witness is None):
        raise CheckFailure("failed needs s_failed = 0 and a witness there (the scaled variables at their "
                           "centres)", key="evidence.s_failed")
    elif status == "inconclusive" and witness is not None and not (s_f is not None and 0 < s_f <= 1):
        raise CheckFailure("a witness of an inconclusive claim must be at 0 < s_failed <= 1",
                           key="evidence.s_failed")
    said = []
    if proof is not None:
        scaled = scale(der, names, s_p)
        want = {n: [_q(scaled.lower[der.names.index(n)]), _q(scaled.upper[der.names.index(n)])] for n in names}
        got = {n: [_q(q(a, "ranges")), _q(q(b, "ranges"))] for n, (a, b) in ev["ranges"].items()}
        if got != want:
            raise CheckFailure(f"ranges {ev['ranges']} are not the ranges at s_proved = {_q(s_p)} ({want})",
                               key="evidence.ranges")
        with within(f"at s_proved = {_q(s_p)}: ", key="evidence"):
            msg = _proof_problem(scaled, proof, workers, dask)
        said.append(f"at s = {_q(s_p)}: {msg}")
    if witness is not None:
        with within(f"witness ({witness['kind']}) at s_failed = {_q(s_f)}: ", key="evidence.witness"):
            _witness_problem(scale(der, names, s_f), witness)
        said.append(f"at s = {_q(s_f)}: {witness['kind']} witness verified (the QP is infeasible there)")
    refuted = ev.get("refuted")
    if refuted is not None:
        s_r = q(refuted["s"], "refuted.s")
        if not (s_r <= 1 and (s_f is None or s_f < s_r) and (s_p is None or s_p < s_r)):
            raise CheckFailure("refuted.s must lie above s_proved and s_failed, at most 1",
                               key="evidence.refuted.s")
        with within(f"refuted.witness ({refuted['witness']['kind']}) at s = {_q(s_r)}: ",
                    key="evidence.refuted.witness"):
            _witness_problem(scale(der, names, s_r), refuted["witness"])
        said.append(f"at s = {_q(s_r)}: {refuted['witness']['kind']} witness verified")
    if status == "inconclusive":
        said.append("not proved: " + claim["remaining"][:80])
    return "; ".join(said)


#: Exceptions that mean evidence of the wrong shape (a rejection, not an internal error).
_MALFORMED = (KeyError, TypeError, ValueError, ZeroDivisionError, IndexError, sympy.SympifyError)


def verify(claim: dict, ctx) -> Verdict:
    """SPEC.md interface: the Verdict on ``claim`` (never raises for a bad certificate)."""
    return verdict_of(check, claim, ctx, _MALFORMED)
