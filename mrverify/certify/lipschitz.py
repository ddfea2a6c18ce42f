"""The ``assumption_1`` claim: affine reset, and f, g Lipschitz on the verification domain.

Each entry of the symbolic Jacobians of f and of every column g_j is enclosed by
the natural interval extension of its expression tree in arb (python-flint) over
every cell of a uniform grid of the domain box; the grid is refined (1, 2, 4, ...
cells per axis) until every enclosure is finite. The ∞-norm Lipschitz constant on
the (convex) box is then at most max_i Σ_j max|J_ij|.
"""

from __future__ import annotations

import itertools
import logging
from fractions import Fraction
from typing import Any

import sympy
from flint import arb
from flint import ctx as flint_ctx

from mrverify.certify.model import exact_expr
from mrverify.certify.record import claim
from mrverify.errors import ClaimStatus
from mrverify.exact import arb_hull, arb_to_fraction, parse_q, qs, shortest_decimal, to_arb, up

__all__ = ["claim_assumption_1", "enclose"]

logger = logging.getLogger(__name__)

WORDS = ("Assumption 1: the reset map is affine, and f and g are Lipschitz on the verification "
         "domain, with the stated bounds on their Jacobians")
SYMBOLS = ("Δ(x) = T x + p;  ∂f_i/∂x_j(x), ∂g_ij/∂x_l(x) ∈ stated intervals for x ∈ D;  "
           "|f(x) - f(y)|_∞ <= L_f |x - y|_∞")
MAX_SPLITS = 8
MARGIN = Fraction(1, 10**6)


class _Unsupported(ValueError):
    pass


def enclose(e: sympy.Expr, env: dict) -> arb:
    """Natural interval extension of ``e`` in arb; ``env`` maps symbols to arb balls."""
    if e.is_Symbol:
        return env[e]
    if e.is_Rational:
        return to_arb(e)
    if e.is_Float:
        return to_arb(shortest_decimal(e))
    if e is sympy.pi:
        return arb.pi()
    if e is sympy.E:
        return arb(1).exp()
    args = [enclose(a, env) for a in e.args] if not e.is_Pow else None
    if e.is_Add:
        out = arb(0)
        for a in args:
            out += a
        return out
    if e.is_Mul:
        out = arb(1)
        for a in args:
            out *= a
        return out
    if e.is_Pow:
        base, ex = enclose(e.base, env), e.exp
        if ex.is_Integer:
            k = int(ex)
            if k >= 0:
                return base ** k
            return arb(1) / (base ** (-k))
        if ex.is_Rational and base > 0:
            return (base.log() * to_arb(ex)).exp()
        if ex == sympy.Rational(1, 2) and base >= 0:
            return base.sqrt()
        raise _Unsupported(f"power {e}")
    fn = {sympy.sin: "sin", sympy.cos: "cos", sympy.tan: "tan", sympy.exp: "exp",
          sympy.log: "log", sympy.atan: "atan", sympy.sinh: "sinh", sympy.cosh: "cosh",
          sympy.tanh: "tanh"}.get(e.func)
    if fn is not None:
        return getattr(args[0], fn)()
    if e.func is sympy.Abs:
        return abs(args[0])
    raise _Unsupported(f"function {e.func}")


def _finite(x: arb) -> bool:
    return x.is_finite()


def _interval_bounds(xs: list) -> tuple[Fraction, Fraction]:
    """Rational [lo, hi] containing every arb ball in ``xs`` (outward, 12 digits)."""
    lo = min(arb_to_fraction(x.mid()) - arb_to_fraction(x.rad()) for x in xs)
    hi = max(arb_to_fraction(x.mid()) + arb_to_fraction(x.rad()) for x in xs)
    # a margin of 1e-6 (relative) so that another correct enclosure (other precision,
    # another evaluation order) still lies inside the stated interval
    lo -= MARGIN * (1 + abs(lo))
    hi += MARGIN * (1 + abs(hi))
    return -up(-lo, 8), up(hi, 8)


def _grid(lo: list, hi: list, s: int):
    n = len(lo)
    for idx in itertools.product(range(s), repeat=n):
        yield [(lo[i] + (hi[i] - lo[i]) * Fraction(idx[i], s),
                lo[i] + (hi[i] - lo[i]) * Fraction(idx[i] + 1, s)) for i in range(n)]


