"""Checker of the ``sampled_data`` claim (SPEC.md, section sampled_data).

The margin nu of the zero-order hold is re-verified from the checker's own
derivation: dt is the design's low-level period, u_max bounds U, and on every cell
of the stated uniform grid over the region (the root box, errors widened by
delta), ``|d/dt z_i| <= M_i`` and ``|d psi_r/d z_i| + u_max |d a_r/d z_i| <= L_ri``
(arb, natural extension); ``delta_i >= M_i dt`` for errors and
``nu_r >= dt sum_i L_ri M_i`` exactly. Then the tree of the tightened rows
``psi_r - nu_r + a_r u >= 0`` is walked like an ``assumption_2`` tree. With
``low_level_margin`` m (the low level's tightening, no longer trusted), m must be
the design's ``low_level.sampled_data_margin`` exactly, ``m >= nu_r`` for every row,
and the tree is of ``psi_r - m + a_r u >= 0``; without it, the tightening must be
listed as trusted.
"""

from __future__ import annotations

import dataclasses
import itertools
from fractions import Fraction

import sympy
from flint import arb, fmpq

from mrverify.check._exact import CheckFailure, q, upper_fmpq, within
from mrverify.check.assumption2.arb import Tape, q_ball, q_hull
from mrverify.check.assumption2.derive import derive
from mrverify.check.assumption2.domain import check_domain
from mrverify.check.assumption2.leaves import Evaluator, root_problem, walk_tree
from mrverify.check.claims._common import verdict_of
from mrverify.check.verdict import Verdict

__all__ = ["check", "verify"]

_MAX_CELLS = 200_000


def _ub(x: arb) -> fmpq | None:
    """The exact upper end of ``x`` (None when it is not finite), as an fmpq."""
    return upper_fmpq(x) if x.is_finite() else None


def _grid_problem(der, ev, region, M, L, u_max) -> None:
    """Check the bounds M and L on every cell of the grid over ``region`` (a :class:`CheckFailure` if not)."""
    kept = list(der.symbols)
    flows = []
    for s in kept:
        flows.append(der.flow.get(s.name, sympy.Integer(0)))
    extra = sorted({t for f in flows for t in f.free_symbols} - set(kept), key=lambda t: t.name)
    fixed = []
    for t in extra:
        if t.name.startswith("u_"):
            fixed.append(q_hull(der.u_lower, der.u_upper))
        elif t.name in der.domain and None not in der.domain[t.name]:
            fixed.append(q_hull(*der.domain[t.name]))
        else:
            raise CheckFailure(f"a flow depends on {t.name}, which has no bounded range", key="evidence.M")
    flow_tape = Tape(kept + extra, flows)
    m = len(der.row_names)
    grad_tape = Tape(kept, [sympy.diff(e, s) for e in list(der.row_psi) + list(der.row_a) for s in kept])
    n, k = len(kept), int(ev["cells"])
    if k ** n > _MAX_CELLS:
        raise CheckFailure(f"{k}^{n} cells is more than the checker evaluates ({_MAX_CELLS})",
                           key="evidence.cells")
    U = q_ball(u_max)
    M_q = [fmpq(v.numerator, v.denominator) for v in M]
    L_q = {name: [fmpq(v.numerator, v.denominator) for v in L[name]] for name in der.row_names}
    edges = [[lo + (hi - lo) * Fraction(j, k) for j in range(k + 1)] for lo, hi in region]
    for idx in itertools.product(range(k), repeat=n):
        X = [q_hull(edges[i][j], edges[i][j + 1]) for i, j in enumerate(idx)]
        fv = flow_tape.run(X + fixed)
        for i in range(n):
            ub = _ub(abs(fv[i]))
            if ub is None or ub > M_q[i]:
                raise CheckFailure(f"cell {list(idx)}: |d/dt {der.names[i]}| <= M[{i}] is not proved",
                                   key=f"evidence.M[{i}]")
        G = grad_tape.run(X)
        for r, name in enumerate(der.row_names):
            for i in range(n):
                ub = _ub(abs(G[r * n + i]) + U * abs(G[(m + r) * n + i]))
                if ub is None or ub > L_q[name][i]:
                    raise CheckFailure(f"cell {list(idx)}: the bound L[{name}][{i}] is not proved",
                                       key=f"evidence.L[{name}][{i}]")


