"""Checker: the SOS evidence of an ``assumption_2`` claim, identity and PSD-ness exactly.

Per row r of the checker's own derivation, with ``sin(x_b) -> s_b`` and ``cos(x_b) -> c_b``:

    psi_r + a_r u - sigma_0 - sum_j sigma_j g_j - sum_b lambda_b (s_b^2 + c_b^2 - 1) == 0

coefficient by coefficient in rationals (sympy), where every sigma is m' G m for the stated
monomial basis and rational Gram matrix G, and every G is proved PSD by an exact LDL' in
python-flint fmpq. With U = [lo, hi] bounded, ``hi - u`` and ``u - lo`` must have identities
of the same form (rows ``u_upper``, ``u_lower``). The g_j are the checker's own: ``h_e``, ``h_x``, and ``box:<x or v>`` =
(z - lo)(hi - z) with the design's bounds, ``box:s_b`` / ``box:c_b`` = (z - lo)(hi - z) with the
bounds of ``sos.trig_box`` (proved by :mod:`mrverify.check.assumption2.poly`; [-1, 1] when absent).
A row with a denominator is checked as ``sign * q * (psi + a u)``, its side condition (q of the
stated sign on the domain) proved there too.
"""

from __future__ import annotations

from fractions import Fraction

import sympy
from flint import fmpq

from mrverify.check.assumption2.derive import Derived
from mrverify.check.assumption2.poly import cleared_rows, mono, rat, trig_bounds

__all__ = ["check_sos", "psd_exact"]


def psd_exact(rows: list[list[str]]) -> bool:
    """Exact PSD test (symmetric LDL' in fmpq; a zero pivot needs its column zero)."""
    n = len(rows)
    if any(len(r) != n for r in rows):
        return False
    M = [[fmpq(Fraction(x).numerator, Fraction(x).denominator) for x in r] for r in rows]
    if any(M[i][j] != M[j][i] for i in range(n) for j in range(i)):
        return False
    for k in range(n):
        p = M[k][k]
        if p < 0:
            return False
        if p == 0:
            if any(M[i][k] != 0 for i in range(k + 1, n)):
                return False
            continue
        for i in range(k + 1, n):
            f = M[i][k] / p
            if f != 0:
                for j in range(k, n):
                    M[i][j] = M[i][j] - f * M[k][j]
    return True


def _gram(gens, basis, gram) -> sympy.Expr:
    m = [mono(gens, b) for b in basis]
    if len(gram) != len(m):
        raise ValueError("a Gram matrix does not match its basis")
    return sympy.expand(sum(rat(gram[i][j]) * m[i] * m[j] for i in range(len(m)) for j in range(len(m))))


def check_sos(der: Derived, sos: dict) -> str | None:
    """None when the SOS evidence proves every row, else what fails."""
    names = sos["variables"]
    known = {s.name: s for s in der.symbols}
    gens, subs, back, trig_x = [], {}, {}, {}
    for name in names:
        if name in known:
            gens.append(known[name])
        elif name[:2] in ("s_", "c_") and "x_" + name[2:] in known:
            sym = sympy.Symbol(name, real=True)
            x = known["x_" + name[2:]]
            subs[(sympy.sin if name[0] == "s" else sympy.cos)(x)] = sym
            back[sym] = (sympy.sin if name[0] == "s" else sympy.cos)(x)
            trig_x[name] = x
            gens.append(sym)
        else:
            return f"sos.variables: {name!r} is not a variable of the condition"
    if len(set(names)) != len(names):
        return "sos.variables repeats a name"
    by_name = {s.name: s for s in gens}
    u = sympy.expand(sum(rat(c) * mono(gens, m) for m, c in sos["u"]))
    g_defs = {"h_e": der.h_e}
    if der.h_x is not None:
        g_defs["h_x"] = der.h_x
    bounds = dict(zip(der.names, zip(der.lower, der.upper, strict=True), strict=True))
    trig = trig_bounds(der, trig_x, sos.get("trig_box", {}))
    if isinstance(trig, str):
        return trig
    for name, s in by_name.items():
        if name[:2] in ("s_", "c_"):
            lo, hi = trig[name]
            g_defs[f"box:{name}"] = (s - rat(lo)) * (rat(hi) - s)
        elif name[:2] in ("x_", "v_"):
            lo, hi = bounds[name]
            g_defs[f"box:{name}"] = (s - rat(lo)) * (rat(hi) - s)
    rows = {r["row"]: r for r in sos["rows"]}
    names, a_list, psi_list = list(der.row_names), list(der.row_a), list(der.row_psi)
    if der.u_upper is not None:          # u(z) <= hi as one more identity: (hi) + (-1) u
        names.append("u_upper")
        a_list.append(sympy.Integer(-1))
        psi_list.append(rat(der.u_upper))
    if der.u_lower is not None:          # u(z) >= lo: (-lo) + (1) u
        names.append("u_lower")
        a_list.append(sympy.Integer(1))
        psi_list.append(-rat(der.u_lower))
    if set(rows) != set(names) or len(rows) != len(sos["rows"]):
        return "sos.rows must give exactly one identity per row of the condition (and per side of U)"
    cleared = cleared_rows(der, gens, subs, back, sos.get("denominators", []), names, a_list, psi_list)
    if isinstance(cleared, str):
        return cleared
    for rname, psi, a in cleared:
        r = rows[rname]
        lhs = sympy.expand(psi + a * u)
        try:
            if not sympy.Poly(lhs, *gens).domain.is_Exact or lhs.has(sympy.sin, sympy.cos):
                return f"row {rname}: not polynomial in sos.variables"
        except sympy.PolynomialError:
            return f"row {rname}: not polynomial in sos.variables"
        rhs = _gram(gens, r["sigma0"]["basis"], r["sigma0"]["gram"])
        if r["sigma0"]["basis"] and not psd_exact(r["sigma0"]["gram"]):
            return f"row {rname}: the Gram matrix of sigma0 is not positive semidefinite"
        for k, mlt in enumerate(r["multipliers"]):
            if mlt["g"] not in g_defs:
                return f"row {rname}: multiplier {k} names an unknown constraint {mlt['g']!r}"
            if not psd_exact(mlt["gram"]):
                return f"row {rname}: the Gram matrix of multiplier {k} ({mlt['g']}) is not positive semidefinite"
            rhs += _gram(gens, mlt["basis"], mlt["gram"]) * g_defs[mlt["g"]].xreplace(subs)
        for lam in r["lambda"]:
            if lam["s"] not in by_name or lam["c"] not in by_name or lam["s"][2:] != lam["c"][2:]:
                return f"row {rname}: lambda names an unknown s/c pair"
            poly = sum(rat(c) * mono(gens, m) for m, c in lam["poly"])
            rhs += poly * (by_name[lam["s"]] ** 2 + by_name[lam["c"]] ** 2 - 1)
        diff = sympy.Poly(sympy.expand(lhs - rhs), *gens)
        if not diff.is_zero:
            at, coeff = diff.terms()[0]
            return f"row {rname}: the identity fails at monomial {list(at)} (coefficient {coeff})"
    return None
