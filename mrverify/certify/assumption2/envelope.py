"""Where Assumption 2 fails: the failure at the equilibrium and the operating envelope.

:func:`restrict` fixes or narrows variables of a condition (``x = 0, v = 0`` is the
planner at rest at the equilibrium). A counterexample proved there lies in every
envelope of the form ``|v| <= s v_max``, ``|theta| <= theta*`` (each contains 0), so
no such envelope exists: :func:`equilibrium_witness` certifies that. When there is
none, :func:`envelope` bisects the scaling s of chosen x and v variables (each range
shrunk by s towards its centre, the point of the range nearest 0), each step decided
by the same proofs (SOS or branch and bound) or refuted by a proved witness
(:func:`decide_step`). The scaled boxes are nested, so a proof at s covers every
smaller s and a witness at s lies in every larger one.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable, Iterable
from fractions import Fraction

import numpy as np
import scipy.linalg
import sympy

from mrverify.certify.assumption2.arbeval import Enclosure
from mrverify.certify.assumption2.bnb import (
    FRONTIER,
    Budget,
    SearchResult,
    branch_and_bound,
    layout,
)
from mrverify.certify.assumption2.condition import Condition, Row
from mrverify.certify.assumption2.propose import propose_witness
from mrverify.certify.assumption2.sos import sos_certificate
from mrverify.certify.assumption2.witness import Witness
from mrverify.errors import ClaimStatus
from mrverify.exact import to_sympy

__all__ = ["Bisection", "Step", "centre", "decide", "decide_step", "envelope", "equilibrium_witness",
           "linear_margin", "restrict", "scaled", "scaled_box"]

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
    fixed = {s: to_sympy(a)
             for s, a, b in zip(cond.symbols, lo, hi, strict=True) if a == b}
    keep = [i for i, s in enumerate(cond.symbols) if s not in fixed]
    rows = tuple(Row(r.name, tuple(sympy.expand(x.xreplace(fixed)) for x in r.a), sympy.expand(r.psi.xreplace(fixed)))
                 for r in cond.rows)
    return dataclasses.replace(
        cond, names=tuple(cond.names[i] for i in keep), symbols=tuple(cond.symbols[i] for i in keep),
        lower=tuple(lo[i] for i in keep), upper=tuple(hi[i] for i in keep), rows=rows,
        h_e=cond.h_e.xreplace(fixed), h_x=None if cond.h_x is None else cond.h_x.xreplace(fixed),
        dropped=cond.dropped + tuple(f"{s.name}={fixed[s]}" for s in fixed))


def centre(lo: Fraction, hi: Fraction) -> Fraction:
    """The point of [lo, hi] nearest 0: the centre the envelope's ranges shrink towards."""
    return min(max(Fraction(0), lo), hi)


def scaled_box(lo: Fraction, hi: Fraction, s: Fraction) -> tuple[Fraction, Fraction]:
    """``[c + s (lo - c), c + s (hi - c)]`` with c = :func:`centre` (``s lo, s hi`` when 0 is inside)."""
    c = centre(lo, hi)
    return c + s * (lo - c), c + s * (hi - c)


def _names(cond: Condition, prefix: str | Iterable[str]) -> list[str]:
    pre = (prefix,) if isinstance(prefix, str) else tuple(prefix)
    return [n for n in cond.names if n.startswith(pre)]


def scaled(cond: Condition, s: Fraction, *, prefix: str | Iterable[str] = (), names: Iterable[str] = ()) -> Condition:
    """The variables named (or starting with ``prefix``: ``"v_"``, ``("x_", "v_")``) scaled by s.

    Each range shrinks towards its :func:`centre`; at s = 0 the variables are substituted
    by their centres and removed (:func:`restrict`), for s > 0 they are kept, so the
    condition has the same variables as ``cond``.
    """
    chosen = set(_names(cond, prefix) if prefix else ()) | set(names)
    bounds = {n: scaled_box(lo, hi, Fraction(s)) for n, lo, hi in zip(cond.names, cond.lower, cond.upper, strict=True)
              if n in chosen}
    if s == 0:
        return restrict(cond, bounds)
    lo = tuple(bounds.get(n, (a, b))[0] for n, a, b in zip(cond.names, cond.lower, cond.upper, strict=True))
    hi = tuple(bounds.get(n, (a, b))[1] for n, a, b in zip(cond.names, cond.lower, cond.upper, strict=True))
    domain = {**cond.domain, **bounds}
    return dataclasses.replace(cond, lower=lo, upper=hi, domain=domain)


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


@dataclasses.dataclass(frozen=True)
class Step:
    """One decided condition: its status and the evidence the status rests on.

    ``status`` is ``"proved"`` (``sos`` or a closed ``tree`` in ``search``), ``"failed"``
    (``witness``, in the condition's variables) or ``"inconclusive"``.
    """

    s: Fraction
    status: ClaimStatus
    method: str
    seconds: float
    sos: dict | None = None
    search: SearchResult | None = None
    witness: Witness | None = None


