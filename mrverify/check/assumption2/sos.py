"""Checker: the SOS evidence of an ``assumption_2`` claim, identity and PSD-ness exactly.

Per row r of the checker's own derivation, with ``sin(x_b) -> s_b`` and ``cos(x_b) -> c_b``:

    psi_r + a_r u - sigma_0 - sum_j sigma_j g_j - sum_b lambda_b (s_b^2 + c_b^2 - 1) == 0

coefficient by coefficient in rationals (python-flint ``fmpq_mpoly``), where every sigma is
m' G m for the stated monomial basis and rational Gram matrix G, and every G is proved PSD
exactly (:func:`psd_exact`). With U = [lo, hi] bounded, ``hi - u`` and ``u - lo`` must have
identities of the same form (rows ``u_upper``, ``u_lower``).

The certificate names; the checker derives (:func:`mrverify.check.assumption2.poly.structure`):
``sos.variables`` must be exactly the condition's variables that occur after the substitution
plus exactly the s_b / c_b it introduces (sin / cos of x_b occurring in a derived row or
barrier); a multiplier's ``g`` is one of ``h_e``, ``h_x`` (only when the design has h_x),
``box:x_i`` / ``box:v_i`` (an SOS variable, (z - lo)(hi - z) with the design's bounds) and
``box:s_b`` / ``box:c_b`` ((z - lo)(hi - z) with the proved bounds of ``sos.trig_box``,
[-1, 1] when absent); a ``lambda`` names ``s = s_b`` and ``c = c_b`` of one state b whose sin
and cos both occur. Denominators are the checker's own (:func:`~.poly.cleared_rows`).

Bounds: a Gram matrix has at most :data:`MAX_GRAM` rows; one proof states at most
:data:`~.poly.MAX_GRAM_ENTRIES` Gram entries and :data:`~.poly.MAX_TERMS` terms.
"""

from __future__ import annotations

import math
from operator import add, mul

import sympy
from flint import fmpq, fmpq_mat

from mrverify.check._exact import CheckFailure
from mrverify.check.assumption2.derive import Derived
from mrverify.check.assumption2.poly import Budget, Ring, cleared_rows, rat, structure, trig_bounds

__all__ = ["MAX_GRAM", "MAX_GRAM_BITS", "check_sos", "psd_exact"]

#: Largest Gram matrix (rows) the checker accepts.
MAX_GRAM = 500
#: Most bits (numerators and denominators together) of one Gram matrix's entries; the
#: exact PSD test's cost grows with them (the largest shipped matrix holds about 95,000).
MAX_GRAM_BITS = 1 << 23
#: Largest total degree of a Gram basis monomial.
MAX_HALF = 64
#: Below this size the exact LDL' runs directly (no congruence attempt).
_SMALL = 12
#: Largest matrix the exact LDL' runs on when neither fast path decides.
_LDL_MAX = 64


def _ldl(M: list[list[fmpq]]) -> bool:
    """Exact symmetric LDL' on the upper triangle (a zero pivot needs its row zero)."""
    n = len(M)
    M = [list(r) for r in M]
    for k in range(n):
        rk = M[k]
        p = rk[k]
        if p < 0:
            return False
        if p == 0:
            if any(rk[i] != 0 for i in range(k + 1, n)):
                return False
            continue
        for i in range(k + 1, n):
            f = rk[i] / p
            if f != 0:
                ri = M[i]
                for j in range(i, n):
                    ri[j] -= f * rk[j]
    return True


def _dot(a, b) -> float:
    return sum(map(mul, a, b))