def _enclose_all(exprs: list, syms: list, lo: list, hi: list) -> tuple[int, list] | None:
    """Grid size and per-expression list of cell enclosures (None: not finite up to MAX_SPLITS)."""
    s = 1
    while s <= MAX_SPLITS:
        cells = []
        ok = True
        for cell in _grid(lo, hi, s):
            env = {sym: arb_hull(a, b) for sym, (a, b) in zip(syms, cell, strict=True)}
            vals = [enclose(e, env) for e in exprs]
            if not all(_finite(v) for v in vals):
                ok = False
                break
            cells.append(vals)
        if ok:
            return s, [[c[k] for c in cells] for k in range(len(exprs))]
        s *= 2
    return None


def claim_assumption_1(ctx: Any) -> dict:
    from mrverify.design.symbolic import make_symbols

    d = ctx.design
    xs = list(make_symbols(d.states))
    n, m = d.n, d.d
    f = exact_expr(d.f)
    g = exact_expr(d.g)
    Jf = [sympy.diff(f[i], xs[j]) for i in range(n) for j in range(n)]
    Jg = [sympy.diff(g[i, k], xs[j]) for k in range(m) for i in range(n) for j in range(n)]
    lo = [parse_q(v) for v in ctx.data["domain"]["lower"]]
    hi = [parse_q(v) for v in ctx.data["domain"]["upper"]]
    kw = {"words": WORDS, "symbols": SYMBOLS, "depends_on": [],
          "trusted": ["the design file's f and g model the plant (x_dot = f(x) + g(x) w)",
                      "the Lipschitz property is shown on the verification domain only"]}
    old = flint_ctx.prec
    flint_ctx.prec = 106
    try:
        got = _enclose_all(Jf + Jg, xs, lo, hi)
    except _Unsupported as exc:
        return claim("assumption_1", status=ClaimStatus.INCONCLUSIVE, method="interval evaluation", **kw,
                     remaining=f"the Jacobians contain an expression the interval evaluator "
                               f"does not support ({exc})")
    finally:
        flint_ctx.prec = old
    if got is None:
        return claim("assumption_1", status=ClaimStatus.INCONCLUSIVE, method="interval evaluation", **kw,
                     remaining=f"the Jacobian enclosures are not finite on a {MAX_SPLITS}^n grid "
                               "of the domain (a singularity, or too coarse a grid)")
    s, encl = got
    ivs = [_interval_bounds(c) for c in encl]
    jf = [[ivs[i * n + j] for j in range(n)] for i in range(n)]
    jg = [[[ivs[n * n + k * n * n + i * n + j] for j in range(n)] for i in range(n)]
          for k in range(m)]

    def lip(M):
        sums = [sum((max(abs(a), abs(b)) for a, b in row), Fraction(0)) for row in M]
        i = max(range(len(sums)), key=lambda r: sums[r])
        return sums[i], i

    Lf, rf = lip(jf)
    Lg = [lip(M) for M in jg]
    cells = list(_grid(lo, hi, s))

    def where(k: int) -> str:
        """The cell where the enclosure of expression k reaches its largest magnitude."""
        mags = [max(abs(arb_to_fraction(x.mid()) - arb_to_fraction(x.rad())), abs(arb_to_fraction(x.mid()) + arb_to_fraction(x.rad())))
                for x in encl[k]]
        c = cells[max(range(len(mags)), key=lambda t: mags[t])]
        return "[" + ", ".join(f"{d.states[i]} in [{float(a):.4g}, {float(b):.4g}]"
                               for i, (a, b) in enumerate(c)) + "]"

    jmax = max(range(n), key=lambda j: max(abs(v) for v in jf[rf][j]))
    attained = (f"L_f is the row sum of row {rf} (f_{rf}, state {d.states[rf]}); its largest "
                f"entry d f_{rf} / d {d.states[jmax]} reaches its bound on the cell "
                f"{where(rf * n + jmax)}"
                + "".join(f"; L_g{k} from row {r} (state {d.states[r]})"
                          for k, (_, r) in enumerate(Lg))
                + f"; enclosures over a uniform grid of {s}^{n} cells of the domain")
    ev = {"reset": "affine", "splits": [s] * n,
          "jacobian_f": [[[qs(a), qs(b)] for a, b in row] for row in jf],
          "jacobian_g": [[[[qs(a), qs(b)] for a, b in row] for row in M] for M in jg],
          "lipschitz_f": qs(Lf), "lipschitz_g": [qs(L) for L, _ in Lg], "attained": attained}
    return claim("assumption_1", status=ClaimStatus.PROVED, evidence=ev, **kw,
                 method="structural (the design format's reset is Δ(x) = T x + p); natural "
                        "interval extension of the sympy Jacobians in arb over a grid of the "
                        "domain")
