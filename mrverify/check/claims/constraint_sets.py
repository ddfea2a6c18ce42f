"""Checker of the ``constraint_sets`` claim (SPEC.md, section constraint_sets).

The claim states the standing hypotheses of Theorem 1 on the design's sets:
X_d ⊆ X_c, S_x = {h_x >= 0} ⊆ X_c and x(0) ∈ S_x ∩ X_d. The checker reads X_c and X_d
(rows in the design's order: per state its upper then its lower bound, or ``A``/``b`` as
written), h_x and x(0) from the design file itself, exactly, and uses from the certificate
only the multipliers of its bounds and its points. Each of the three parts has a stated
status, verified as follows:

* ``X_d_in_X_c``: ``proved``: one bound per row (a, b) of X_c over X_d (y >= 0, X_d.A' y = a
  exactly, y' X_d.b <= value <= b); ``failed``: a witness point x with X_d.A x <= X_d.b and
  a_row' x > b_row, exactly.
* ``S_x_in_X_c``: the ``form`` must be the checker's (``all``: no h_x, S_x = R^n; ``affine``;
  ``ellipsoid``: h_x = r - (x - m)' P (x - m) exactly with P positive definite;
  ``nonlinear``: anything else). ``proved``: X_c has no row; or (affine, S_x = {-c'x <= c0})
  per row a one-multiplier bound y >= 0 with -y c = a and y c0 <= value <= b; or (ellipsoid)
  per row r < 0 (S_x empty), or b - a'm >= 0 and r a'P^{-1}a <= (b - a'm)^2 in rationals.
  ``failed``: a witness point with h_x(x) >= 0 exactly (a rational value) and a_row' x > b_row.
* ``initial_state``: ``proved``: x(0) satisfies every row of X_d and h_x(x(0)) is a rational
  >= 0; ``failed``: ``violates`` names a row of X_d that x(0) violates, or S_x with
  h_x(x(0)) < 0.

* ``x_in_D`` (optional, not part of the status): whether one planner period's reach lies
  strictly inside D, so that Theorem 1 keeps x in D (:mod:`.stays_in_d`, the checker's own
  decision; a stated ``holds: true`` it does not reach is a rejection).

``inconclusive`` parts are accepted, and so is an ``inconclusive`` claim with evidence ``{}``.
The claim's status must be the combination of its parts' (failed if one failed, proved if all
are, else inconclusive).
"""

from __future__ import annotations

import time
from fractions import Fraction
from typing import Any

import sympy

from mrverify.check._exact import CheckFailure, dot, fmt, qvec, verify_bound
from mrverify.check.verdict import Verdict

__all__ = ["verify", "design_sets"]

_INF = float("inf")
PARTS = ("X_d_in_X_c", "S_x_in_X_c", "initial_state")


def _rational(v: Any, key: str) -> Fraction:
    if isinstance(v, Fraction):
        return v
    if isinstance(v, int) and not isinstance(v, bool):
        return Fraction(v)
    raise CheckFailure(f"design: key {key!r} is not a finite rational")


def _rows(exact: Any, key: str, names: tuple[str, ...]) -> tuple[tuple, tuple]:
    """The rows of the design's set ``key``: ``A``/``b`` as written, else per state the
    upper bound (e_i) then the lower (-e_i), infinite bounds dropped; "unbounded": none."""
    n = len(names)
    if f"{key}.A" in exact or f"{key}.b" in exact:
        A = tuple(tuple(_rational(v, f"{key}.A") for v in row) for row in exact.get(f"{key}.A", ()))
        b = tuple(_rational(v, f"{key}.b") for v in exact.get(f"{key}.b", ()))
        if len(A) != len(b):
            raise CheckFailure(f"design: {key}.A and {key}.b have different lengths")
        return A, b
    lower: list[Any] = [None] * n
    upper: list[Any] = [None] * n
    if f"{key}.lower" in exact:
        lower = list(exact[f"{key}.lower"])
    if f"{key}.upper" in exact:
        upper = list(exact[f"{key}.upper"])
    for i, s in enumerate(names):
        if f"{key}.bounds.{s}" in exact:
            lower[i], upper[i] = exact[f"{key}.bounds.{s}"]
    A, b = [], []
    for i in range(n):
        for sign, v in ((1, upper[i]), (-1, lower[i])):
            if v is None or v in (_INF, -_INF):
                continue
            A.append(tuple(Fraction(sign if j == i else 0) for j in range(n)))
            b.append(sign * _rational(v, key))
    return tuple(A), tuple(b)