def _congruent_dominant(M: list[list[fmpq]]) -> bool:
    """True when W M W' is diagonally dominant (so M is PSD) for W from a float Cholesky.

    W is any rational lower triangular matrix with a nonzero diagonal (the floats are read
    exactly); W M W' is computed exactly (fmpq_mat) and its dominance checked in integers, so a
    True is a proof: M = W^-1 (W M W') W^-T with W M W' PSD by Gershgorin. False proves nothing.
    """
    n = len(M)
    try:
        f = [[float(x) for x in r] for r in M]
        d = [1.0 / math.sqrt(f[i][i]) for i in range(n)]
        C = [[f[i][j] * d[i] * d[j] for j in range(n)] for i in range(n)]
        L: list[list[float]] = []
        for i in range(n):
            Li = []
            for j in range(i):
                Li.append((C[i][j] - _dot(Li, L[j])) / L[j][j])
            piv = C[i][i] - _dot(Li, Li)
            if not piv > 0:
                return False
            Li.append(math.sqrt(piv))
            L.append(Li)
        cols: list[list[float]] = []          # column j of L^-1, from row j down
        X = [[0.0] * n for _ in range(n)]
        for j in range(n):
            col = [1.0 / L[j][j]]
            for i in range(j + 1, n):
                col.append(-_dot(L[i][j:i], col) / L[i][i])
            cols.append(col)
            for i, v in enumerate(col, start=j):
                X[i][j] = v * d[j]
        if not all(math.isfinite(v) for r in X for v in r):
            return False
        W = fmpq_mat(n, n, [fmpq(*v.as_integer_ratio()) for r in X for v in r])
    except (ValueError, OverflowError, ZeroDivisionError):
        return False
    if any(W[i, i] == 0 for i in range(n)):
        return False
    F = fmpq_mat(n, n, [x for r in M for x in r])
    R = W * F * W.transpose()
    N, _den = R.numer_denom()
    E = [int(v) for v in N.entries()]
    for i in range(n):
        row = E[i * n:(i + 1) * n]
        if row[i] < sum(abs(v) for v in row) - abs(row[i]):
            return False
    return True


def _negative_direction(M: list[list[fmpq]]) -> bool:
    """True when a rational v with v' M v < 0 exactly is found (so M is not PSD).

    The float Cholesky of M's diagonally scaled copy stops at the first pivot that is not
    positive; v = [-C_11^-1 c; 1, 0, ...] (a float solve, read exactly) makes v' C v that
    pivot. v' M v is then computed exactly (fmpq_mat); only its sign decides. False proves
    nothing.
    """
    n = len(M)
    try:
        f = [[float(x) for x in r] for r in M]
        d = [1.0 / math.sqrt(f[i][i]) for i in range(n)]
        C = [[f[i][j] * d[i] * d[j] for j in range(n)] for i in range(n)]
        L: list[list[float]] = []
        stop = None
        for i in range(n):
            Li: list[float] = []
            for j in range(i):
                Li.append((C[i][j] - _dot(Li, L[j])) / L[j][j])
            piv = C[i][i] - _dot(Li, Li)
            if not piv > 0:
                stop = i
                break
            Li.append(math.sqrt(piv))
            L.append(Li)
        if stop is None:
            return False
        # y = L_11^-1 c (c = C[:stop, stop]), then w = L_11^-T y = C_11^-1 c
        y: list[float] = []
        for i in range(stop):
            y.append((C[i][stop] - _dot(L[i][:i], y)) / L[i][i])
        w = [0.0] * stop
        for i in reversed(range(stop)):
            w[i] = (y[i] - sum(L[k][i] * w[k] for k in range(i + 1, stop))) / L[i][i]
        v = [-w[i] * d[i] for i in range(stop)] + [d[stop]] + [0.0] * (n - stop - 1)
        if not all(math.isfinite(x) for x in v):
            return False
        V = fmpq_mat(n, 1, [fmpq(*x.as_integer_ratio()) for x in v])
    except (ValueError, OverflowError, ZeroDivisionError):
        return False
    F = fmpq_mat(n, n, [x for r in M for x in r])
    return (V.transpose() * F * V)[0, 0] < 0


def _psd(M: list[list[fmpq]]) -> bool:
    """Exact PSD test of a symmetric fmpq matrix."""
    n = len(M)
    for i in range(n):
        if M[i][i] < 0:
            return False
    keep = [i for i in range(n) if M[i][i] != 0]
    if len(keep) < n:                     # a zero pivot: its row must vanish, then drop it
        gone = set(range(n)) - set(keep)
        if any(M[i][j] != 0 for i in gone for j in range(n)):
            return False
        M = [[M[i][j] for j in keep] for i in keep]
    if len(M) <= _SMALL:
        return _ldl(M)
    if _congruent_dominant(M):
        return True
    if _negative_direction(M):
        return False
    # Neither fast path decided: the exact LDL' only where its cost stays bounded; a larger
    # matrix is refused as not proved PSD (a rejection is always sound).
    return len(M) <= _LDL_MAX and _ldl(M)


