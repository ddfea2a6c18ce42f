"""The ``constraint_sets`` claim: the design's sets are the ones the paper's theorem assumes.

Theorem 1 concludes ``x(t) ∈ X_c``; its proof needs ``S_x = {h_x >= 0} ⊆ X_c`` (eq. S_x_S_e),
``X_d ⊆ X_c`` (the constraints ``x^+ ∈ X_d ⊆ X_c``) and the initial condition
``x(0) ∈ S_x ∩ X_d``. Each of the three parts is decided exactly, from the design file's
rationals (``Design.exact``) and exact sympy expressions:

* ``X_d_in_X_c``: per row (a, b) of X_c an LP-duality bound of a'x over X_d (multipliers
  over X_d's rows, exact), or a point of X_d with a'x > b;
* ``S_x_in_X_c``: X_c = R^n (no rows) holds at once; with no h_x (S_x = R^n) a point beyond
  any row of X_c refutes it; an affine h_x is a half-space {-c'x <= c0}, bounded along a only
  when a = y (-c) with y >= 0 (the one multiplier), else a point of S_x beyond the row; a
  concave quadratic h_x = r - (x - m)' P (x - m) is an ellipsoid, h(S_x, a) = a'm +
  sqrt(r a'P^{-1}a) compared in rationals, else a rational point on the ellipsoid's ray;
  any other h_x is left ``inconclusive``;
* ``initial_state``: x(0) against X_d's rows and h_x(x(0)) >= 0, evaluated exactly.

The claim is ``failed`` when a part is refuted, ``proved`` when all three are, else
``inconclusive``. The independent checker re-derives every set from the design and uses only
the multipliers and points stated here.
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

import numpy as np
import sympy
from scipy.optimize import linprog

from mrverify.certify.context import bound_json, halfspaces
from mrverify.certify.duals import QPoly, support_evidence
from mrverify.certify.exact import design_array
from mrverify.certify.model import exact_expr
from mrverify.certify.record import claim
from mrverify.errors import ClaimStatus
from mrverify.exact import dot, from_sympy, inverse_pd, qs, shortest_decimal, to_sympy

__all__ = ["claim_constraint_sets", "WORDS", "SYMBOLS"]

WORDS = ("the design's sets meet the standing hypotheses of Theorem 1: X_d ⊆ X_c, "
         "S_x = {h_x >= 0} ⊆ X_c, and the initial state lies in S_x ∩ X_d")
SYMBOLS = "X_d ⊆ X_c,  S_x = {x : h_x(x) >= 0} ⊆ X_c,  x(0) ∈ S_x ∩ X_d"


def _fr(v: Any) -> Fraction:
    return from_sympy(sympy.nsimplify(v) if not isinstance(v, sympy.Basic) else v)


def _point_json(x: list, row: int) -> dict:
    return {"point": [qs(v) for v in x], "row": row}


def _point_beyond(P: QPoly, a: list, b: Fraction, n: int) -> list | None:
    """A rational point of P with a'x > b (an LP vertex, made exact), or None."""
    H, h = P.floats()
    af = np.array([float(v) for v in a])
    A_ub = np.vstack([H.reshape(P.m, n), af[None, :]]) if P.m else af[None, :]
    b_ub = np.concatenate([h, [float(b) + 1.0]]) if P.m else np.array([float(b) + 1.0])
    res = linprog(-af, A_ub=A_ub, b_ub=b_ub, bounds=[(None, None)] * n, method="highs")
    if res.status != 0:
        return None
    xf = np.asarray(res.x, float)
    cands = [[shortest_decimal(v) for v in xf]]
    rows = [list(r) for r in P.H] + [list(a)]
    rhs = list(P.b) + [b + 1]
    slack = A_ub @ xf - b_ub
    active = [i for i in np.argsort(np.abs(slack)) if abs(slack[i]) <= 1e-7 * (1 + abs(b_ub[i]))]
    keep: list[int] = []
    for i in active:
        trial = keep + [int(i)]
        if np.linalg.matrix_rank(A_ub[trial], tol=1e-10) == len(trial):
            keep = trial
        if len(keep) == n:
            break
    if len(keep) == n:
        M = sympy.Matrix([[to_sympy(v) for v in rows[i]] for i in keep])
        r = sympy.Matrix([to_sympy(rhs[i]) for i in keep])
        sol = M.LUsolve(r)
        cands.append([_fr(v) for v in sol])
    for x in cands:
        if P.contains(x) and dot(a, x) > b:
            return x
    return None