def _h_x(design: Any) -> sympy.Expr | None:
    if design.h_x is None:
        return None
    if design.h_x.atoms(sympy.Float):        # the design's expressions hold exact rationals
        raise CheckFailure("design: h_x holds a floating-point number; the checker reads exact "
                           "rationals only")
    return sympy.expand(design.h_x)


def _symbols(h: sympy.Expr, names: tuple[str, ...]) -> list:
    by_name = {s.name: s for s in h.free_symbols}
    extra = set(by_name) - set(names)
    if extra:
        raise CheckFailure(f"design: h_x uses {sorted(extra)}, which are not states")
    return [by_name.get(s, sympy.Symbol(s, real=True)) for s in names]


def _value(h: sympy.Expr, xs: list, x: tuple) -> Fraction | None:
    """h(x) when it is a rational number, else None."""
    v = h.xreplace({s: sympy.Rational(t.numerator, t.denominator) for s, t in zip(xs, x, strict=True)})
    return Fraction(int(v.p), int(v.q)) if v.is_Rational else None


def _affine(h: sympy.Expr, xs: list) -> tuple[tuple, Fraction] | None:
    """(c, c0) with h = c'x + c0 exactly, or None."""
    try:
        poly = sympy.Poly(h, *xs, domain="QQ")
    except (sympy.PolynomialError, sympy.CoercionFailed):
        return None
    if poly.total_degree() > 1:
        return None
    zero = dict.fromkeys(xs, 0)
    c = tuple(sympy.diff(h, s) for s in xs)
    c0 = h.xreplace(zero)
    if not all(v.is_Rational for v in c + (c0,)):
        return None
    return tuple(Fraction(int(v.p), int(v.q)) for v in c), Fraction(int(c0.p), int(c0.q))


def _positive_definite(P: list[list[Fraction]]) -> bool:
    """Exact Gaussian elimination: every pivot positive."""
    M = [row[:] for row in P]
    n = len(M)
    for k in range(n):
        if M[k][k] <= 0:
            return False
        for i in range(k + 1, n):
            f = M[i][k] / M[k][k]
            for j in range(k, n):
                M[i][j] -= f * M[k][j]
    return True


def _ellipsoid(h: sympy.Expr, xs: list) -> tuple[list, tuple, Fraction] | None:
    """(P^{-1}, m, r) with h = r - (x - m)' P (x - m) exactly and P positive definite, or None."""
    try:
        poly = sympy.Poly(h, *xs, domain="QQ")
    except (sympy.PolynomialError, sympy.CoercionFailed):
        return None
    if poly.total_degree() != 2:
        return None
    n = len(xs)
    P = sympy.Matrix(n, n, lambda i, j: -sympy.diff(h, xs[i], xs[j]) / 2)
    Pq = [[Fraction(int(P[i, j].p), int(P[i, j].q)) for j in range(n)] for i in range(n)]
    if not _positive_definite(Pq):
        return None
    zero = dict.fromkeys(xs, 0)
    g0 = sympy.Matrix([sympy.diff(h, s).xreplace(zero) for s in xs])
    Pinv = P.inv()
    m = Pinv * g0 / 2
    r = h.xreplace(zero) + (g0.T * Pinv * g0)[0, 0] / 4
    dev = sympy.Matrix(xs) - m
    if sympy.expand(h - r + (dev.T * P * dev)[0, 0]) != 0:
        return None
    q = lambda v: Fraction(int(v.p), int(v.q))  # noqa: E731
    return ([[q(Pinv[i, j]) for j in range(n)] for i in range(n)], tuple(q(v) for v in m), q(r))


def design_sets(design: Any) -> dict:
    """X_c, X_d (rows), h_x with its form, and x(0), all from the design file."""
    names = tuple(design.states)
    exact = design.exact
    Xc = _rows(exact, "sets.X_c", names)
    Xd = _rows(exact, "sets.X_d", names)
    if "simulation.initial_state" not in exact:
        raise CheckFailure("design: no exact value for key 'simulation.initial_state'")
    x0 = tuple(_rational(v, "simulation.initial_state") for v in exact["simulation.initial_state"])
    h = _h_x(design)
    out = {"X_c": Xc, "X_d": Xd, "x0": x0, "h": h, "xs": None, "form": "all"}
    if h is not None:
        xs = _symbols(h, names)
        out["xs"] = xs
        aff = _affine(h, xs)
        if aff is not None:
            out.update(form="affine", affine=aff)
        else:
            ell = _ellipsoid(h, xs)
            out.update(form="ellipsoid", ellipsoid=ell) if ell is not None else out.update(form="nonlinear")
    return out