def _matrix(rows, n: int) -> list[list[fmpq]]:
    if not isinstance(rows, list) or len(rows) != n or any(not isinstance(r, list) or len(r) != n for r in rows):
        raise CheckFailure(f"a Gram matrix is not {n} x {n}", key="gram")
    M = [[rat(x) for x in r] for r in rows]
    size = sum(x.p.bit_length() + x.q.bit_length() for r in M for x in r)
    if size > MAX_GRAM_BITS:
        raise CheckFailure(f"a Gram matrix holds {size} bits of numerators and denominators (the "
                           f"checker accepts at most {MAX_GRAM_BITS})", key="gram")
    if any(M[i][j] != M[j][i] for i in range(n) for j in range(i)):
        raise CheckFailure("a Gram matrix is not symmetric", key="gram")
    return M


def psd_exact(rows: list[list[str]]) -> bool:
    """Exact PSD test of a rational matrix (False when not square and symmetric).

    A small matrix (and any the fast path does not settle) gets a symmetric LDL' in fmpq, a
    zero pivot requiring its row to vanish; a larger one first tries an exact congruence
    W M W' (W rational, from a float Cholesky) that is diagonally dominant.
    """
    if not isinstance(rows, list):
        return False
    try:
        M = _matrix(rows, len(rows))
    except CheckFailure:
        return False
    return _psd(M)


def _sigma(ring: Ring, gram: dict, budget: Budget, where: str, what: str, key: str = "sos"):
    """m' G m as a polynomial, with G checked PSD (a :class:`CheckFailure` at ``key`` if not)."""
    gram_of = f"the Gram matrix of {what}"
    if not isinstance(gram, dict):
        raise CheckFailure(f"{where}: {what} is not a Gram object", key=key)
    basis, rows = gram.get("basis"), gram.get("gram")
    if not isinstance(basis, list):
        raise CheckFailure(f"{where}: the basis of {what} is not a list", key=f"{key}.basis")
    n = len(basis)
    if n > MAX_GRAM:
        raise CheckFailure(f"{where}: {gram_of} has dimension {n} (the checker accepts at most {MAX_GRAM})",
                           key=f"{key}.basis")
    budget.take_entries(max(n * n, 1))
    B = [ring.exps(b, max_degree=MAX_HALF) for b in basis]
    try:
        M = _matrix(rows, n)
    except CheckFailure as exc:
        raise CheckFailure(f"{where}: {gram_of} is not positive semidefinite ({exc})",
                           key=f"{key}.gram") from None
    if not _psd(M):
        raise CheckFailure(f"{where}: {gram_of} is not positive semidefinite", key=f"{key}.gram")
    acc: dict = {}
    for i in range(n):
        bi, Mi = B[i], M[i]
        for j in range(i, n):
            g = Mi[j]
            if g == 0:
                continue
            m = tuple(map(add, bi, B[j]))
            v = g if i == j else 2 * g
            acc[m] = acc[m] + v if m in acc else v
    return ring.ctx.from_dict({m: c for m, c in acc.items() if c != 0})


def check_sos(der: Derived, sos: dict) -> None:
    """Check that the SOS evidence proves every row; a :class:`CheckFailure` names what fails."""
    st = structure(der)
    names = sos.get("variables") if isinstance(sos, dict) else None
    if not isinstance(names, list) or any(not isinstance(nm, str) for nm in names):
        raise CheckFailure("sos.variables must be a list of names", key="sos.variables")
    if len(set(names)) != len(names):
        raise CheckFailure("sos.variables repeats a name", key="sos.variables")
    missing, extra = sorted(set(st.symbols) - set(names)), sorted(set(names) - set(st.symbols))
    if missing or extra:
        raise CheckFailure(f"sos.variables must be the checker's {sorted(st.symbols)} (the condition's "
                           "variables and the s_/c_ of each sin/cos that occurs): missing "
                           f"{missing}, not of the condition {extra}", key="sos.variables")
    ring = Ring(names, st.symbols)
    budget = Budget()
    try:
        _check(der, sos, st, ring, budget)
    except ValueError as exc:        # evidence of the wrong shape (Ring, rat)
        raise CheckFailure(str(exc), key="sos") from None


