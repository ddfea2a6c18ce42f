"""The ``sampled_data`` claim: Assumption 2 with the zero-order-hold margin.

The low level computes u at the samples t_k (period dt) and holds it; v is held by
the planner. Following Breeden, Garg and Panagou (IEEE L-CSS 2022): if at every
sample ``psi(z_k) + a(z_k) u_k >= nu`` and, on the region the state can reach within
one period, ``|d/dt z_i| <= M_i`` and ``|d psi/d z_i| + u_max |d a/d z_i| <= L_i``, then
on the whole period ``psi(z(t)) + a(z(t)) u_k >= psi(z_k) + a(z_k) u_k - dt sum_i L_i M_i``,
so ``nu = dt sum_i L_i M_i`` keeps h_e (and h_x) invariant on the flow.

The region is D for x (the closed loop staying in D is trusted, as for
``assumption_2``), V for v, U for u, and the error box widened by ``delta_i >= M_i dt``
for e (the error may leave S_e's box within a period only by that much). Bounds are
arb enclosures maximised over a uniform grid of cells. Then branch and bound proves
``psi - nu + a u >= 0`` on I within D (needs U bounded: with U = R the QP's input has
no bound and the margin is infinite).

The low level enforces the rows with the design's ``low_level.sampled_data_margin``
m. When m is a number >= every nu, the tree is of ``psi - m + a u >= 0`` (what the
low level enforces), the evidence says ``low_level_margin = m`` and the low level's
tightening is no longer trusted; otherwise (m below nu, or ``"auto"``, a float the
controller computes) the tightening by nu stays a trusted condition.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import time
from fractions import Fraction

import sympy
from flint import arb

from mrverify.certify.assumption2.arbeval import Enclosure
from mrverify.certify.assumption2.bnb import Budget, branch_and_bound
from mrverify.certify.assumption2.condition import STAYS_IN_DOMAIN, Condition, Row
from mrverify.certify.assumption2.domain import decide_domain, flows_use_dropped_x
from mrverify.certify.exact import design_number
from mrverify.errors import ClaimStatus
from mrverify.exact import arb_hull, arb_to_fraction, qs, to_arb, to_sympy

__all__ = ["Margin", "auto_margin", "controller_margin", "design_margin", "sampled_margin", "sampled_data_claim"]


def _up(x: arb) -> Fraction:
    """A rational upper bound (6 significant digits, rounded up) of a finite ball."""
    if not x.is_finite():
        raise ArithmeticError("an enclosure is not finite")
    q = arb_to_fraction(x.upper())
    if q <= 0:
        return Fraction(0)
    k = 6 - 1 - math.floor(math.log10(q))
    scale = Fraction(10) ** k
    return Fraction(math.ceil(q * scale)) / scale


def _low_level_period(design) -> Fraction:
    """The low-level period as the design file wrote it."""
    return design_number(design, "timing.low_level_period", design.low_level_period)


@dataclasses.dataclass(frozen=True)
class Margin:
    """The rigorous sampled-data margin of one condition and the bounds it rests on."""

    dt: Fraction
    u_max: Fraction
    cells: int
    delta: tuple[Fraction, ...]
    M: tuple[Fraction, ...]
    L: dict
    nu: dict


def _region(cond: Condition, delta):
    lo = [a - d for a, d in zip(cond.lower, delta, strict=True)]
    hi = [b + d for b, d in zip(cond.upper, delta, strict=True)]
    return lo, hi


def _bounds(cond: Condition, lo, hi, cells: int, u_max: Fraction):
    """(M, L) over the region [lo, hi] (kept variables), maximised over the grid."""
    kept = list(cond.symbols)
    flows = [cond.flow.get(s.name, sympy.Integer(0)) for s in kept]
    extra = sorted({s for f in flows for s in f.free_symbols} - set(kept), key=lambda s: s.name)
    u_syms = [s for s in extra if s.name.startswith("u_")]
    dropped = [s for s in extra if not s.name.startswith("u_")]
    flow_enc = Enclosure(kept + dropped + u_syms, flows)
    exprs = [r.psi for r in cond.rows] + [r.a[0] for r in cond.rows]
    grad_enc = Enclosure(kept, exprs)
    fixed = [arb_hull(*cond.domain[s.name]) for s in dropped]
    fixed += [arb_hull(cond.u_lower[0], cond.u_upper[0])] * len(u_syms)
    n, m = len(kept), len(cond.rows)
    M = [Fraction(0)] * n
    L = [[Fraction(0)] * n for _ in range(m)]
    U = to_arb(u_max)
    edges = [[lo[i] + (hi[i] - lo[i]) * Fraction(k, cells) for k in range(cells + 1)] for i in range(n)]
    for idx in itertools.product(range(cells), repeat=n):
        clo = [edges[i][k] for i, k in enumerate(idx)]
        chi = [edges[i][k + 1] for i, k in enumerate(idx)]
        X = [arb_hull(a, b) for a, b in zip(clo, chi, strict=True)]
        fv = flow_enc._f(*(X + fixed))
        for i in range(n):
            M[i] = max(M[i], _up(abs(fv[i])))
        G = grad_enc._g(*X)
        for r in range(m):
            for i in range(n):
                g = abs(G[r * n + i]) + U * abs(G[(m + r) * n + i])
                L[r][i] = max(L[r][i], _up(g))
    return M, L


def sampled_margin(cond: Condition, dt: Fraction, *, max_cells: int = 4096) -> Margin:
    """The margin nu per row (see the module docstring); U must be bounded."""
    if cond.u_lower[0] is None or cond.u_upper[0] is None:
        raise ValueError("the sampled-data margin needs U bounded")
    u_max = max(abs(cond.u_lower[0]), abs(cond.u_upper[0]))
    cells = max(1, int(max_cells ** (1 / cond.dim)))
    is_e = [n.startswith("e_") for n in cond.names]
    delta = [Fraction(0)] * cond.dim
    for _ in range(6):
        M, L = _bounds(cond, *_region(cond, delta), cells, u_max)
        need = [mi * dt if e else Fraction(0) for mi, e in zip(M, is_e, strict=True)]
        if all(nd <= d for nd, d in zip(need, delta, strict=True)):
            break
        delta = [2 * nd for nd in need]
    else:
        raise ArithmeticError("the widened region did not settle")
    nu = {r.name: sum((li * mi for li, mi in zip(L[k], M, strict=True)), Fraction(0)) * dt
          for k, r in enumerate(cond.rows)}
    return Margin(dt, u_max, cells, tuple(delta), tuple(M), {r.name: tuple(L[k]) for k, r in enumerate(cond.rows)},
                  nu)


def design_margin(design) -> Fraction | None:
    """The design's ``low_level.sampled_data_margin`` exactly as written (None for ``"auto"``)."""
    if design.low_level.sampled_data_margin == "auto":
        return None
    return Fraction(design.exact.get("low_level.sampled_data_margin", 0))