def _x_d_in_x_c(Xc: QPoly, Xd: QPoly, n: int) -> tuple[dict, str | None]:
    bounds = []
    fl = Xd.floats()
    for i, (a, b) in enumerate(zip(Xc.H, Xc.b, strict=True)):
        s = support_evidence(Xd, list(a), floats=fl) if Xd.m else None
        if s is not None and s.value <= b:
            bounds.append(bound_json(s, Xd.m))
            continue
        x = _point_beyond(Xd, list(a), b, n)
        if x is not None:
            return ({"status": ClaimStatus.FAILED, "bounds": [], "witness": _point_json(x, i)},
                    f"the point {[float(v) for v in x]} of X_d violates row {i} of X_c")
        return ({"status": ClaimStatus.INCONCLUSIVE, "bounds": [], "witness": None},
                f"X_d ⊆ X_c is not decided for row {i} of X_c")
    return {"status": ClaimStatus.PROVED, "bounds": bounds, "witness": None}, None


def _ellipsoid(h: sympy.Expr, xs: list) -> tuple[list, list, Fraction] | None:
    """``(P, m, r)`` with h = r - (x - m)' P (x - m) exactly, P positive definite; else None."""
    try:
        poly = sympy.Poly(h, *xs, domain="QQ")
    except sympy.PolynomialError:
        return None
    if poly.total_degree() != 2:
        return None
    n = len(xs)
    P = sympy.Matrix(n, n, lambda i, j: -sympy.diff(h, xs[i], xs[j]) / 2)
    Pinv_exact = inverse_pd([[from_sympy(P[i, j]) for j in range(n)] for i in range(n)])
    if Pinv_exact is None:          # P is not positive definite
        return None
    zero = dict.fromkeys(xs, 0)
    g0 = sympy.Matrix([sympy.diff(h, s).xreplace(zero) for s in xs])
    Pinv = sympy.Matrix([[to_sympy(v) for v in row] for row in Pinv_exact])
    m = Pinv * g0 / 2
    r = h.xreplace(zero) + (g0.T * Pinv * g0)[0, 0] / 4
    dev = sympy.Matrix(xs) - m
    if sympy.expand(h - r + (dev.T * P * dev)[0, 0]) != 0:
        return None
    return ([[_fr(Pinv[i, j]) for j in range(n)] for i in range(n)], [_fr(v) for v in m], _fr(r))


def _sqrt_below(x: Fraction, bits: int) -> Fraction:
    """A rational t <= sqrt(x) within 2^-bits (x >= 0)."""
    scale = 4 ** bits
    return Fraction(math.isqrt(math.floor(x * scale)), 2 ** bits)


def _h_value(h: sympy.Expr, xs: list, x: list) -> Fraction | None:
    v = sympy.simplify(h.xreplace({s: to_sympy(t) for s, t in zip(xs, x, strict=True)}))
    return from_sympy(v) if v.is_Rational else None


def _s_x_in_x_c(design: Any, Xc: QPoly, xs: list, n: int) -> tuple[dict, str | None]:
    h = None if design.h_x is None else sympy.expand(exact_expr(design.h_x))
    aff = getattr(design, "h_x_affine", None)
    if h is None:
        form = "all"
    elif aff is not None:
        form = "affine"
    else:
        form = "ellipsoid" if _ellipsoid(h, xs) is not None else "nonlinear"
    out: dict = {"form": form, "status": ClaimStatus.PROVED, "bounds": [], "witness": None}
    if not Xc.m:
        return out, None
    if form == "all":
        a, b = list(Xc.H[0]), Xc.b[0]
        aa = dot(a, a)
        x = [v * (b + 1) / aa for v in a]
        return ({**out, "status": ClaimStatus.FAILED, "witness": _point_json(x, 0)},
                "there is no h_x, so S_x = R^n, which is not inside X_c (row 0 of X_c is a bound)")
    if form == "affine":
        c, c0 = [Fraction(v) for v in aff[0]], Fraction(aff[1])
        cc = dot(c, c)
        for i, (a, b) in enumerate(zip(Xc.H, Xc.b, strict=True)):
            a = list(a)
            y = _multiple(a, [-v for v in c])
            if y is not None and y * c0 <= b:
                out["bounds"].append({"value": qs(y * c0), "multipliers": [qs(y)]})
                continue
            p0 = [-c0 * v / cc for v in c] if cc else [Fraction(0)] * n
            ca = dot(c, a)
            mu = max(Fraction(0), -ca / cc) if cc else Fraction(0)
            d = [ai + mu * ci for ai, ci in zip(a, c, strict=True)]
            ad = dot(a, d)
            if ad <= 0:          # a = y (-c) with y c0 > b: the boundary point itself is beyond
                x = p0 if dot(a, p0) > b else None
            else:
                t = max(Fraction(0), (b - dot(a, p0)) / ad) + 1
                x = [p + t * di for p, di in zip(p0, d, strict=True)]
            if x is None or dot(c, x) + c0 < 0 or dot(a, x) <= b:
                return ({**out, "status": ClaimStatus.INCONCLUSIVE, "bounds": []},
                        f"S_x ⊆ X_c is not decided for row {i} of X_c")
            return ({**out, "status": ClaimStatus.FAILED, "bounds": [], "witness": _point_json(x, i)},
                    f"S_x (a half-space) is not inside row {i} of X_c")
        return out, None
    if form == "ellipsoid":
        Pinv, m, r = _ellipsoid(h, xs)
        for i, (a, b) in enumerate(zip(Xc.H, Xc.b, strict=True)):
            a = list(a)
            Pa = [dot(row, a) for row in Pinv]
            s = dot(a, Pa)
            gap = b - dot(a, m)
            if r < 0 or s == 0 or (gap >= 0 and r * s <= gap * gap):
                continue
            for bits in (20, 40, 80, 160):
                t = _sqrt_below(r / s, bits)
                if dot(a, m) + t * s > b:
                    x = [mi + t * p for mi, p in zip(m, Pa, strict=True)]
                    hv = _h_value(h, xs, x)
                    if hv is not None and hv >= 0 and dot(a, x) > b:
                        return ({**out, "status": ClaimStatus.FAILED, "witness": _point_json(x, i)},
                                f"the ellipsoid S_x reaches beyond row {i} of X_c")
            return ({**out, "status": ClaimStatus.INCONCLUSIVE},
                    f"S_x ⊆ X_c is not decided for row {i} of X_c (the ellipsoid touches it)")
        return out, None
    return ({**out, "status": ClaimStatus.INCONCLUSIVE},
            "h_x is neither affine nor a concave quadratic: S_x ⊆ X_c is not decided")