def decide_step(cond: Condition, budget: Budget, *, s: Fraction = Fraction(1), workers: int = 1,
                dask: str | None = None) -> Step:
    """Decide ``cond``: a proved witness (float search, then arb), else SOS, else branch and bound.

    ``budget.seconds`` bounds the whole step: branch and bound gives each of its (at most
    2**FRONTIER) subtrees the seconds of one, so the share of a subtree is that many seconds
    divided by the subtrees one worker runs in turn.
    """
    start = time.perf_counter()
    enc = Enclosure(cond.symbols, layout(cond))
    found = next((p.witness for p in propose_witness(cond, enc) if p.witness is not None), None)
    if found is not None:
        return Step(s, ClaimStatus.FAILED, f"{found.kind} witness", time.perf_counter() - start, witness=found)
    sos, _ = sos_certificate(cond)
    if sos is not None:
        return Step(s, ClaimStatus.PROVED, "sum of squares", time.perf_counter() - start, sos=sos)
    rounds = -(-(2 ** FRONTIER) // max(1, workers)) if dask is None else 1
    share = dataclasses.replace(budget, seconds=max(0.5, (budget.seconds - (time.perf_counter() - start)) / rounds))
    res = branch_and_bound(cond, share, workers=workers, dask=dask)
    secs = time.perf_counter() - start
    if res.witness is not None:
        return Step(s, ClaimStatus.FAILED, f"{res.witness.kind} witness (branch and bound)", secs, witness=res.witness)
    leaves = sum(v for k, v in res.counts.items() if k != "split")
    if res.counts["open"] == 0:
        return Step(s, ClaimStatus.PROVED, f"branch and bound ({leaves} leaves closed)", secs, search=res)
    return Step(s, ClaimStatus.INCONCLUSIVE, f"branch and bound: {res.counts['open']} of {leaves} leaves open", secs,
                search=res)


def decide(cond: Condition, budget: Budget) -> ClaimStatus:
    """``"proved"``, ``"failed"`` or ``"inconclusive"`` for one condition (each status proved)."""
    return decide_step(cond, budget).status


_STEP_BUDGET = Budget(boxes=20_000, seconds=20)


@dataclasses.dataclass(frozen=True)
class Bisection:
    """The outcome of :func:`envelope`.

    ``proved``: the step at the largest scaling proved (None when none is);
    ``above``: the step at the least scaling not proved above it (None when s = 1 is proved);
    ``steps``: every step in the order decided.
    """

    names: tuple[str, ...]
    proved: Step | None
    above: Step | None
    steps: tuple[Step, ...]

    @property
    def refuted(self) -> Step | None:
        """The step at the least scaling refuted by a witness (None when none is)."""
        return min((st for st in self.steps if st.witness is not None), key=lambda st: st.s, default=None)


def envelope(cond: Condition, *, prefix: str | Iterable[str] = (), names: Iterable[str] = (), steps: int = 6,
             budget: Budget = _STEP_BUDGET, seconds: float = 60.0, workers: int = 1, dask: str | None = None,
             progress: Callable[[Step], None] | None = None) -> Bisection:
    """Bisect the scaling s in [0, 1] (to ``1/2**steps``) of the chosen variables with Assumption 2 proved.

    First s = 0 (the chosen variables at their centres): a witness there refutes every
    envelope of this form (``proved = None``, ``above`` the failed step at 0); not proved
    there, the bisection stops (``above`` that step). Then s = 1, then the bisection. It
    also stops when fewer than ``budget.seconds`` of the ``seconds`` allowed are left, so
    the resolution may be coarser than ``1/2**steps``.
    """
    chosen = tuple(dict.fromkeys(list(_names(cond, prefix) if prefix else []) + list(names)))
    start = time.perf_counter()
    done: list[Step] = []

    def run(s: Fraction) -> Step:
        left = max(1.0, seconds - (time.perf_counter() - start))
        bud = dataclasses.replace(budget, seconds=min(budget.seconds, left))
        step = decide_step(scaled(cond, s, names=chosen), bud, s=s, workers=workers, dask=dask)
        log.info("envelope: s = %s: %s (%s, %.1f s)", s, step.status, step.method, step.seconds)
        done.append(step)
        if progress is not None:
            progress(step)
        return step

    def result(proved: Step | None, above: Step | None) -> Bisection:
        return Bisection(chosen, proved, above, tuple(done))

    rest = run(Fraction(0))
    if rest.status != ClaimStatus.PROVED:
        return result(None, rest)
    full = run(Fraction(1))
    if full.status == ClaimStatus.PROVED:
        return result(full, None)
    lo, hi = None, full
    lo_s, hi_s = Fraction(0), Fraction(1)
    for _ in range(steps):
        if seconds - (time.perf_counter() - start) < budget.seconds:
            log.info("envelope: time budget (%.0f s) reached; resolution %s", seconds, hi_s - lo_s)
            break
        mid = (lo_s + hi_s) / 2
        step = run(mid)
        if step.status == ClaimStatus.PROVED:
            lo, lo_s = step, mid
        else:
            hi, hi_s = step, mid
    return result(lo, hi)