def auto_margin(design) -> float:
    """The low level's margin for ``"auto"``: the largest certified nu, rounded up to a float.

    Raises
    ------
    UnsupportedDesign
        When the condition cannot be derived or U is unbounded (no finite margin).
    """
    from mrverify.certify.assumption2.condition import derive_condition
    from mrverify.errors import UnsupportedDesign

    cond = derive_condition(design)
    if len(cond.u_lower) != 1 or cond.u_lower[0] is None or cond.u_upper[0] is None:
        raise UnsupportedDesign("low_level.sampled_data_margin",
                                'a number: "auto" needs U bounded (one input) for a finite margin')
    nu = max(sampled_margin(cond, _low_level_period(design)).nu.values())
    up = float(nu)
    return up if Fraction(up) >= nu else math.nextafter(up, math.inf)


def controller_margin(design, controller: str) -> float | None:
    """The ``sampled_data_margin`` to pass to ``build_controller``: nu for ``"auto"`` when the
    strategy ``controller`` runs a low level (whichever is registered), else None."""
    from mrverify.control.registry import strategy

    if strategy(controller).low_level is None or design.low_level.sampled_data_margin != "auto":
        return None
    return auto_margin(design)


def with_margin(cond: Condition, nu: dict) -> Condition:
    """``cond`` with every row's psi lowered by its margin."""
    rows = tuple(Row(r.name, r.a, r.psi - to_sympy(nu[r.name]))
                 for r in cond.rows)
    return dataclasses.replace(cond, rows=rows)