def _point(w: Any, n: int, m: int, what: str) -> tuple[tuple, int]:
    if not isinstance(w, dict):
        raise CheckFailure(f"{what}: a failed part needs a witness point")
    x = qvec(w.get("point"), f"{what}.point", n)
    row = w.get("row")
    if not isinstance(row, int) or not 0 <= row < m:
        raise CheckFailure(f"{what}.row: X_c has no row {row!r} ({m} rows)")
    return x, row


def _beyond(sets: dict, x: tuple, row: int, what: str) -> None:
    a, b = sets["X_c"][0][row], sets["X_c"][1][row]
    if dot(a, x) <= b:
        raise CheckFailure(f"{what}: the point satisfies row {row} of X_c "
                           f"({fmt(dot(a, x))} <= {fmt(b)})")


def _x_d(part: dict, sets: dict, n: int) -> str:
    what = "evidence.X_d_in_X_c"
    (CA, Cb), (DA, Db) = sets["X_c"], sets["X_d"]
    status = part["status"]
    if status == "proved":
        bounds = part.get("bounds")
        if not isinstance(bounds, list) or len(bounds) != len(CA):
            raise CheckFailure(f"{what}.bounds: expected one bound per row of X_c ({len(CA)})")
        for i, (a, b) in enumerate(zip(CA, Cb, strict=True)):
            value = verify_bound(DA, Db, a, bounds[i], f"{what}.bounds[{i}]")
            if value > b:
                raise CheckFailure(f"{what}.bounds[{i}]: value {fmt(value)} exceeds the rhs {fmt(b)} "
                                   f"of row {i} of X_c")
        return f"X_d ⊆ X_c ({len(CA)} rows bounded)"
    if status == "failed":
        x, row = _point(part.get("witness"), n, len(CA), f"{what}.witness")
        bad = next((i for i, (a, b) in enumerate(zip(DA, Db, strict=True)) if dot(a, x) > b), None)
        if bad is not None:
            raise CheckFailure(f"{what}.witness: the point violates row {bad} of X_d")
        _beyond(sets, x, row, f"{what}.witness")
        return f"a point of X_d violates row {row} of X_c"
    return "X_d ⊆ X_c not decided"


def _s_x(part: dict, sets: dict, n: int) -> str:
    what = "evidence.S_x_in_X_c"
    CA, Cb = sets["X_c"]
    form = sets["form"]
    if part.get("form") != form:
        raise CheckFailure(f"{what}.form: stated {part.get('form')!r}, the design's h_x gives {form!r}")
    status = part["status"]
    if status == "proved":
        if not CA:
            return "X_c = R^n"
        if form == "all":
            raise CheckFailure(f"{what}: there is no h_x (S_x = R^n) and X_c has {len(CA)} rows")
        if form == "nonlinear":
            raise CheckFailure(f"{what}: proved is not accepted for a nonlinear h_x")
        if form == "affine":
            c, c0 = sets["affine"]
            bounds = part.get("bounds")
            if not isinstance(bounds, list) or len(bounds) != len(CA):
                raise CheckFailure(f"{what}.bounds: expected one bound per row of X_c ({len(CA)})")
            F, f = (tuple(-v for v in c),), (c0,)
            for i, (a, b) in enumerate(zip(CA, Cb, strict=True)):
                value = verify_bound(F, f, a, bounds[i], f"{what}.bounds[{i}]")
                if value > b:
                    raise CheckFailure(f"{what}.bounds[{i}]: value {fmt(value)} exceeds the rhs "
                                       f"{fmt(b)} of row {i} of X_c")
            return f"S_x ⊆ X_c ({len(CA)} rows bounded over the half-space)"
        Pinv, m, r = sets["ellipsoid"]
        for i, (a, b) in enumerate(zip(CA, Cb, strict=True)):
            s = dot(a, tuple(dot(row, a) for row in Pinv))
            gap = b - dot(a, m)
            if not (r < 0 or (gap >= 0 and r * s <= gap * gap)):
                raise CheckFailure(f"{what}: the ellipsoid S_x reaches beyond row {i} of X_c")
        return f"S_x ⊆ X_c (the ellipsoid's support, {len(CA)} rows)"
    if status == "failed":
        x, row = _point(part.get("witness"), n, len(CA), f"{what}.witness")
        if sets["h"] is not None:
            hv = _value(sets["h"], sets["xs"], x)
            if hv is None or hv < 0:
                raise CheckFailure(f"{what}.witness: the point is not in S_x (h_x = "
                                   f"{'not rational' if hv is None else fmt(hv)})")
        _beyond(sets, x, row, f"{what}.witness")
        return f"a point of S_x violates row {row} of X_c"
    return "S_x ⊆ X_c not decided"


