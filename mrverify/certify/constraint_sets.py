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


#: Equal pieces of the planner period over which the reach is enclosed (the checker uses its own).
_REACH_PIECES = 128
#: Relative margin (of D's width) the generator leaves before it states ``x_in_D.holds``, so
#: that the checker's own enclosure (other arithmetic) does not land on the other side.
_REACH_SLACK = Fraction(1, 10**6)


def _row_box(P: Any, n: int) -> list | None:
    """``[(lo_i, hi_i)]`` from P's rows that are ±e_i (a box containing P), or None."""
    box: list = [[None, None] for _ in range(n)]
    for row, rhs in zip(P.H, P.b, strict=True):
        idx = [j for j in range(n) if row[j] != 0]
        if len(idx) == 1 and row[idx[0]] in (1, -1):
            j = idx[0]
            if row[j] == 1:
                box[j][1] = rhs if box[j][1] is None else min(box[j][1], rhs)
            else:
                box[j][0] = -rhs if box[j][0] is None else max(box[j][0], -rhs)
    if any(lo is None or hi is None or lo > hi for lo, hi in box):
        return None
    return box


def _x_in_d(ctx: Any) -> dict:
    """Does one planner period's reach e^{As} X ⊕ Γ(s) V ⊕ S_e, s in [0, T], lie strictly in D?

    From x(t_k) in X (the planner's rows at k = 0), v in V held, x_bar(t_k) = x(t_k) (an
    identity reset) and e in S_e (an ellipsoid), x(t) stays in that reach until it first
    leaves D; a reach strictly inside D leaves no first exit, so Theorem 1 keeps x in D.
    Enclosed by interval products in arb over :data:`_REACH_PIECES` pieces of [0, T].
    """
    from flint import arb_mat

    from mrverify.exact import arb_hull, to_arb

    design, model = ctx.design, ctx.model
    n, d = design.n, len(design.inputs)
    if any(model.reset_T[i][j] != (1 if i == j else 0) for i in range(n) for j in range(n)) \
            or any(p != 0 for p in model.reset_p):
        return {"holds": False, "reason": "the reset is not the identity"}
    if ctx.Q_e is None:
        return {"holds": False, "reason": "S_e is not an ellipsoid"}
    xb, vb = _row_box(ctx.X, n), _row_box(ctx.V, d)
    if xb is None or vb is None:
        return {"holds": False, "reason": "X or V is not bounded by ±e_i rows along every coordinate"}
    Qi = inverse_pd([[Fraction(v) for v in row] for row in ctx.Q_e])
    if Qi is None:
        return {"holds": False, "reason": "Q_e is not positive definite"}
    lo = [Fraction(v) for v in design_array(design, "verification.domain.lower", design.domain_lower)]
    hi = [Fraction(v) for v in design_array(design, "verification.domain.upper", design.domain_upper)]
    M = arb_mat(n + d, n + d)          # [[A, B], [0, 0]]: exp(M s) = [[e^{As}, Γ(s)], [0, I]]
    for i in range(n):
        for j in range(n):
            M[i, j] = to_arb(Fraction(model.A[i][j]))
        for j in range(d):
            M[i, n + j] = to_arb(Fraction(model.B[i][j]))
    boxes = [arb_hull(a, b) for a, b in xb] + [arb_hull(a, b) for a, b in vb]
    T = Fraction(model.T)
    for k in range(_REACH_PIECES):
        E = (M * arb_hull(T * k / _REACH_PIECES, T * (k + 1) / _REACH_PIECES)).exp()
        for i in range(n):
            w = to_arb(Qi[i][i]).sqrt()
            reach = sum((E[i, j] * boxes[j] for j in range(n + d)), to_arb(Fraction(0))) + w.union(-w)
            slack = to_arb((hi[i] - lo[i]) * _REACH_SLACK)
            if not (reach + slack < to_arb(hi[i]) and reach - slack > to_arb(lo[i])):
                return {"holds": False, "reason": f"one planner period's reach along {design.states[i]} "
                                                  "is not proved strictly inside D"}
    return {"holds": True, "reason": ("e^(As) X + Γ(s) V + S_e lies strictly inside D for every s in "
                                      f"[0, T] ({_REACH_PIECES} pieces, arb interval products)")}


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
    parts["x_in_D"] = _x_in_d(ctx)          # informative for the status; it decides a trusted item
    status = (ClaimStatus.FAILED if ClaimStatus.FAILED in statuses else
              ClaimStatus.PROVED if all(s == ClaimStatus.PROVED for s in statuses)
              else ClaimStatus.INCONCLUSIVE)
    said = "; ".join(f"{k}: {v}" for k, v in notes.items() if v)
    method = ("exact LP-duality bounds of X_c's rows over X_d and S_x (multipliers re-solved "
              "exactly on the active rows), the ellipsoid's support in rationals, exact "
              "evaluation of h_x(x(0))")
    if parts["x_in_D"]["holds"]:
        method += ("; one planner period's reach from X under V, plus S_e, encloses strictly inside "
                   "D (arb), so the closed loop keeps x in D")
    if status == ClaimStatus.FAILED:
        method += "; refuted: " + said
    return claim("constraint_sets", words=WORDS, symbols=SYMBOLS, status=status, method=method,
                 evidence=parts, remaining=said if status == ClaimStatus.INCONCLUSIVE else None)
