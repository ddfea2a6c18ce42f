"""Method (b): a sum-of-squares certificate of Assumption 2 (polynomial after s/c substitution).

Each ``sin(x_i)``, ``cos(x_i)`` becomes a variable ``s_i``, ``c_i`` (with ``s_i^2 + c_i^2 = 1`` and
bounds from the angle's range). A row with a denominator is multiplied by it, its sign proved
on the domain (:mod:`.sos_poly`; the side conditions are in the evidence). When every row is
then polynomial, the S-procedure asks for one polynomial ``u(z)`` and, per row r,

    psi_r + a_r u = sigma_0 + sigma_he h_e + sum_j sigma_j g_j + sum_i lambda_i (s_i^2 + c_i^2 - 1)

(and, when U = [lo, hi] is bounded, ``hi - u`` and ``u - lo`` in the same form, so u(z) is
in U wherever the constraints hold) with SOS ``sigma`` (Gram matrices on monomial bases), ``g_j = (z_j - lo_j)(hi_j - z_j)`` the box of
the variables that are not errors (for s_i, c_i the bounds of sin, cos over x_i's range), and free polynomials ``lambda_i``. The SDP (cvxpy, Clarabel)
proposes; then, following Peyrl and Parrilo, u and every multiplier but sigma_0 are rounded to
rationals, sigma_0's Gram matrix is projected exactly onto the identity's affine space, and
every Gram matrix is proved positive semidefinite by an exact rational LDL'. Monomials whose
Gram diagonal the solver leaves at zero are dropped (facial reduction) so that the projected
matrix can be PSD where the condition holds with equality on a set.
"""

from __future__ import annotations

import itertools
import logging
from fractions import Fraction

import cvxpy as cp
import numpy as np
import sympy

from mrverify.certify.assumption2.condition import Condition
from mrverify.certify.assumption2.sos_poly import polynomial_rows
from mrverify.exact import bounded_denominator, from_sympy, is_psd, qs, to_sympy

__all__ = ["sos_certificate", "polynomial_rows"]

log = logging.getLogger(__name__)

Mono = tuple[int, ...]


def _monos(n: int, deg: int) -> list[Mono]:
    out = []
    for d in range(deg + 1):
        for combo in itertools.combinations_with_replacement(range(n), d):
            m = [0] * n
            for i in combo:
                m[i] += 1
            out.append(tuple(m))
    return out


def _add(a: Mono, b: Mono) -> Mono:
    return tuple(x + y for x, y in zip(a, b, strict=True))


def _poly(expr, gens) -> dict[Mono, Fraction]:
    p = sympy.Poly(expr, *gens)
    return {m: from_sympy(c) for m, c in zip(p.monoms(), p.coeffs(), strict=True)}


def _gram_terms(basis: list[Mono], g: dict[Mono, Fraction]):
    """(i, j, monomial, coefficient) of m_i m_j g for i <= j (off-diagonal doubled)."""
    for i, j in itertools.combinations_with_replacement(range(len(basis)), 2):
        mm = _add(basis[i], basis[j])
        for gm, gc in g.items():
            yield i, j, _add(mm, gm), gc * (1 if i == j else 2)