def _check(der: Derived, sos: dict, st, ring: Ring, budget: Budget) -> None:
    u = ring.terms(sos.get("u"), budget)
    trig = trig_bounds(der, st, sos.get("trig_box", {}))
    sym = {nm: ring.ctx.gens()[k] for k, nm in enumerate(ring.names)}
    g_defs = {}
    for key, ex in (("h_e", der.h_e), ("h_x", der.h_x)):
        if ex is None:
            continue
        p = ring.from_expr(sympy.sympify(ex).xreplace(st.subs))
        if p is None:
            raise CheckFailure(f"{key} is not a polynomial in sos.variables", key=f"condition.{key}")
        g_defs[key] = p
    for name, (lo, hi) in list(st.boxes.items()) + list(trig.items()):
        z = sym[name]
        g_defs[f"box:{name}"] = (z - fmpq(lo.numerator, lo.denominator)) * (fmpq(hi.numerator, hi.denominator) - z)
    circle = {pair: sym[pair[0]] ** 2 + sym[pair[1]] ** 2 - 1 for pair in st.pairs}
    names, a_list, psi_list = list(der.row_names), list(der.row_a), list(der.row_psi)
    if der.u_upper is not None:          # u(z) <= hi as one more identity: (hi) + (-1) u
        names.append("u_upper")
        a_list.append(sympy.Integer(-1))
        psi_list.append(sympy.Rational(der.u_upper.numerator, der.u_upper.denominator))
    if der.u_lower is not None:          # u(z) >= lo: (-lo) + (1) u
        names.append("u_lower")
        a_list.append(sympy.Integer(1))
        psi_list.append(-sympy.Rational(der.u_lower.numerator, der.u_lower.denominator))
    stated = sos.get("rows")
    if not isinstance(stated, list) or any(not isinstance(r, dict) for r in stated):
        raise CheckFailure("sos.rows must be a list of identities", key="sos.rows")
    rows = {r.get("row"): r for r in stated}
    if set(rows) != set(names) or len(rows) != len(stated):
        raise CheckFailure("sos.rows must give exactly one identity per row of the condition (and per "
                           "side of U)", key="sos.rows")
    cleared = cleared_rows(der, ring, st, sos.get("denominators", []), names, a_list, psi_list, budget)
    for rname, psi, a in cleared:
        r = rows[rname]
        at_row = f"sos.rows[{rname}]"
        lhs = psi + a * u
        rhs = _sigma(ring, r.get("sigma0"), budget, f"row {rname}", "sigma0", key=f"{at_row}.sigma0")
        mults, lams = r.get("multipliers"), r.get("lambda")
        if not isinstance(mults, list) or not isinstance(lams, list):
            raise CheckFailure(f"row {rname}: multipliers and lambda must be lists", key=at_row)
        for k, mlt in enumerate(mults):
            g = mlt.get("g") if isinstance(mlt, dict) else None
            if not isinstance(g, str) or g not in g_defs:
                raise CheckFailure(f"row {rname}: multiplier {k} names an unknown constraint {g!r} (the "
                                   f"checker derives {', '.join(sorted(g_defs))})",
                                   key=f"{at_row}.multipliers[{k}]")
            sig = _sigma(ring, mlt, budget, f"row {rname}", f"multiplier {k} ({g})",
                         key=f"{at_row}.multipliers[{k}]")
            rhs += sig * g_defs[g]
        for lam in lams:
            pair = (lam.get("s"), lam.get("c")) if isinstance(lam, dict) else None
            if pair is None or not all(isinstance(t, str) for t in pair) or pair not in circle:
                raise CheckFailure(f"row {rname}: lambda names {pair!r}, not a pair (s_b, c_b) the checker "
                                   f"introduces ({sorted(circle) or 'none'})", key=f"{at_row}.lambda")
            rhs += ring.terms(lam.get("poly"), budget) * circle[pair]
        diff = lhs - rhs
        if diff != 0:
            at, coeff = ring.first_term(diff)
            raise CheckFailure(f"row {rname}: the identity fails at monomial {at} (coefficient {coeff})",
                               key=at_row)
