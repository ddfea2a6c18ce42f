"""The ``tube`` claim: stated supports s_k(c) >= h(E_k, c) for every tightening row c.

``h(E_k, c) = Σ_{j<k} h(W, (A_K^j)' c)`` with ``W = T_r S_e_bar + p``, so
``h(W, a) = h(S_e_bar, T_r' a) + a' p``. For every ``A_K`` in the stated ball the
direction ``d_j = T_r' (A_K^j)' c`` lies in an exact rational ball ``m_j ± r_j``;
with multipliers ``λ_j >= 0`` (LP duals rounded to short dyadics) weak duality
and the box ``M`` of S_e_bar give

    h(S_e_bar, d_j) <= λ_j' g + Σ_i (|m_j - G'λ_j|_i + r_j,i) M_i,

and the stated ``s_k`` is the exact sum rounded up to 12 significant digits.
"""

from __future__ import annotations

import logging
from fractions import Fraction
from typing import Any

import numpy as np

from mrverify.certify.context import box_json
from mrverify.certify.duals import bound_with
from mrverify.certify.ellipsoid_support import EllipsoidSupport
from mrverify.certify.record import claim
from mrverify.errors import ClaimStatus
from mrverify.exact import ZERO, dot, dyadic, qs, row_times, up, up_bits

__all__ = ["claim_tube", "tube_rows", "uses_ellipsoid"]

logger = logging.getLogger(__name__)

WORDS = ("for every row c used to tighten the MPC constraints, the stated support s_k(c) is an "
         "upper bound of the support of the tube E_k along c, k = 0..N, for the true A_K")
SYMBOLS = "s_k(c) >= h(E_k, c) = Σ_{j<k} h(Δ(S_e_bar), (A_K^j)' c),  E_0 = {0}, E_{k+1} = A_K E_k ⊕ W"


def tube_rows(ctx: Any) -> list[tuple[dict, list]]:
    """The rows to tighten, in SPEC order: X rows, V rows (as K' a), X_F rows."""
    rows = [({"set": "X", "row": i}, list(a)) for i, a in enumerate(ctx.X.H)]
    rows += [({"set": "V", "row": i}, ctx.input_direction(i)) for i in range(ctx.V.m)]
    if ctx.X_F is not None:
        rows += [({"set": "X_F", "row": i}, list(a)) for i, a in enumerate(ctx.X_F.H)]
    return rows


def _round_ball(mid: list, rad: list, bits: int = 60) -> tuple[list, list]:
    """Shorten the centre to ``bits``-bit dyadics, moving the difference into the radius,
    and round the radius up to 53-bit dyadics: the ball only grows, and no number the
    iteration carries gains digits from one step to the next."""
    m2 = [dyadic(float(v), bits) if v else ZERO for v in mid]
    return m2, [up_bits(r + abs(a - b)) for r, a, b in zip(rad, mid, m2, strict=True)]


def _lp_duals(G: np.ndarray, g: np.ndarray, D: np.ndarray) -> np.ndarray:
    """Float dual multipliers of max d'e s.t. G e <= g for each row d of D (box: closed form)."""
    from scipy.optimize import linprog

    Y = np.zeros((D.shape[0], G.shape[0]))
    box = _box_rows(G)
    if box is not None:             # max d'e over l <= e <= u: y = d_i^+ on +e_i, d_i^- on -e_i
        plus, minus = box
        Y[:, plus] = np.maximum(D, 0.0)
        Y[:, minus] = np.maximum(-D, 0.0)
        return Y
    for k, d in enumerate(D):
        if not np.any(d):
            continue
        res = linprog(-d, A_ub=G, b_ub=g, bounds=[(None, None)] * G.shape[1], method="highs")
        if res.status == 0:
            Y[k] = np.maximum(-np.asarray(res.ineqlin.marginals, dtype=float), 0.0)
    return Y


