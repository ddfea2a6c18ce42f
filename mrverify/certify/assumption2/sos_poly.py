"""The rows of Assumption 2 as polynomials, for the SOS method (:mod:`.sos`).

Each ``sin(x_b)``, ``cos(x_b)`` becomes a variable ``s_b``, ``c_b`` (tied by ``s_b^2 + c_b^2 = 1``).
A row ``psi + a u`` that is then a ratio of polynomials is put over its common denominator
``q`` (the least common multiple of the denominators of psi and a, made primitive). Its sign
is proved constant on the verification domain with arb intervals (``q`` evaluated back in
``sin``/``cos`` of the domain's angles, bisected when needed), and the row is replaced by
``sign * q * (psi + a u)``: equivalent on the domain, and polynomial. Each such denominator,
its sign and its enclosure are the side conditions the certificate lists.

The range of each angle bounds ``s_b`` and ``c_b`` (``c_b >= cos(theta_max)`` for an angle range
inside (-pi, pi), ``s_b`` between the sines of the ends when the range is inside [-pi/2, pi/2]);
the bounds are rationals outward of arb enclosures, used as ``(z - lo)(hi - z) >= 0``.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from fractions import Fraction

import sympy
from flint import arb

from mrverify.certify.assumption2.arbeval import compile_arb
from mrverify.certify.assumption2.condition import Condition
from mrverify.exact import arb_hull, arb_to_fraction, from_sympy

__all__ = ["PolyRows", "polynomial_rows"]

log = logging.getLogger(__name__)

#: Most boxes bisected (halved on their widest side) to prove the sign of one denominator.
_SIGN_BOXES = 4096


@dataclass(frozen=True)
class PolyRows:
    """The condition as polynomials in ``gens`` (see the module docstring).

    Attributes
    ----------
    gens : list of sympy.Symbol
    subs : dict
        ``sin(x_b) -> s_b``, ``cos(x_b) -> c_b``.
    rows : list of (name, psi, a)
        Polynomial rows, already multiplied by ``sign * q`` where a denominator was cleared.
    trig : list of (s_b, c_b)
        The pairs tied by the circle.
    denominators : list of dict
        Per row with a denominator: ``row``, ``q`` (``{exponents: Fraction}`` in ``gens``),
        ``sign``, ``enclosure`` (rational ``(lo, hi)`` containing q on the domain) and the
        numerators ``psi``, ``a`` of the polynomial row ``sign * q * (psi + a u)``.
    trig_box : dict
        ``s_b`` / ``c_b`` -> rational ``(lo, hi)`` containing sin / cos of the angle's range.
    """

    gens: list
    subs: dict
    rows: list
    trig: list
    denominators: list
    trig_box: dict


def _outward(lo: Fraction, hi: Fraction, digits: int = 6) -> tuple[Fraction, Fraction]:
    """``[lo, hi]`` widened to ``digits`` decimals (a shorter certificate, still containing it)."""
    k = 10**digits
    return Fraction(-((-lo * k).__ceil__()), k), Fraction((hi * k).__ceil__(), k)


def _hull(b: arb) -> tuple[Fraction, Fraction]:
    return arb_to_fraction(b.lower()), arb_to_fraction(b.upper())


def _trig_box(cond: Condition, x: sympy.Symbol) -> tuple[tuple[Fraction, Fraction], tuple[Fraction, Fraction]]:
    """Rational enclosures of sin and cos over x's range (the full [-1, 1] where no better holds)."""
    lo, hi = cond.lower[cond.symbols.index(x)], cond.upper[cond.symbols.index(x)]
    half_pi, pi = arb.pi() / 2, arb.pi()
    X = arb_hull(lo, hi)
    s_box: tuple[Fraction, Fraction] = (Fraction(-1), Fraction(1))
    c_box: tuple[Fraction, Fraction] = (Fraction(-1), Fraction(1))
    if X < half_pi and X > -half_pi:           # sin increasing: its range is [sin lo, sin hi]
        a, b = _outward(_hull(arb_hull(lo, lo).sin())[0], _hull(arb_hull(hi, hi).sin())[1])
        s_box = (max(a, Fraction(-1)), min(b, Fraction(1)))
    if X < pi and X > -pi:                     # cos decreasing in |x|: >= cos(max |x|)
        a, _ = _outward(_hull(arb_hull(max(-lo, hi), max(-lo, hi)).cos())[0], Fraction(1))
        top = Fraction(1) if lo <= 0 <= hi else _outward(Fraction(0), _hull(X.cos())[1])[1]
        c_box = (max(a, Fraction(-1)), min(top, Fraction(1)))
    return s_box, c_box


