"""Checker: the polynomial structure of Assumption 2's rows for the SOS check, derived on its own.

Everything an SOS identity may use is derived here from the checker's own derivation
(:class:`~mrverify.check.assumption2.derive.Derived`), never read from the certificate:

* the trigonometric variables: ``s_b`` exactly when ``sin(x_b)`` occurs in a derived row or
  barrier, ``c_b`` exactly when ``cos(x_b)`` does (x_b a condition variable); substituting them
  must leave every row a ratio of polynomials with rational coefficients;
* the SOS variables: the condition variables that still occur after that substitution, plus
  exactly those s_b / c_b (:func:`structure`);
* the equalities: ``s_b^2 + c_b^2 - 1`` for the pairs with both s_b and c_b introduced;
* the bounds of s_b / c_b: ``sos.trig_box`` (optional) states rationals, each proved by enclosing
  sin / cos over x_b's range (bisected; |sin|, |cos| <= 1 used as a fact); [-1, 1] when absent;
* the denominators: the checker splits each row itself (sympy ``together`` / ``fraction``,
  exact); its ``q_c`` is the least common multiple of those of psi and a. A row with one is
  checked as ``sign * q * (psi + a u)``: ``sos.denominators`` states q (terms), ``sign`` (the
  integer 1 or -1), an ``enclosure`` [lo, hi] and the numerators ``psi``, ``a`` (compared with
  the checker's own). q must be a nonzero rational multiple of q_c, sign * lo > 0, sign * hi > 0,
  and q (s_b, c_b put back as sin, cos of x_b) is proved within [lo, hi] on the verification
  domain by the checker's own arb tape (bisected). Then the polynomial row has the sign of the
  row wherever the state is in D.

The polynomial arithmetic is exact, in python-flint ``fmpq_mpoly`` over the variables of
``sos.variables`` (in the certificate's order; the set must be the checker's); sympy only turns
the derived expressions into polynomials (``Poly`` over QQ).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import sympy
from flint import arb, fmpq, fmpq_mpoly_ctx

from mrverify.check._exact import CheckFailure, q_fmpq
from mrverify.check.assumption2.arb import Tape, q_hull

__all__ = ["Budget", "Ring", "Structure", "cleared_rows", "rat", "structure", "trig_bounds"]

#: Most boxes the checker bisects to prove one enclosure.
_BOXES = 8192
#: Largest exponent of one variable in a stated monomial (as the schema).
MAX_EXPONENT = 64
#: Largest total degree of a stated monomial (a Gram basis monomial: half of it).
MAX_DEGREE = 128
#: Most terms (monomials of u, lambda, q, numerators) and Gram entries one SOS proof may state.
MAX_TERMS = 1_000_000
MAX_GRAM_ENTRIES = 2_000_000


class Budget:
    """Counts what a certificate makes the checker read; a :class:`CheckFailure` once a bound is passed."""

    def __init__(self) -> None:
        self.terms = 0
        self.entries = 0

    def take_terms(self, k: int) -> None:
        self.terms += k
        if self.terms > MAX_TERMS:
            raise CheckFailure(f"more than {MAX_TERMS} stated terms in the SOS proof", key="sos")

    def take_entries(self, k: int) -> None:
        self.entries += k
        if self.entries > MAX_GRAM_ENTRIES:
            raise CheckFailure(f"more than {MAX_GRAM_ENTRIES} Gram entries in the SOS proof", key="sos")


def rat(s) -> fmpq:
    """A rational of the certificate (a string or an int) exactly, as an fmpq."""
    if isinstance(s, int) and not isinstance(s, bool):
        return fmpq(s)
    try:
        return q_fmpq(s)
    except CheckFailure as exc:
        raise ValueError(str(exc)) from None


def _frac(x: fmpq) -> Fraction:
    return Fraction(int(x.p), int(x.q))


@dataclass(frozen=True)
class Structure:
    """What the checker derives for an SOS proof (see the module docstring)."""

    symbols: dict[str, sympy.Symbol]        # every SOS variable by name
    subs: dict                               # sin(x_b) -> s_b, cos(x_b) -> c_b
    back: dict                               # s_b -> sin(x_b), c_b -> cos(x_b)
    trig_x: dict[str, sympy.Symbol]          # s_b / c_b -> x_b
    pairs: dict[tuple[str, str], str]        # (s_b, c_b) -> b, both introduced
    boxes: dict[str, tuple[Fraction, Fraction]]   # x_i / v_i of the SOS variables -> design bounds


def structure(der) -> Structure:
    """The checker's own SOS structure of ``der`` (a :class:`CheckFailure` says why the rows are
    not polynomial)."""
    exprs = [der.h_e] + ([der.h_x] if der.h_x is not None else []) + list(der.row_psi) + list(der.row_a)
    exprs = [sympy.sympify(ex) for ex in exprs]
    subs, back, trig_x, extra = {}, {}, {}, []
    for x in der.symbols:
        if not x.name.startswith("x_"):
            continue
        base = x.name[2:]
        for kind, fn in (("s", sympy.sin), ("c", sympy.cos)):
            if any(ex.has(fn(x)) for ex in exprs):
                sym = sympy.Symbol(f"{kind}_{base}", real=True)
                subs[fn(x)], back[sym], trig_x[sym.name] = sym, fn(x), x
                extra.append(sym)
    used: set = set()
    for ex in exprs:
        ex = ex.xreplace(subs)
        if ex.atoms(sympy.Function):
            raise CheckFailure("a row is not rational in the condition's variables and s = sin, "
                               "c = cos of them", key="condition.rows")
        used |= ex.free_symbols
    gens = [s for s in der.symbols if s in used] + extra
    if used - set(gens):
        raise CheckFailure("a row has a symbol that is not a variable of the condition",
                           key="condition.rows")
    pairs = {}
    for name in trig_x:
        if name.startswith("s_") and "c_" + name[2:] in trig_x:
            pairs[(name, "c_" + name[2:])] = name[2:]
    bounds = dict(zip(der.names, zip(der.lower, der.upper, strict=True), strict=True))
    boxes = {s.name: bounds[s.name] for s in gens
             if s.name[:2] in ("x_", "v_") and s.name in bounds
             and bounds[s.name][0] is not None and bounds[s.name][1] is not None}
    return Structure({s.name: s for s in gens}, subs, back, trig_x, pairs, boxes)


class Ring:
    """Exact polynomials over the variables of ``sos.variables``, in that order."""

    def __init__(self, names: list[str], symbols: dict[str, sympy.Symbol]) -> None:
        self.names = list(names)
        self.n = len(names)
        self.gens = [symbols[nm] for nm in names]
        self.ctx = fmpq_mpoly_ctx.get(tuple(names), "lex")
        self.zero = self.ctx.from_dict({})

    def exps(self, e, max_degree: int = MAX_DEGREE) -> tuple[int, ...]:
        """A stated exponent vector, checked: whole numbers in [0, 64], one per variable."""
        if not isinstance(e, list) or len(e) != self.n:
            raise ValueError("a monomial's exponents do not match sos.variables")
        if any(type(k) is not int or not 0 <= k <= MAX_EXPONENT for k in e):
            raise ValueError(f"a monomial's exponents must be whole numbers in [0, {MAX_EXPONENT}]")
        if sum(e) > max_degree:
            raise ValueError(f"a monomial of degree above {max_degree}")
        return tuple(e)

    def terms(self, terms, budget: Budget):
        """The polynomial of stated ``[[exponents, q], ...]`` (repeated monomials add up)."""
        if not isinstance(terms, list):
            raise ValueError("terms must be a list")
        budget.take_terms(len(terms))
        acc: dict = {}
        for t in terms:
            if not isinstance(t, list) or len(t) != 2:
                raise ValueError("a term is [exponents, q]")
            m, c = self.exps(t[0]), rat(t[1])
            acc[m] = acc[m] + c if m in acc else c
        return self.ctx.from_dict({m: c for m, c in acc.items() if c != 0})

    def from_expr(self, expr):
        """A derived sympy polynomial (after the substitution) exactly, or None if it is not one."""
        try:
            p = sympy.Poly(sympy.sympify(expr), *self.gens, domain=sympy.QQ) if self.n else None
        except (sympy.PolynomialError, sympy.CoercionFailed, sympy.GeneratorsNeeded, TypeError, ValueError):
            return None
        if p is None:
            ex = sympy.sympify(expr)
            if not ex.is_Rational:
                return None
            return self.ctx.constant(fmpq(int(ex.p), int(ex.q)))
        out = {}
        for m, c in p.terms():
            c = sympy.Rational(c)
            out[tuple(int(k) for k in m)] = fmpq(int(c.p), int(c.q))
        return self.ctx.from_dict(out)

    def to_expr(self, poly, back: dict) -> sympy.Expr:
        """``poly`` as a sympy expression, with s_b, c_b put back as sin, cos of x_b."""
        gens = [back.get(g, g) for g in self.gens]
        out = sympy.Integer(0)
        for m, c in zip(poly.monoms(), poly.coeffs(), strict=True):
            term = sympy.Rational(int(c.p), int(c.q))
            for g, k in zip(gens, m, strict=False):
                if k:
                    term *= g ** int(k)
            out += term
        return out

    @staticmethod
    def first_term(poly) -> tuple[list[int], str]:
        m, c = poly.monoms()[0], poly.coeffs()[0]
        return [int(k) for k in m], str(c)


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


def trig_bounds(der, st: Structure, stated) -> dict[str, tuple[Fraction, Fraction]]:
    """``s_b / c_b -> (lo, hi)`` proved from ``sos.trig_box`` (default [-1, 1]); a
    :class:`CheckFailure` names what fails."""
    if not isinstance(stated, dict):
        raise CheckFailure("sos.trig_box must map s_b / c_b to [lo, hi]", key="sos.trig_box")
    bounds = dict(zip(der.names, zip(der.lower, der.upper, strict=True), strict=True))
    out = {name: (Fraction(-1), Fraction(1)) for name in st.trig_x}
    for name, pair in stated.items():
        if name not in st.trig_x:
            raise CheckFailure(f"sos.trig_box names {name!r}, not an s_/c_ variable the checker "
                               "introduces", key="sos.trig_box")
        if not isinstance(pair, list) or len(pair) != 2:
            raise CheckFailure(f"sos.trig_box[{name}] is not [lo, hi]", key=f"sos.trig_box[{name}]")
        lo, hi = _frac(rat(pair[0])), _frac(rat(pair[1]))
        x = st.trig_x[name]
        xlo, xhi = bounds[x.name]
        if xlo is None or xhi is None:
            raise CheckFailure(f"sos.trig_box[{name}]: {x.name} has no range in the domain",
                               key=f"sos.trig_box[{name}]")
        fn = (lambda X: X[0].sin()) if name[0] == "s" else (lambda X: X[0].cos())
        if not (lo <= hi and _within(fn, [(xlo, xhi)], lo, hi, clamp=True)):
            raise CheckFailure(f"sos.trig_box[{name}] = [{pair[0]}, {pair[1]}] does not contain "
                               f"{'sin' if name[0] == 's' else 'cos'}({x.name}) over [{xlo}, {xhi}]",
                               key=f"sos.trig_box[{name}]")
        out[name] = (lo, hi)
    return out


def _split(ring: Ring, expr):
    """(numerator, denominator) of ``expr`` as exact polynomials, or None."""
    num, den = sympy.fraction(sympy.together(expr))
    pn, pd = ring.from_expr(num), ring.from_expr(den)
    if pn is None or pd is None or pd == 0:
        return None
    return pn, pd


def _exact_quotient(p, d):
    """p / d when d divides p exactly, else None."""
    quo, rem = divmod(p, d)
    return quo if rem == 0 else None


def cleared_rows(der, ring: Ring, st: Structure, stated, names, a_list, psi_list, budget: Budget):
    """``[(name, psi_poly, a_poly)]``: each row times ``sign * q`` where it has a denominator.

    ``stated`` is ``sos.denominators``; a :class:`CheckFailure` names what fails.
    """
    if not isinstance(stated, list):
        raise CheckFailure("sos.denominators must be a list", key="sos.denominators")
    by_row: dict[str, dict] = {}
    for d in stated:
        if not isinstance(d, dict) or not isinstance(d.get("row"), str):
            raise CheckFailure("sos.denominators: an entry without a row name", key="sos.denominators")
        if d["row"] in by_row:
            raise CheckFailure(f"sos.denominators lists row {d['row']} twice", key="sos.denominators")
        by_row[d["row"]] = d
    bounds = dict(zip(der.names, zip(der.lower, der.upper, strict=True), strict=True))
    out = []
    for name, a, psi in zip(names, a_list, psi_list, strict=True):
        a_s, psi_s = sympy.sympify(a).xreplace(st.subs), sympy.sympify(psi).xreplace(st.subs)
        sp, sa = _split(ring, psi_s), _split(ring, a_s)
        if sp is None or sa is None:
            raise CheckFailure(f"row {name}: not a ratio of polynomials in sos.variables",
                               key=f"condition.rows[{name}]")
        (np_, dp), (na, da) = sp, sa
        own = dp * _exact_quotient(da, dp.gcd(da))
        own = own * (1 / own.leading_coefficient())          # monic, for the messages
        d = by_row.pop(name, None)
        if own.total_degree() <= 0:
            if d is not None:
                raise CheckFailure(f"sos.denominators: row {name} has no denominator",
                                   key=f"sos.denominators[{name}]")
            out.append((name, np_ * (1 / dp.coeffs()[0]), na * (1 / da.coeffs()[0])))
            continue
        if d is None:
            raise CheckFailure(f"row {name}: its denominator {own} has no side condition in "
                               "sos.denominators", key="sos.denominators")
        q = ring.terms(d.get("q"), budget)
        m0, c0 = own.monoms()[0], own.coeffs()[0]
        r = q.to_dict().get(tuple(m0), fmpq(0)) / c0
        if r == 0 or q != own * r:
            raise CheckFailure(f"sos.denominators[{name}]: q is not the row's denominator {own} "
                               "(times a nonzero constant)", key=f"sos.denominators[{name}].q")
        sign = d.get("sign")
        if type(sign) is not int or sign not in (1, -1):
            raise CheckFailure(f"sos.denominators[{name}]: sign must be 1 or -1",
                               key=f"sos.denominators[{name}].sign")
        enc = d.get("enclosure")
        if not isinstance(enc, list) or len(enc) != 2:
            raise CheckFailure(f"sos.denominators[{name}]: the enclosure is not [lo, hi]",
                               key=f"sos.denominators[{name}].enclosure")
        lo, hi = _frac(rat(enc[0])), _frac(rat(enc[1]))
        if not (lo <= hi and sign * lo > 0 and sign * hi > 0):
            raise CheckFailure(f"sos.denominators[{name}]: the enclosure [{lo}, {hi}] does not have "
                               f"the sign {sign}", key=f"sos.denominators[{name}].enclosure")
        q_x = ring.to_expr(q, st.back)
        xs = sorted(q_x.free_symbols, key=lambda s: s.name)
        if any(s.name not in bounds or bounds[s.name][0] is None or bounds[s.name][1] is None for s in xs):
            raise CheckFailure(f"sos.denominators[{name}]: q depends on a variable without a domain "
                               "range", key=f"sos.denominators[{name}].q")
        tape = Tape(xs, [q_x])
        if not _within(lambda X, tape=tape: tape.run(X)[0], [bounds[s.name] for s in xs], lo, hi):
            raise CheckFailure(f"sos.denominators[{name}]: q is not proved within [{lo}, {hi}] on "
                               "the domain", key=f"sos.denominators[{name}].enclosure")
        rows = []
        for num, den in ((np_, dp), (na, da)):
            p = _exact_quotient(q * num * sign, den)
            if p is None:
                raise CheckFailure(f"sos.denominators[{name}]: q does not clear the row's denominator",
                                   key=f"sos.denominators[{name}].q")
            rows.append(p)
        for key, mine in zip(("psi", "a"), rows, strict=True):
            diff = mine - ring.terms(d.get(key), budget)
            if diff != 0:
                at, coeff = ring.first_term(diff)
                raise CheckFailure(f"sos.denominators[{name}]: the numerator {key} is not sign * q * "
                                   f"{key} of the condition (at monomial {at}, off by {coeff})",
                                   key=f"sos.denominators[{name}].{key}")
        out.append((name, rows[0], rows[1]))
    if by_row:
        raise CheckFailure(f"sos.denominators names rows {sorted(by_row)} that the condition does "
                           "not have", key="sos.denominators")
    return out