def _box_rows(G: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """For G the rows +e_i and -e_i of a box (once each, any order): the indices of +e_i and of
    -e_i, i = 0..n-1; else None."""
    m, n = G.shape
    if m != 2 * n:
        return None
    plus, minus = np.full(n, -1), np.full(n, -1)
    for r, row in enumerate(G):
        nz = np.flatnonzero(row)
        if len(nz) != 1 or abs(row[nz[0]]) != 1.0:
            return None
        which = plus if row[nz[0]] > 0 else minus
        if which[nz[0]] >= 0:
            return None
        which[nz[0]] = r
    return plus, minus


def direction_supports(ctx: Any, c: list) -> tuple[list, list] | None:
    """Per-step upper bounds u_j (j < N) of h(W, (A_K^j)'c) and the multipliers used."""
    N, AK, Tr, p = ctx.N, ctx.model.A_K, ctx.model.reset_T, ctx.model.reset_p
    G, box = ctx.S_bar, ctx.S_box
    if any(b is None for b in box):
        return None
    Gf, gf = G.floats()
    mids, rads = [], []
    mid, rad = list(c), [ZERO] * len(c)
    for _ in range(N):
        mids.append(mid)
        rads.append(rad)
        mid, rad = _round_ball(*AK.row_image(mid, rad))
    D = [(row_times(m, Tr), row_times(r, [[abs(v) for v in row] for row in Tr]))
         for m, r in zip(mids, rads, strict=True)]
    Y = _lp_duals(Gf, gf, np.array([[float(v) for v in dm] for dm, _ in D]).reshape(N, -1))
    us, lams = [], []
    for (dm, dr), (m, r), yf in zip(D, zip(mids, rads, strict=True), Y, strict=True):
        lam = {int(i): dyadic(float(yf[i]), 40) for i in np.flatnonzero(yf > 0)}
        val = bound_with(G, lam, dm, dr, box)
        val += dot(m, p) + dot(r, [abs(v) for v in p])
        us.append(val)
        lams.append([lam.get(i, ZERO) for i in range(G.m)])
    return us, lams


def claim_tube(ctx: Any) -> tuple[dict, dict]:
    """The claim and the stated supports ``{(set, row): [s_0..s_N]}`` the MPC claim uses."""
    base = {"words": WORDS, "symbols": SYMBOLS, "depends_on": []}   # E_k uses the stated S_e_bar
    if ctx.sets is None:
        return claim("tube", status=ClaimStatus.INCONCLUSIVE, method="none", trusted=[], **base,
                     remaining=f"the tube floor cannot tighten this design: {ctx.sets_error}"), {}
    if uses_ellipsoid(ctx):
        return _claim_tube_ellipsoid(ctx, base)
    if any(b is None for b in ctx.S_box):
        return claim("tube", status=ClaimStatus.INCONCLUSIVE, method="none", trusted=[], **base,
                     remaining="S_e_bar is unbounded, so the tube is unbounded"), {}
    directions, supports = [], {}
    for source, c in tube_rows(ctx):
        got = direction_supports(ctx, c)
        us, lams = got
        total, s = Fraction(0), [Fraction(0)]
        for u in us:
            total += u
            s.append(up(total) if total > 0 else total)
        supports[(source["set"], source["row"])] = s
        directions.append({"source": source, "c": [qs(v) for v in c],
                           "support": [qs(v) for v in s],
                           "multipliers": [[qs(v) for v in lam] for lam in lams]})
    ev = {"S_e_outer_box": box_json(ctx.S_box_ev, ctx.S_bar.m), "directions": directions}
    return claim("tube", status=ClaimStatus.PROVED, evidence=ev, trusted=_trusted(ctx, supports), **base,
                 method="exact ball arithmetic on the stated enclosure of A_K; LP duals "
                        "(HiGHS) rounded to dyadic rationals, residuals charged to the box of "
                        "S_e_bar; sums rounded up" + _gap_note(ctx, supports)), supports


def uses_ellipsoid(ctx: Any) -> bool:
    """``S_e_outer.kind = "exact"``: W = T_r S_e + p, the ellipsoid itself (SPEC.md, ``tube``)."""
    return ctx.design.S_e_outer.kind == "exact" and ctx.Q_e is not None


def _claim_tube_ellipsoid(ctx: Any, base: dict) -> tuple[dict, dict]:
    """The ``ellipsoid`` form: u_j >= sqrt(d_j' Q_e^{-1} d_j) for d_j = T_r' (A_K^j)' c over
    the enclosure, s_k = Σ_{j<k} (u_j + c' A_K^j p) rounded up."""
    es = EllipsoidSupport(ctx.Q_e)
    N, AK, Tr, p = ctx.N, ctx.model.A_K, ctx.model.reset_T, ctx.model.reset_p
    absTr = [[abs(v) for v in row] for row in Tr]
    directions, supports = [], {}
    for source, c in tube_rows(ctx):
        mid, rad = list(c), [ZERO] * len(c)
        total, s, us = Fraction(0), [Fraction(0)], []
        for _ in range(N):
            u = es.ball(row_times(mid, Tr), row_times(rad, absTr))
            us.append(u)
            total += u + dot(mid, p) + dot(rad, [abs(v) for v in p])
            s.append(up(total) if total > 0 else total)
            mid, rad = _round_ball(*AK.row_image(mid, rad))
        supports[(source["set"], source["row"])] = s
        directions.append({"source": source, "c": [qs(v) for v in c],
                           "support": [qs(v) for v in s],
                           "ellipsoid_support": [qs(v) for v in us]})
    ev = {"Q_e_inverse": [[qs(v) for v in r] for r in es.Qinv], "directions": directions}
    base = {**base, "symbols": SYMBOLS.replace("Δ(S_e_bar)", "Δ(S_e)")}   # W = T_r S_e + p
    return claim("tube", status=ClaimStatus.PROVED, evidence=ev, trusted=_trusted(ctx, supports), **base,
                 method="S_e_outer.kind = \"exact\": the ellipsoid's support, exact rational "
                        "square-root bounds on the stated enclosure of A_K (triangle "
                        "inequality for its radius); sums rounded up" + _gap_note(ctx, supports)), supports


#: What a proved tube takes on trust (the measured gap to the floor's floats is in ``method``).
PLANNER_ENFORCES = ("the planner enforces the stated tightened constraints a'x_k <= b - s_k(a) and "
                    "a'(v_k + K x_k) <= b - s_k(K'a)")


def _trusted(ctx: Any, supports: dict) -> list:
    """The side condition that the planner enforces the stated constraints."""
    return [PLANNER_ENFORCES]


def _gap_note(ctx: Any, supports: dict) -> str:
    """The measured gap between the stated supports and the tube floor's floating-point ones."""
    gap = _floor_gap(ctx, supports)
    return ("" if gap is None else
            f"; the tube floor's floating-point supports the planner uses differ from the "
            f"stated ones by at most {gap:.1e} (absolute)")


def _floor_gap(ctx: Any, supports: dict) -> float | None:
    if ctx.sets is None or not supports:
        return None
    hx = np.asarray(ctx.sets.state_support, float)
    hv = np.asarray(ctx.sets.input_support, float)
    if hx.shape != (ctx.N + 1, ctx.X.m) or hv.shape != (ctx.N + 1, ctx.V.m):
        return None
    gaps = [abs(float(supports[("X", i)][k]) - hx[k, i]) for i in range(ctx.X.m)
            for k in range(ctx.N + 1)]
    gaps += [abs(float(supports[("V", i)][k]) - hv[k, i]) for i in range(ctx.V.m)
             for k in range(ctx.N + 1)]
    return max(gaps, default=0.0)