def _x0(part: dict, sets: dict) -> str:
    what = "evidence.initial_state"
    DA, Db = sets["X_d"]
    x0, status = sets["x0"], part["status"]
    if status == "proved":
        bad = next((i for i, (a, b) in enumerate(zip(DA, Db, strict=True)) if dot(a, x0) > b), None)
        if bad is not None:
            raise CheckFailure(f"{what}: stated proved, but x(0) violates row {bad} of X_d")
        if sets["h"] is not None:
            hv = _value(sets["h"], sets["xs"], x0)
            if hv is None or hv < 0:
                raise CheckFailure(f"{what}: stated proved, but h_x(x(0)) is "
                                   f"{'not a rational number' if hv is None else fmt(hv) + ' < 0'}")
        return "x(0) ∈ S_x ∩ X_d"
    if status == "failed":
        v = part.get("violates")
        if not isinstance(v, dict) or v.get("set") not in ("X_d", "S_x"):
            raise CheckFailure(f"{what}.violates: a failed part must name the set x(0) violates")
        if v["set"] == "X_d":
            i = v.get("row")
            if not isinstance(i, int) or not 0 <= i < len(DA):
                raise CheckFailure(f"{what}.violates: X_d has no row {i!r}")
            if dot(DA[i], x0) <= Db[i]:
                raise CheckFailure(f"{what}.violates: x(0) satisfies row {i} of X_d")
            return f"x(0) violates row {i} of X_d"
        hv = None if sets["h"] is None else _value(sets["h"], sets["xs"], x0)
        if hv is None or hv >= 0:
            raise CheckFailure(f"{what}.violates: h_x(x(0)) is not proved negative")
        return "h_x(x(0)) < 0"
    return "x(0) ∈ S_x ∩ X_d not decided"


def _x_in_d(part: dict, ctx: Any) -> str:
    """``x_in_D`` (informative for the status): a stated ``holds`` the checker's own decision
    (:mod:`mrverify.check.claims.stays_in_d`) does not reach is a rejection; ``false`` where
    the checker proves it is accepted (it claims less; the checker's decision decides the
    trusted item either way)."""
    from mrverify.check.claims.stays_in_d import decide

    proved, why = decide(ctx.data)
    if part["holds"] is True and not proved:
        raise CheckFailure(f"x_in_D: holds is true but the checker does not prove it ({why})",
                           key="evidence.x_in_D.holds")
    return f"x stays in D: {why}" if proved else "x stays in D: not proved"


def _combine(statuses: list[str]) -> str:
    if "failed" in statuses:
        return "failed"
    return "proved" if all(s == "proved" for s in statuses) else "inconclusive"


def verify(claim: dict, ctx: Any) -> Verdict:
    start = time.perf_counter()
    try:
        ev = claim["evidence"]
        if ev == {} and claim["status"] == "inconclusive":
            return Verdict(True, "inconclusive", f"not decided: {claim['remaining']}",
                           time.perf_counter() - start)
        if not isinstance(ev, dict) or any(not isinstance(ev.get(p), dict) for p in PARTS):
            raise CheckFailure(f"evidence: expected the parts {', '.join(PARTS)}")
        sets = design_sets(ctx.design)
        n = len(ctx.design.states)
        said = [_x_d(ev["X_d_in_X_c"], sets, n), _s_x(ev["S_x_in_X_c"], sets, n),
                _x0(ev["initial_state"], sets)]
        expected = _combine([ev[p]["status"] for p in PARTS])
        status = claim["status"]
        if "x_in_D" in ev:
            said.append(_x_in_d(ev["x_in_D"], ctx))
        if status != expected:
            raise CheckFailure(f"status: stated '{status}', its parts give '{expected}'")
    except CheckFailure as exc:
        return Verdict(False, "inconclusive", str(exc), time.perf_counter() - start)
    return Verdict(True, status, "; ".join(said), time.perf_counter() - start)
