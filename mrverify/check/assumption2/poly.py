"""Checker: the side conditions that make Assumption 2's rows polynomial for the SOS check.

With ``sin(x_b) -> s_b`` and ``cos(x_b) -> c_b`` a row ``psi + a u`` is a ratio of polynomials.
The checker splits it itself (sympy ``together``/``fraction``, exact): its denominator ``q_c``
is the least common multiple of those of psi and a. An SOS certificate of such a row states,
under ``sos.denominators``, a polynomial ``q`` (terms over ``sos.variables``), a ``sign``, an
``enclosure`` [lo, hi] and the numerators ``psi``, ``a`` of the polynomial row (for the reader:
the checker recomputes them and requires them equal). The checker requires q to be a nonzero rational multiple of its own
``q_c``, ``sign * lo > 0`` and ``sign * hi > 0``, and proves with its own arb tape that q
(s_b, c_b put back as sin, cos of x_b) lies in [lo, hi] on the verification domain, bisecting
the domain's box as needed. The polynomial row is then ``sign * q * (psi + a u)``: of the
same sign as the row wherever the design's state is in D.

``sos.trig_box`` (optional) bounds s_b, c_b by rationals; the checker proves each bound by
enclosing sin / cos over x_b's range (bisected; |sin|, |cos| <= 1 is used as a fact).
"""

from __future__ import annotations

from fractions import Fraction

import sympy
from flint import arb

from mrverify.check.assumption2.arb import Tape, q_hull

__all__ = ["cleared_rows", "mono", "rat", "trig_bounds"]

#: Most boxes the checker bisects to prove one enclosure.
_BOXES = 8192


def _q(s) -> Fraction:
    return Fraction(s)


def _exact(b: arb) -> Fraction:
    m, e = b.man_exp()
    return Fraction(int(m)) * Fraction(2) ** int(e)


def _within(fn, box: list[tuple[Fraction, Fraction]], lo: Fraction, hi: Fraction, clamp: bool = False) -> bool:
    """``fn(box) in [lo, hi]`` on every point of ``box``, by bisection of the widest side."""
    stack, seen = [box], 0
    while stack:
        b = stack.pop()
        val = fn([q_hull(a, c) for a, c in b])
        if val.is_finite():
            bot, top = _exact(val.lower()), _exact(val.upper())
            if clamp:
                bot, top = max(bot, Fraction(-1)), min(top, Fraction(1))
            if lo <= bot and top <= hi:
                continue
        seen += 1
        if seen > _BOXES or not b:
            return False
        k = max(range(len(b)), key=lambda i: b[i][1] - b[i][0])
        a, c = b[k]
        if a == c:
            return False
        m = (a + c) / 2
        stack += [b[:k] + [(a, m)] + b[k + 1:], b[:k] + [(m, c)] + b[k + 1:]]
    return True


def trig_bounds(der, trig_x: dict[str, sympy.Symbol], stated: dict) -> dict[str, tuple[Fraction, Fraction]] | str:
    """``s_b / c_b -> (lo, hi)`` proved from ``sos.trig_box`` (default [-1, 1]), or what fails."""
    bounds = dict(zip(der.names, zip(der.lower, der.upper, strict=True), strict=True))
    out = {name: (Fraction(-1), Fraction(1)) for name in trig_x}
    for name, (lo_s, hi_s) in stated.items():
        if name not in trig_x:
            return f"sos.trig_box names {name!r}, not an s_/c_ variable of sos.variables"
        lo, hi = _q(lo_s), _q(hi_s)
        x = trig_x[name]
        xlo, xhi = bounds[x.name]
        fn = (lambda X: X[0].sin()) if name[0] == "s" else (lambda X: X[0].cos())
        if not (lo <= hi and _within(fn, [(xlo, xhi)], lo, hi, clamp=True)):
            return (f"sos.trig_box[{name}] = [{lo_s}, {hi_s}] does not contain "
                    f"{'sin' if name[0] == 's' else 'cos'}({x.name}) over [{xlo}, {xhi}]")
        out[name] = (lo, hi)
    return out