def _shift(claim: dict, design, nu: dict) -> dict:
    """The offsets of the tree's rows: the low level's margin when the evidence states it, else nu."""
    ev = claim["evidence"]
    if "low_level_margin" not in ev:
        if not any("low_level.sampled_data_margin" in str(t) for t in claim.get("trusted", [])):
            raise CheckFailure("without low_level_margin the low level's tightening by nu must be listed "
                               "as trusted", key="trusted")
        return nu
    m = q(ev["low_level_margin"], "low_level_margin")
    written = design.exact.get("low_level.sampled_data_margin")
    if design.low_level.sampled_data_margin == "auto" or written is None or Fraction(written) != m:
        raise CheckFailure("low_level_margin is not the design's low_level.sampled_data_margin",
                           key="evidence.low_level_margin")
    for r, v in nu.items():
        if m < v:
            raise CheckFailure(f"low_level_margin is below nu[{r}]: the low level does not tighten its "
                               "rows enough", key="evidence.low_level_margin")
    return {r: m for r in nu}


def check(claim: dict, design, *, workers: int = 1, dask: str | None = None) -> str:
    """The message for a ``sampled_data`` claim against ``design``; a :class:`CheckFailure` rejects it."""
    status, ev = claim.get("status"), claim.get("evidence", {})
    if not ev:
        if status == "proved":
            raise CheckFailure("proved needs evidence", key="evidence")
        if status != "inconclusive":
            raise CheckFailure("failed is not accepted for sampled_data (the margin is an upper bound)",
                               key="status")
        if not claim.get("remaining"):
            raise CheckFailure("no evidence", key="remaining")
        return "no evidence"
    if status == "failed":
        raise CheckFailure("failed is not accepted for sampled_data (the margin is an upper bound)",
                           key="status")
    try:
        der = derive(design)
    except (ValueError, ZeroDivisionError, TypeError) as exc:
        raise CheckFailure(f"the checker cannot re-derive the condition: {exc}", key="design") from None
    if der.u_lower is None or der.u_upper is None:
        raise CheckFailure("the margin needs U bounded", key="design")
    dt = q(ev["dt"], "dt")
    if der.low_level_period is None or dt != der.low_level_period:
        raise CheckFailure("dt is not the design's low-level period", key="evidence.dt")
    u_max = q(ev["u_max"], "u_max")
    if u_max < max(abs(der.u_lower), abs(der.u_upper)):
        raise CheckFailure("u_max does not bound U", key="evidence.u_max")
    root = [(q(a, "box"), q(b, "box")) for a, b in ev["box"]]
    with within(key="evidence"):
        root_problem(der, root)
    check_domain(claim, der, flows=True)
    n = len(der.names)
    delta = [q(x, "delta") for x in ev["delta"]]
    M = [q(x, "M") for x in ev["M"]]
    L = {k: [q(x, "L") for x in v] for k, v in ev["L"].items()}
    nu = {k: q(x, "nu") for k, x in ev["nu"].items()}
    if len(delta) != n or len(M) != n or set(L) != set(der.row_names) or set(nu) != set(der.row_names) \
            or any(len(v) != n for v in L.values()):
        raise CheckFailure("delta, M, L and nu must have one entry per variable and row", key="evidence")
    for name, d, mi in zip(der.names, delta, M, strict=True):
        if name.startswith("e_") and d < mi * dt:
            raise CheckFailure(f"delta of {name} is below M dt: the error may leave the region within a "
                               "period", key="evidence.delta")
    for r in der.row_names:
        if nu[r] < dt * sum((li * mi for li, mi in zip(L[r], M, strict=True)), Fraction(0)):
            raise CheckFailure(f"nu[{r}] is below dt sum_i L_i M_i", key=f"evidence.nu[{r}]")
    shift = _shift(claim, design, nu)
    region = [(lo - d, hi + d) for (lo, hi), d in zip(root, delta, strict=True)]
    _grid_problem(der, ev, region, M, L, u_max)
    shifted = dataclasses.replace(der, row_psi=tuple(
        p - sympy.Rational(shift[r].numerator, shift[r].denominator)
        for r, p in zip(der.row_names, der.row_psi, strict=True)))
    with within(key="evidence"):
        leaves, opened = walk_tree(Evaluator(shifted), ev["tree"], root, workers=workers, dask=dask)
    if status == "proved":
        if opened:
            raise CheckFailure(f"proved with {opened} open leaves", key="evidence.tree")
        return f"margin verified on {int(ev['cells']) ** n} cells; {leaves} leaves verified"
    if not claim.get("remaining"):
        raise CheckFailure("inconclusive needs a remaining text", key="remaining")
    return f"margin verified; {leaves} leaves verified, {opened} open"


#: Exceptions that mean evidence of the wrong shape (a rejection, not an internal error).
_MALFORMED = (KeyError, TypeError, ValueError, ZeroDivisionError, IndexError, ArithmeticError)


def verify(claim: dict, ctx) -> Verdict:
    """SPEC.md interface: the Verdict on ``claim`` (never raises for a bad certificate)."""
    return verdict_of(check, claim, ctx, _MALFORMED)