def _sign(cond: Condition, q_trig: sympy.Expr) -> tuple[int, Fraction, Fraction] | None:
    """``(sign, lo, hi)`` with q in [lo, hi] and of that strict sign on the domain, or None."""
    syms = sorted(q_trig.free_symbols, key=lambda s: s.name)
    if any(s not in cond.symbols for s in syms):
        return None
    f = compile_arb(syms, [q_trig])
    boxes = [[(cond.lower[cond.symbols.index(s)], cond.upper[cond.symbols.index(s)]) for s in syms]]
    lo_all = hi_all = None
    done = 0
    sign = 0
    while boxes:
        box = boxes.pop()
        val = f(*[arb_hull(a, b) for a, b in box])[0]
        if val > 0 or val < 0:
            s = 1 if val > 0 else -1
            if sign not in (0, s):
                return None
            sign = s
            a, b = _hull(val)
            lo_all = a if lo_all is None else min(lo_all, a)
            hi_all = b if hi_all is None else max(hi_all, b)
            continue
        done += 1
        if done > _SIGN_BOXES or not box:
            return None
        k = max(range(len(box)), key=lambda i: box[i][1] - box[i][0])
        a, b = box[k]
        mid = (a + b) / 2
        boxes += [box[:k] + [(a, mid)] + box[k + 1:], box[:k] + [(mid, b)] + box[k + 1:]]
    lo, hi = _outward(lo_all, hi_all)
    if not (sign * lo > 0 and sign * hi > 0):   # rounding crossed 0: keep the exact hull
        lo, hi = lo_all, hi_all
    return sign, lo, hi


def _poly(expr, gens) -> dict[tuple[int, ...], Fraction]:
    p = sympy.Poly(expr, *gens)
    return {m: from_sympy(c) for m, c in zip(p.monoms(), p.coeffs(), strict=True)}


def polynomial_rows(cond: Condition) -> tuple[PolyRows | None, str]:
    """The rows as polynomials (denominators cleared, their signs proved), or None and why."""
    exprs = [cond.h_e] + ([cond.h_x] if cond.h_x is not None else []) + [r.psi for r in cond.rows] + \
        [r.a[0] for r in cond.rows]
    subs, back, extra, trig_x = {}, {}, [], []
    for s in cond.symbols:
        if not s.name.startswith("x_"):
            continue
        base = s.name[2:]
        if any(ex.has(sympy.sin(s)) or ex.has(sympy.cos(s)) for ex in exprs):
            sn, cn = sympy.Symbol(f"s_{base}", real=True), sympy.Symbol(f"c_{base}", real=True)
            subs[sympy.sin(s)], subs[sympy.cos(s)] = sn, cn
            back[sn], back[cn] = sympy.sin(s), sympy.cos(s)
            extra += [sn, cn]
            trig_x.append((sn, cn, s))
    split = []
    for r in cond.rows:
        psi, a = r.psi.xreplace(subs), r.a[0].xreplace(subs)
        if any(ex.has(sympy.sin, sympy.cos, sympy.tan, sympy.exp, sympy.log) for ex in (psi, a)):
            return None, f"row {r.name} is not rational in s = sin, c = cos after the substitution"
        (np_, dp), (na, da) = sympy.fraction(sympy.together(psi)), sympy.fraction(sympy.together(a))
        split.append((r.name, np_, dp, na, da))
    names = list(cond.symbols) + extra
    used = set().union(*(ex.xreplace(subs).free_symbols for ex in exprs))
    gens = [s for s in names if s in used]
    rows, dens = [], []
    for name, np_, dp, na, da in split:
        try:
            q = sympy.Poly(sympy.lcm(sympy.Poly(dp, *gens), sympy.Poly(da, *gens)), *gens).primitive()[1]
            if q.total_degree() == 0:
                psi, a = sympy.expand(np_ / dp), sympy.expand(na / da)
            else:
                proof = _sign(cond, q.as_expr().xreplace(back))
                if proof is None:
                    return None, f"the denominator {q.as_expr()} of row {name} was not proved of one sign on the domain"
                sign, lo, hi = proof
                psi = sympy.expand(sign * sympy.cancel(q.as_expr() * np_ / dp))
                a = sympy.expand(sign * sympy.cancel(q.as_expr() * na / da))
            for p in (psi, a):
                if not sympy.Poly(p, *gens).domain.is_QQ and not sympy.Poly(p, *gens).domain.is_ZZ:
                    return None, f"row {name} has irrational coefficients"
        except sympy.PolynomialError:
            return None, f"row {name} is not a ratio of polynomials in {', '.join(map(str, gens))}"
        if q.total_degree() > 0:
            dens.append({"row": name, "q": _poly(q.as_expr(), gens), "sign": sign, "enclosure": (lo, hi),
                         "psi": _poly(psi, gens), "a": _poly(a, gens)})
        rows.append((name, psi, a))
        log.debug("row %s: polynomial of degree %d", name, sympy.Poly(psi, *gens).total_degree())
    trig, trig_box = [], {}
    for sn, cn, x in trig_x:
        if sn in used and cn in used:            # the circle ties a used pair
            trig.append((sn, cn))
        s_box, c_box = _trig_box(cond, x)
        if sn in used:
            trig_box[sn.name] = s_box
        if cn in used:
            trig_box[cn.name] = c_box
    return PolyRows(gens, subs, rows, trig, dens, trig_box), "polynomial"