def _split(expr: sympy.Expr, gens) -> tuple[sympy.Expr, sympy.Poly]:
    num, den = sympy.fraction(sympy.together(expr))
    return num, sympy.Poly(den, *gens)


def cleared_rows(der, gens, subs: dict, back: dict, stated: list[dict], names, a_list, psi_list):
    """``[(name, psi_poly, a_poly)]``: each row times ``sign * q`` where it has a denominator.

    ``stated`` is ``sos.denominators``; returns a string naming what fails instead.
    """
    by_row: dict[str, dict] = {}
    for d in stated:
        if d["row"] in by_row:
            return f"sos.denominators lists row {d['row']} twice"
        by_row[d["row"]] = d
    bounds = dict(zip(der.names, zip(der.lower, der.upper, strict=True), strict=True))
    out = []
    for name, a, psi in zip(names, a_list, psi_list, strict=True):
        a_s, psi_s = sympy.sympify(a).xreplace(subs), sympy.sympify(psi).xreplace(subs)
        try:
            (_, dp), (_, da) = _split(psi_s, gens), _split(a_s, gens)
            own = sympy.Poly(sympy.lcm(dp, da), *gens).primitive()[1]
        except sympy.PolynomialError:
            return f"row {name}: not a ratio of polynomials in sos.variables"
        d = by_row.pop(name, None)
        if own.total_degree() == 0:
            if d is not None:
                return f"sos.denominators: row {name} has no denominator"
            out.append((name, psi_s, a_s))
            continue
        if d is None:
            return f"row {name}: its denominator {own.as_expr()} has no side condition in sos.denominators"
        q = sympy.expand(sum(rat(c) * mono(gens, m) for m, c in d["q"]))
        ratio = sympy.cancel(q / own.as_expr())
        if not (ratio.is_Rational and ratio != 0):
            return f"sos.denominators[{name}]: q is not the row's denominator {own.as_expr()} (times a constant)"
        sign = int(d["sign"])
        lo, hi = _q(d["enclosure"][0]), _q(d["enclosure"][1])
        if not (lo <= hi and sign * lo > 0 and sign * hi > 0):
            return f"sos.denominators[{name}]: the enclosure [{lo}, {hi}] does not have the sign {sign}"
        q_x = q.xreplace(back)
        xs = sorted(q_x.free_symbols, key=lambda s: s.name)
        if any(s.name not in bounds or bounds[s.name][0] is None for s in xs):
            return f"sos.denominators[{name}]: q depends on a variable without a domain range"
        tape = Tape(xs, [q_x])
        if not _within(lambda X, tape=tape: tape.run(X)[0], [bounds[s.name] for s in xs], lo, hi):
            return f"sos.denominators[{name}]: q is not proved within [{lo}, {hi}] on the domain"
        rows = []
        for ex in (psi_s, a_s):
            p = sympy.cancel(sign * q * ex)
            if sympy.fraction(sympy.together(p))[1].free_symbols:
                return f"sos.denominators[{name}]: q does not clear the row's denominator"
            rows.append(sympy.expand(p))
        for key, mine in zip(("psi", "a"), rows, strict=True):
            diff = sympy.Poly(mine - sum(rat(c) * mono(gens, m) for m, c in d[key]), *gens)
            if not diff.is_zero:
                at, coeff = diff.terms()[0]
                return (f"sos.denominators[{name}]: the numerator {key} is not sign * q * {key} of the "
                        f"condition (at monomial {list(at)}, off by {coeff})")
        out.append((name, rows[0], rows[1]))
    if by_row:
        return f"sos.denominators names rows {sorted(by_row)} that the condition does not have"
    return out


def rat(s) -> sympy.Rational:
    """A rational of the certificate (a string or int) as a sympy Rational."""
    q = Fraction(s)
    return sympy.Rational(q.numerator, q.denominator)


def mono(gens, exps) -> sympy.Expr:
    """The monomial of ``gens`` with the exponents ``exps`` (checked to be whole and >= 0)."""
    if len(exps) != len(gens) or any((not isinstance(e, int)) or e < 0 for e in exps):
        raise ValueError("a monomial's exponents do not match the variables")
    out = sympy.Integer(1)
    for g, e in zip(gens, exps, strict=True):
        out *= g**e
    return out
