"""``assumption_1``: the reset is affine and f, g are Lipschitz on the verification domain.

The reset is affine by the design format (Delta(x) = T x + p). The checker
differentiates f and each column g_j with sympy (exact rationals), evaluates each
Jacobian entry in arb on every cell of the uniform grid ``splits`` over the domain
box, and requires each enclosure to be finite and inside the stated interval; the
stated Lipschitz constants must bound the ∞-norm implied by the stated intervals.
"""

from __future__ import annotations

import itertools
from fractions import Fraction

import sympy

from mrverify.check._exact import CheckFailure, ball, fmt, lower, q, qvec, upper
from mrverify.check.claims._common import run
from mrverify.check.interval_eval import compile_arb
from mrverify.check.verdict import Verdict

__all__ = ["verify", "MAX_CELLS"]

#: Largest grid the evidence may ask the checker to evaluate, and most ball evaluations.
MAX_CELLS = 20_000
MAX_EVALUATIONS = 400_000


def _intervals(raw, n: int, what: str) -> list[list[tuple[Fraction, Fraction]]]:
    if not isinstance(raw, list) or len(raw) != n or any(
            not isinstance(r, list) or len(r) != n for r in raw):
        raise CheckFailure(f"{what}: expected an {n} x {n} matrix of intervals")
    out = []
    for i, row in enumerate(raw):
        out.append([])
        for j, iv in enumerate(row):
            lo, hi = q(iv[0], f"{what}[{i}][{j}]"), q(iv[1], f"{what}[{i}][{j}]")
            if lo > hi:
                raise CheckFailure(f"{what}[{i}][{j}]: empty interval")
            out[-1].append((lo, hi))
    return out


def _lipschitz(iv) -> Fraction:
    return max(sum(max(abs(lo), abs(hi)) for lo, hi in row) for row in iv)


def _inside(entry, env: dict, where: str) -> None:
    name, fn, (lo, hi) = entry
    value = fn(env)
    if not value.is_finite():
        raise CheckFailure(f"{name}: no finite enclosure on {where}")
    if lower(value) < lo or upper(value) > hi:
        raise CheckFailure(f"{name}: on {where} the enclosure [{float(lower(value)):.6g}, "
                           f"{float(upper(value)):.6g}] is not inside the stated "
                           f"[{fmt(lo)}, {fmt(hi)}]")


def _proved(evidence: dict, ctx) -> str:
    d, design = ctx.data, ctx.design
    n, m = d.n, d.d
    if evidence.get("reset") != "affine":
        raise CheckFailure("evidence.reset: expected 'affine'")
    splits = evidence.get("splits")
    if not isinstance(splits, list) or len(splits) != n:
        raise CheckFailure(f"evidence.splits: expected {n} positive integers")
    cells = 1
    for s in splits:
        cells *= s
    if cells > MAX_CELLS:
        raise CheckFailure(f"evidence.splits: {cells} cells exceed {MAX_CELLS}")
    Jf = _intervals(evidence.get("jacobian_f"), n, "evidence.jacobian_f")
    raw_g = evidence.get("jacobian_g")
    if not isinstance(raw_g, list) or len(raw_g) != m:
        raise CheckFailure(f"evidence.jacobian_g: expected {m} matrices (one per input)")
    Jg = [_intervals(raw_g[k], n, f"evidence.jacobian_g[{k}]") for k in range(m)]
    L_f = q(evidence.get("lipschitz_f"), "evidence.lipschitz_f")
    L_g = qvec(evidence.get("lipschitz_g"), "evidence.lipschitz_g", m)
    if L_f < _lipschitz(Jf):
        raise CheckFailure(f"evidence.lipschitz_f = {fmt(L_f)} is below the ∞-norm bound "
                           f"{fmt(_lipschitz(Jf))} of the stated intervals")
    for k in range(m):
        if L_g[k] < _lipschitz(Jg[k]):
            raise CheckFailure(f"evidence.lipschitz_g[{k}] is below the ∞-norm bound of the "
                               f"stated intervals")
    xs = [sympy.Symbol(s, real=True) for s in design.states]
    X = sympy.Matrix(xs)
    targets = [("jacobian_f", design.f.jacobian(X), Jf)]
    targets += [(f"jacobian_g[{k}]", design.g[:, k].jacobian(X), Jg[k]) for k in range(m)]
    compiled = []
    for name, J, iv in targets:
        for i in range(n):
            for j in range(n):
                entry = (f"{name}[{i}][{j}]", compile_arb(J[i, j], xs), iv[i][j])
                if J[i, j].free_symbols:
                    compiled.append(entry)
                else:   # a constant: one evaluation for the whole domain
                    _inside(entry, {}, "the domain")
    if cells * len(compiled) > MAX_EVALUATIONS:
        raise CheckFailure(f"evidence.splits: {cells} cells x {len(compiled)} entries exceed "
                           f"{MAX_EVALUATIONS} evaluations")
    edges = [[d.dom_lo[i] + (d.dom_hi[i] - d.dom_lo[i]) * Fraction(k, splits[i])
              for k in range(splits[i] + 1)] for i in range(n)]
    for idx in itertools.product(*(range(s) for s in splits)):
        env = {xs[i]: ball(edges[i][idx[i]], edges[i][idx[i] + 1]) for i in range(n)}
        for entry in compiled:
            _inside(entry, env, f"cell {list(idx)}")
    return (f"Jacobians bounded on {cells} cells; L_f <= {float(L_f):.4g}, "
            f"L_g <= {', '.join(f'{float(v):.4g}' for v in L_g)} (∞-norm)")


def verify(claim: dict, ctx) -> Verdict:
    return run(claim, ctx, proved=_proved)