def sos_certificate(cond: Condition, *, u_degree: int = 1, max_degree: int = 4) -> tuple[dict | None, str]:
    """``(evidence, message)``: the exact SOS certificate, or None and why there is none."""
    got, why = polynomial_rows(cond)
    if got is None:
        return None, why
    gens, rows, trig = got.gens, list(got.rows), got.trig
    # U bounded: u(z) inside U is two more identities of the same form, psi + a u with
    # (psi, a) = (hi, -1) and (-lo, 1), sharing u.
    if cond.u_upper[0] is not None:
        rows = rows + [("u_upper", to_sympy(cond.u_upper[0]),
                        sympy.Integer(-1))]
    if cond.u_lower[0] is not None:
        rows = rows + [("u_lower", -to_sympy(cond.u_lower[0]),
                        sympy.Integer(1))]
    n = len(gens)
    idx = {s: i for i, s in enumerate(gens)}
    box = {s: (lo, hi) for s, lo, hi in zip(cond.symbols, cond.lower, cond.upper, strict=True)}
    cons_g: list[tuple[str, dict]] = [("h_e", _poly(cond.h_e, gens))]
    if cond.h_x is not None:
        cons_g.append(("h_x", _poly(cond.h_x.xreplace(got.subs), gens)))
    for s in gens:
        if s.name.startswith("e_"):
            continue
        lo, hi = box[s] if s in box else got.trig_box[s.name]   # sin/cos: the angle's range
        cons_g.append((f"box:{s.name}", _poly(sympy.expand((s - to_sympy(lo)) * (to_sympy(hi) - s)), gens)))
    target_deg = max(max(sympy.Poly(psi, *gens).total_degree(), sympy.Poly(a, *gens).total_degree() + u_degree)
                     for _, psi, a in rows)
    D = target_deg + (target_deg % 2)
    if D > max_degree:
        return None, (f"degree {D} exceeds the limit {max_degree} (at degree {D} in {n} variables sigma_0 "
                      f"alone needs a {len(_monos(n, D // 2))} x {len(_monos(n, D // 2))} Gram matrix)")
    u_basis = _monos(n, u_degree)
    drop: set = set()
    for attempt in range(3):
        sol = _solve(gens, rows, cons_g, trig, idx, u_basis, D, drop)
        if sol is None:
            return None, "the SDP solver found no SOS certificate at this degree"
        ev, small = _exact(gens, rows, cons_g, trig, idx, u_basis, D, sol)
        if ev is not None:
            ev["variables"] = [s.name for s in gens]
            if got.trig_box:
                ev["trig_box"] = {k: [_s(a), _s(b)] for k, (a, b) in got.trig_box.items()}
            if got.denominators:
                ev["denominators"] = [{"row": d["row"], "q": _terms(d["q"]), "sign": d["sign"],
                                       "enclosure": [_s(x) for x in d["enclosure"]],
                                       "psi": _terms(d["psi"]), "a": _terms(d["a"])} for d in got.denominators]
            return ev, f"SOS certificate of degree {D} verified exactly (attempt {attempt + 1})"
        if not small - drop:
            break
        drop |= small
    return None, "rounding did not give an exactly PSD certificate"


def _setup(gens, rows, cons_g, trig, idx, u_basis, D, drop):
    n = len(gens)
    uc = cp.Variable(len(u_basis))
    t = cp.Variable()
    constraints, grams = [], []
    for r, (name, psi, a) in enumerate(rows):
        eq: dict[Mono, object] = {}

        def put(m, expr, eq=eq):
            eq[m] = eq.get(m, 0) + expr

        for m, c in _poly(psi, gens).items():
            put(m, float(c))
        for m, c in _poly(a, gens).items():
            for k, um in enumerate(u_basis):
                put(_add(m, um), float(c) * uc[k])
        row_grams = []
        sets = [("sigma0", {tuple([0] * n): Fraction(1)})] + cons_g
        for gname, g in sets:
            gdeg = max(sum(m) for m in g)
            bdeg = (D - gdeg) // 2
            if bdeg < 0:
                continue
            basis = [m for m in _monos(n, bdeg) if (r, gname, m) not in drop]
            if not basis:
                continue
            Q = cp.Variable((len(basis), len(basis)), symmetric=True)
            constraints.append(Q - t * np.eye(len(basis)) >> 0)
            for i, j, m, c in _gram_terms(basis, g):
                put(m, -float(c) * Q[i, j])
            row_grams.append((gname, basis, Q))
        lams = []
        for s, c in trig:
            lb = _monos(n, D - 2)
            lv = cp.Variable(len(lb))
            for k, m in enumerate(lb):
                mm = list(m)
                for sym, e in ((s, 2), (c, 2)):
                    m2 = list(mm)
                    m2[idx[sym]] += e
                    put(tuple(m2), -lv[k])
                put(tuple(mm), lv[k])
            lams.append((s, c, lb, lv))
        constraints += [expr == 0 for expr in eq.values() if not isinstance(expr, (int, float)) or expr != 0]
        grams.append((name, row_grams, lams))
    constraints.append(t <= 1)
    return cp.Problem(cp.Maximize(t), constraints), uc, t, grams