#: Trusted unless the design's margin is a number >= every nu (then the evidence says so).
TIGHTENING = ("the low level tightens its CBF rows by nu (low_level.sampled_data_margin): the design's margin "
              "is \"auto\" (a float the controller computes) or below nu")

HELD = "v is held between planner updates"
ARB = "python-flint's arb ball arithmetic is correct"


def trusted_items(*, domain_proved: bool, margin_used: bool) -> list[str]:
    """What a ``sampled_data`` claim takes on trust: that x stays in D unless I (and the flows'
    x variables) are proved to lie in D; the low level's tightening unless the design's margin
    is a number >= every nu (``evidence.low_level_margin``); the held v; the ball arithmetic."""
    return ([] if domain_proved else [STAYS_IN_DOMAIN]) + ([] if margin_used else [TIGHTENING]) + [HELD, ARB]


_STATEMENT = {
    "words": ("with u computed at the samples of period dt and held (zero-order hold), and every CBF row "
              "tightened by its margin nu (psi - nu + a u >= 0 at the samples), h_e (and h_x) stay "
              "nonnegative on the flow; and such a u in U exists for every z in I within D and v in V"),
    "symbols": "nu_i = dt sum_j L_ij M_j;  forall z in I within D, v in V: exists u in U: psi_i - nu_i + a_i u >= 0",
}


def sampled_data_claim(design, cond: Condition | None, *, budget: Budget | None = None) -> dict:
    """The ``sampled_data`` claim dict (inconclusive, with the reason, where it cannot be done)."""
    start = time.perf_counter()
    proved = cond is not None and decide_domain(cond).proved and not flows_use_dropped_x(cond)
    base = {"id": "sampled_data", "statement": _STATEMENT, "depends_on": ["assumption_2"],
            "trusted": trusted_items(domain_proved=proved, margin_used=False)}
    if cond is None or len(cond.u_lower) != 1 or cond.u_lower[0] is None or cond.u_upper[0] is None:
        base["trusted"] = trusted_items(domain_proved=False, margin_used=False)   # no evidence: kept
        return {**base, "status": ClaimStatus.INCONCLUSIVE, "method": "none", "seconds": time.perf_counter() - start,
                "evidence": {}, "remaining": ("the margin needs a bound on u: U is unbounded and no bound on the "
                                              "QP's solution is proved, so the zero-order hold is not covered")}
    mg = sampled_margin(cond, _low_level_period(design))
    m = design_margin(design)
    used = m is not None and all(m >= v for v in mg.nu.values())
    shift = {r: m for r in mg.nu} if used else mg.nu
    res = branch_and_bound(with_margin(cond, shift), budget or Budget(boxes=50_000, seconds=30))
    ev = {"box": [[qs(a), qs(b)] for a, b in zip(cond.lower, cond.upper, strict=True)],
          "dt": qs(mg.dt), "u_max": qs(mg.u_max), "cells": mg.cells, "delta": [qs(d) for d in mg.delta],
          "M": [qs(x) for x in mg.M], "L": {k: [qs(x) for x in v] for k, v in mg.L.items()},
          "nu": {k: qs(v) for k, v in mg.nu.items()}, "tree": list(res.nodes), "counts": dict(res.counts)}
    if used:
        # the low level enforces psi + a u >= m >= nu at the samples (mrverify.control.low_level.lie)
        ev["low_level_margin"] = qs(m)
        base["trusted"] = trusted_items(domain_proved=proved, margin_used=True)
    method = ("Lipschitz margin of the zero-order hold (arb bounds over a grid), then interval branch and "
              "bound on the tightened rows")
    if res.witness is None and res.counts["open"] == 0:
        status, remaining = ClaimStatus.PROVED, None
    else:
        status = ClaimStatus.INCONCLUSIVE
        remaining = (f"with nu = {ev['nu']}" + (f" and the low level's margin {ev['low_level_margin']}" if used else "")
                     + f", {res.counts['open']} boxes are open"
                     + (" (a counterexample with the margin exists; the margin may be conservative)"
                        if res.witness is not None else ""))
        # nothing rests on an incomplete tree: one open leaf (the root) keeps the file small
        ev["tree"] = [{"leaf": "open", "box": ev["box"]}]
    return {**base, "status": status, "method": method, "seconds": time.perf_counter() - start,
            "evidence": ev, "remaining": remaining}
