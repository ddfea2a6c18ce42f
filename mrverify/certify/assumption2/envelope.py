"""Where Assumption 2 fails: the failure at the equilibrium and the operating envelope.

:func:`restrict` fixes or narrows variables of a condition (``x = 0, v = 0`` is the
planner at rest at the equilibrium). A counterexample proved there lies in every
envelope of the form ``|v| <= s v_max``, ``|theta| <= theta*`` (each contains 0), so
no such envelope exists: :func:`equilibrium_witness` certifies that. When there is
none, :func:`envelope` bisects the scaling of V and of the domain, each step decided
by the same proofs (SOS or branch and bound) or refuted by a proved witness.
"""

from __future__ import annotations

import dataclasses
import logging
from fractions import Fraction

import numpy as np
import scipy.linalg
import sympy

from mrverify.certify.assumption2.arbeval import Enclosure
from mrverify.certify.assumption2.bnb import Budget, branch_and_bound, layout
from mrverify.certify.assumption2.condition import Condition, Row
from mrverify.certify.assumption2.propose import propose_witness
from mrverify.certify.assumption2.sos import sos_certificate
from mrverify.certify.assumption2.witness import Witness

__all__ = ["decide", "envelope", "equilibrium_witness", "linear_margin", "restrict", "scaled"]

log = logging.getLogger(__name__)


def restrict(cond: Condition, bounds: dict[str, tuple[Fraction, Fraction]]) -> Condition:
    """``cond`` with the named variables' ranges replaced.

    A variable given a single point (lo == hi) is substituted exactly and removed, so
    that, for example, ``cos(theta)`` at ``theta = 0`` becomes 1 and the rows polynomial.
    """
    lo, hi = list(cond.lower), list(cond.upper)
    for name, (a, b) in bounds.items():
        i = cond.names.index(name)
        lo[i], hi[i] = Fraction(a), Fraction(b)
    fixed = {s: sympy.Rational(a.numerator, a.denominator)
             for s, a, b in zip(cond.symbols, lo, hi, strict=True) if a == b}
    keep = [i for i, s in enumerate(cond.symbols) if s not in fixed]
    rows = tuple(Row(r.name, tuple(sympy.expand(x.xreplace(fixed)) for x in r.a), sympy.expand(r.psi.xreplace(fixed)))
                 for r in cond.rows)
    return dataclasses.replace(
        cond, names=tuple(cond.names[i] for i in keep), symbols=tuple(cond.symbols[i] for i in keep),
        lower=tuple(lo[i] for i in keep), upper=tuple(hi[i] for i in keep), rows=rows,
        h_e=cond.h_e.xreplace(fixed), h_x=None if cond.h_x is None else cond.h_x.xreplace(fixed),
        dropped=cond.dropped + tuple(f"{s.name}={fixed[s]}" for s in fixed))


def scaled(cond: Condition, s: Fraction, *, prefix: str) -> Condition:
    """The variables starting with ``prefix`` (``"v_"``, ``"x_theta"``...) scaled by s about 0."""
    return restrict(cond, {n: (lo * s, hi * s) for n, lo, hi in zip(cond.names, cond.lower, cond.upper, strict=True)
                           if n.startswith(prefix if isinstance(prefix, str) else tuple(prefix))})


def equilibrium_witness(cond: Condition) -> Witness | None:
    """A proved counterexample with every x and v at 0 (the planner at rest), or None."""
    at_rest = restrict(cond, {n: (Fraction(0), Fraction(0)) for n in cond.names if n[0] in "xv"})
    for p in propose_witness(at_rest, Enclosure(at_rest.symbols, layout(at_rest))):
        if p.witness is not None:
            return p.witness
    return None


def linear_margin(design) -> float:
    """max of e'(Q_e A + A' Q_e) e / e' Q_e e over B' Q_e e = 0 (floats, informative).

    With U = R, at x = 0 and v = 0, psi = -e'(Q_e A + A' Q_e) e on the boundary of S_e where
    L_g h_e = 0, so a positive value is the rate at which h_e falls there whatever u is.
    """
    A, B, Q = design.A, design.B, design.S_e.Q_e
    N = scipy.linalg.null_space((Q @ B).T)
    return float(np.max(scipy.linalg.eigh(N.T @ (Q @ A + A.T @ Q) @ N, N.T @ Q @ N, eigvals_only=True)))


def decide(cond: Condition, budget: Budget) -> str:
    """``"proved"``, ``"failed"`` or ``"inconclusive"`` for one condition (each status proved)."""
    enc = Enclosure(cond.symbols, layout(cond))
    if any(p.witness is not None for p in propose_witness(cond, enc)):
        return "failed"
    if sos_certificate(cond)[0] is not None:
        return "proved"
    res = branch_and_bound(cond, budget)
    if res.witness is not None:
        return "failed"
    return "proved" if res.counts["open"] == 0 else "inconclusive"


_STEP_BUDGET = Budget(boxes=20_000, seconds=20)


def envelope(cond: Condition, *, prefix: str, steps: int = 6, budget: Budget = _STEP_BUDGET):
    """Largest scaling s in [0, 1] (to ``1/2**steps``) of the ``prefix`` variables with Assumption 2 proved.

    Returns ``(s_proved, s_failed)``: proved at ``s_proved`` (0 when not even there), failed or
    not proved at ``s_failed``; ``(None, 0)`` when it fails with those variables at 0.
    """
    if decide(scaled(cond, Fraction(0), prefix=prefix), budget) != "proved":
        return None, Fraction(0)
    lo, hi = Fraction(0), Fraction(1)
    if decide(cond, budget) == "proved":
        return hi, None
    for _ in range(steps):
        mid = (lo + hi) / 2
        if decide(scaled(cond, mid, prefix=prefix), budget) == "proved":
            lo = mid
        else:
            hi = mid
    return lo, hi