def _solve(gens, rows, cons_g, trig, idx, u_basis, D, drop):
    prob, uc, t, grams = _setup(gens, rows, cons_g, trig, idx, u_basis, D, drop)
    try:
        prob.solve(solver=cp.CLARABEL)
    except cp.SolverError:
        return None
    if prob.status != cp.OPTIMAL or t.value is None or t.value < -1e-6:
        log.info("SOS SDP: status %s, t = %s", prob.status, t.value)
        return None
    return uc.value, grams, drop


def _short(x: float) -> Fraction:
    """A solver's float as a short rational (denominator at most 10^8); exactness comes later."""
    return bounded_denominator(x, 10**8)


def _exact(gens, rows, cons_g, trig, idx, u_basis, D, sol):
    u_val, grams, _ = sol
    n = len(gens)
    u = {m: _short(c) for m, c in zip(u_basis, u_val, strict=True) if _short(c) != 0}
    out_rows, small = [], set()
    for r, (name, psi, a) in enumerate(rows):
        _, row_grams, lams = grams[r]
        resid = dict(_poly(psi, gens))
        for m, c in _poly(a, gens).items():
            for um, uc in u.items():
                mm = _add(m, um)
                resid[mm] = resid.get(mm, 0) + c * uc
        mults, sigma0 = [], None
        for gname, basis, Q in row_grams:
            Qv = (Q.value + Q.value.T) / 2
            for i, m in enumerate(basis):
                if Qv[i, i] < 1e-7 * max(1.0, float(np.max(np.diag(Qv)))):
                    small.add((r, gname, m))
            if gname == "sigma0":
                sigma0 = (basis, Qv)
                continue
            Qr = [[_short(Qv[i, j]) for j in range(len(basis))] for i in range(len(basis))]
            g = dict(cons_g)[gname]
            for i, j, m, c in _gram_terms(basis, g):
                resid[m] = resid.get(m, 0) - c * Qr[i][j]
            mults.append({"g": gname, "basis": [list(m) for m in basis], "gram": Qr})
        lam_json = []
        for s, c, lb, lv in lams:
            coeffs = {m: _short(v) for m, v in zip(lb, lv.value, strict=True) if _short(v) != 0}
            for m, q in coeffs.items():
                for sym in (s, c):
                    m2 = list(m)
                    m2[idx[sym]] += 2
                    resid[tuple(m2)] = resid.get(tuple(m2), 0) - q
                resid[m] = resid.get(m, 0) + q
            lam_json.append({"s": s.name, "c": c.name, "poly": [[list(m), _s(q)] for m, q in coeffs.items()]})
        if sigma0 is None:
            if any(v != 0 for v in resid.values()):
                return None, small
            basis0, Q0 = [], []
        else:
            basis0, Qv = sigma0
            Q0 = _project(basis0, [[_short(Qv[i, j]) for j in range(len(basis0))] for i in range(len(basis0))], resid)
            if Q0 is None:
                return None, small
        for mlt in mults:
            if not is_psd(mlt["gram"]):
                return None, small
        if not is_psd(Q0):
            return None, small
        out_rows.append({"row": name,
                         "sigma0": {"basis": [list(m) for m in basis0], "gram": [[_s(x) for x in r_] for r_ in Q0]},
                         "multipliers": [{"g": m["g"], "basis": m["basis"],
                                          "gram": [[_s(x) for x in r_] for r_ in m["gram"]]} for m in mults],
                         "lambda": lam_json})
    assert n == len(gens)
    return {"u": [[list(m), _s(c)] for m, c in u.items()], "rows": out_rows}, small


_s = qs


def _terms(p: dict) -> list:
    return [[list(m), _s(c)] for m, c in p.items()]


def _project(basis, Q, resid):
    """Q adjusted exactly so that m' Q m equals ``resid`` (orthogonal projection per monomial)."""
    groups: dict[Mono, list[tuple[int, int]]] = {}
    for i in range(len(basis)):
        for j in range(len(basis)):
            groups.setdefault(_add(basis[i], basis[j]), []).append((i, j))
    if any(v != 0 and m not in groups for m, v in resid.items()):
        return None
    Q = [row[:] for row in Q]
    for m, cells in groups.items():
        cur = sum((Q[i][j] for i, j in cells), Fraction(0))
        delta = (resid.get(m, Fraction(0)) - cur) / len(cells)
        for i, j in cells:
            Q[i][j] += delta
    return Q