def _multiple(a: list, u: list) -> Fraction | None:
    """y >= 0 with a = y u exactly, or None."""
    k = next((j for j, v in enumerate(u) if v != 0), None)
    if k is None:
        return Fraction(0) if not any(a) else None
    y = a[k] / u[k]
    if y < 0 or any(ai != y * ui for ai, ui in zip(a, u, strict=True)):
        return None
    return y


def _initial_state(design: Any, Xd: QPoly, xs: list, x0: list) -> tuple[dict, str | None]:
    for i, (a, b) in enumerate(zip(Xd.H, Xd.b, strict=True)):
        if dot(list(a), x0) > b:
            return ({"status": ClaimStatus.FAILED, "violates": {"set": "X_d", "row": i}},
                    f"the initial state violates row {i} of X_d")
    if design.h_x is not None:
        hv = _h_value(sympy.expand(exact_expr(design.h_x)), xs, x0)
        if hv is None:
            return ({"status": ClaimStatus.INCONCLUSIVE, "violates": None},
                    "h_x(x(0)) is not a rational number: its sign is not decided")
        if hv < 0:
            return ({"status": ClaimStatus.FAILED, "violates": {"set": "S_x", "row": 0}},
                    f"h_x(x(0)) = {float(hv):.6g} < 0: the initial state is outside S_x")
    return {"status": ClaimStatus.PROVED, "violates": None}, None


def claim_constraint_sets(ctx: Any) -> dict:
    """The ``constraint_sets`` claim of the design of ``ctx`` (see the module docstring)."""
    from mrverify.design.symbolic import make_symbols

    design = ctx.design
    n = design.n
    names = tuple(design.states)
    xs = list(make_symbols(design.states))
    Xc = halfspaces(design.X_c, design, "sets.X_c", names)
    Xd = halfspaces(design.X_d, design, "sets.X_d", names)
    x0 = [Fraction(v) for v in design_array(design, "simulation.initial_state", design.initial_state)]
    parts, notes = {}, {}
    parts["X_d_in_X_c"], notes["X_d_in_X_c"] = _x_d_in_x_c(Xc, Xd, n)
    parts["S_x_in_X_c"], notes["S_x_in_X_c"] = _s_x_in_x_c(design, Xc, xs, n)
    parts["initial_state"], notes["initial_state"] = _initial_state(design, Xd, xs, x0)
    statuses = [p["status"] for p in parts.values()]
    status = (ClaimStatus.FAILED if ClaimStatus.FAILED in statuses else
              ClaimStatus.PROVED if all(s == ClaimStatus.PROVED for s in statuses)
              else ClaimStatus.INCONCLUSIVE)
    said = "; ".join(f"{k}: {v}" for k, v in notes.items() if v)
    method = ("exact LP-duality bounds of X_c's rows over X_d and S_x (multipliers re-solved "
              "exactly on the active rows), the ellipsoid's support in rationals, exact "
              "evaluation of h_x(x(0))")
    if status == ClaimStatus.FAILED:
        method += "; refuted: " + said
    return claim("constraint_sets", words=WORDS, symbols=SYMBOLS, status=status, method=method,
                 evidence=parts, remaining=said if status == ClaimStatus.INCONCLUSIVE else None)
