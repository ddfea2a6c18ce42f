"""The terminal-set claims ``terminal_set_rpi`` and ``assumption_3`` (SPEC.md).

Proof form. X_F = {H x <= h} (stated). For each facet i, exact multipliers
``mu >= 0`` with ``H' mu = Ã' H_i`` (Ã the stated centre of A_K) and ``nu >= 0``
with ``G' nu = T_r' H_i`` give, for every A_K = Ã + Δ with |Δ| <= R,

    sup_{x ∈ X_F} H_i' A_K x + h(W, H_i) <= mu'h + Σ_j (Σ_l |H_il| R_lj) M_j + nu'g + H_i'p,

M the box of X_F. Refutation form (``width``): any nonempty RPI set S ⊆ C contains
{A_K^k x} ⊕ E_k, so its width along c is at least Σ_{j<k} width(A_K^j W, c); a
direction c where that exceeds the width of C proves that no terminal set exists.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np

from mrverify.certify.context import bound_json, box_json, shift_row
from mrverify.certify.duals import (
    QPoly,
    Support,
    _exact_on_active,
    _lp_dual,
    bound_with,
    box_radius,
    support_evidence,
)
from mrverify.certify.ellipsoid_support import EllipsoidSupport
from mrverify.certify.record import claim
from mrverify.certify.tube import _round_ball, uses_ellipsoid
from mrverify.errors import ClaimStatus
from mrverify.exact import ZERO, dot, dyadic, qs, row_times

__all__ = ["claim_assumption_3", "claim_terminal_set_rpi", "mode_refutation",
           "width_refutation"]

logger = logging.getLogger(__name__)

RPI_WORDS = ("the terminal set X_F is robust positive invariant for the tube dynamics, for "
             "every A_K in the stated enclosure")
RPI_SYMBOLS = "A_K X_F ⊕ Δ(S_e_bar) ⊆ X_F  for all A_K ∈ center ± radius"
A3_WORDS = ("Assumption 3 as the tube MPC's recursive feasibility uses it: X_F is robust "
            "positive invariant, X_F ⊆ X_d ∩ S_x and K X_F ⊆ V")
A3_SYMBOLS = "A_K X_F ⊕ W ⊆ X_F,  X_F ⊆ X_d ∩ S_x,  K X_F ⊆ V"
MAX_STEPS = 400


def _no_set_reason(ctx: Any) -> str:
    if ctx.sets is None:
        return f"the tube floor computed no sets: {ctx.sets_error}"
    return f"no terminal set was produced ({ctx.sets.terminal.status}): {ctx.sets.terminal.reason}"


def _sqrt_recip_down(s: Fraction, bits: int = 52) -> Fraction:
    """A dyadic ``r`` with ``0 <= r <= 1/sqrt(s)`` (``s > 0``) and about ``bits`` significant
    bits, from ``math.isqrt`` on scaled integers: r = isqrt(floor(4^B / s)) / 2^B."""
    B = bits + max(0, (s.numerator.bit_length() - s.denominator.bit_length()) // 2 + 1)
    return Fraction(math.isqrt(s.denominator * 4 ** B // s.numerator), 2 ** B)


def _ellipsoid_point(ctx: Any, es: EllipsoidSupport, d: list) -> list | None:
    """A rational point e of S_e ∩ S_e_bar near the maximiser of d'e over S_e, checked exactly.

    The maximiser over S_e is Q_e^{-1} d / sqrt(d' Q_e^{-1} d). Its direction v is rounded to
    dyadics, then scaled by r <= 1/sqrt(v' Q_e v), so e = r v has e' Q_e e <= 1 exactly; when S_e
    is not inside S_e_bar (a ``given`` S_e_bar may cut it), e is shrunk towards 0 into S_e_bar.
    """
    Q = ctx.Q_e
    v = [dyadic(float(dot(row, d)), 52) for row in es.Qinv]
    s = dot(v, [dot(row, v) for row in Q])
    if s <= 0:
        return None
    r = _sqrt_recip_down(s)
    e = [r * t for t in v]
    t = Fraction(1)
    for a, b in zip(ctx.S_bar.H, ctx.S_bar.b, strict=True):
        ae = dot(a, e)
        if b < 0:
            return None
        if ae > b:
            t = min(t, b / ae)
    if t < 1:
        t = Fraction(math.floor(t * 2 ** 52), 2 ** 52)
        e = [t * x for x in e]
    if dot(e, [dot(row, e) for row in Q]) > 1 or not ctx.S_bar.contains(e):
        return None
    return e


def _box_point(ctx: Any, es: EllipsoidSupport, d: list) -> list | None:
    """The corner of the tight bounding box B* = {|e_i| <= sqrt((Q_e^-1)_ii)} of S_e that
    maximises d'e, rounded inwards (e_i^2 <= (Q_e^-1)_ii exactly; also inside S_e_bar)."""
    half = [_sqrt_down(es.Qinv[i][i]) for i in range(len(d))]
    e = [h if v > 0 else -h if v < 0 else ZERO for h, v in zip(half, d, strict=True)]
    if any(x * x > es.Qinv[i][i] for i, x in enumerate(e)) or not ctx.S_bar.contains(e):
        return None
    return e


def _sqrt_down(s: Fraction, bits: int = 52) -> Fraction:
    """A dyadic ``r`` with ``0 <= r <= sqrt(s)`` (``s >= 0``) and about ``bits`` significant bits:
    r = isqrt(floor(4^B s)) / 2^B."""
    if s <= 0:
        return ZERO
    B = bits + max(0, (s.denominator.bit_length() - s.numerator.bit_length()) // 2 + 1)
    return Fraction(math.isqrt(s.numerator * 4 ** B // s.denominator), 2 ** B)


def _vertex_points(ctx: Any, d: list) -> tuple[list, list] | None:
    """Rational points of S_e_bar (checked exactly) maximising / minimising d'e (nearly)."""
    V = ctx.S_vertices
    if V is None or len(V) == 0:
        return None
    df = np.array([float(v) for v in d])
    out = []
    for idx in (int(np.argmax(V @ df)), int(np.argmin(V @ df))):
        for shrink in (0.0, 1e-12, 1e-9, 1e-6):
            e = [dyadic(float(v) * (1.0 - shrink), 52) for v in V[idx]]
            if ctx.S_bar.contains(e):
                out.append(e)
                break
        else:
            return None
    return out[0], out[1]


def _points(ctx: Any, es: EllipsoidSupport | None, d: list) -> tuple[list, list] | None:
    """Points e+, e- nearly maximising / minimising d'e over the set the refutations take their
    points in (SPEC.md, "Refutations"), each checked exactly: S_e_bar itself for
    ``S_e_outer.kind = "given"`` (the design's own rows); the tight bounding box of S_e for
    ``box``; S_e = {e' Q_e e <= 1} for ``polytope`` and ``exact``. Every design-meant S_e_bar
    contains that set, whatever rows the certificate states."""
    kind = ctx.design.S_e_outer.kind
    if kind == "given":
        return _vertex_points(ctx, d)
    if es is None:
        return None
    one = _box_point if kind == "box" else _ellipsoid_point
    ep = one(ctx, es, d)
    em = one(ctx, es, [-v for v in d])
    if ep is None or em is None:
        return None
    return ep, em


def _gain_is_stated(ctx: Any) -> bool:
    """K is a design choice computed in floats (``planner.K.lqr``): ``data.K`` is stated."""
    return "planner.K.gain" not in (getattr(ctx.design, "exact", None) or {})


def width_refutation(ctx: Any) -> dict | None:
    """A ``width`` refutation (SPEC.md) for some row of C or unstable left eigenvector."""
    C = ctx.C
    if C.m == 0:
        return None
    es = None if ctx.Q_e is None else EllipsoidSupport(ctx.Q_e)
    cands = [list(r) for r in C.H]
    if ctx.sets is not None:
        for m in ctx.sets.terminal.modes:
            left = np.real(np.asarray(m["left"]))
            if abs(complex(m["eigenvalue"]).imag) < 1e-12 and np.any(left):
                cands.insert(0, [dyadic(float(v), 40) for v in left / np.max(np.abs(left))])
    floats = C.floats()
    AK, Tr = ctx.model.A_K, ctx.model.reset_T
    absTr = [[abs(v) for v in row] for row in Tr]
    for c in cands:
        hi = support_evidence(C, c, floats=floats)
        lo = support_evidence(C, [-v for v in c], floats=floats)
        if hi is None or lo is None:
            continue
        width = hi.value + lo.value
        mid, rad, acc = list(c), [ZERO] * len(c), Fraction(0)
        plus, minus = [], []
        for k in range(1, MAX_STEPS + 1):
            dm, dr = row_times(mid, Tr), row_times(rad, absTr)
            pts = _points(ctx, es, dm)
            if pts is None:
                break
            ep, em = pts
            diff = [a - b for a, b in zip(ep, em, strict=True)]
            acc += dot(dm, diff) - dot(dr, [abs(v) for v in diff])
            plus.append(ep)
            minus.append(em)
            if acc > width:
                return {"kind": "width", "c": [qs(v) for v in c], "k": k,
                        "C_upper": bound_json(hi, C.m), "C_lower": bound_json(lo, C.m),
                        "e_plus": [[qs(v) for v in e] for e in plus],
                        "e_minus": [[qs(v) for v in e] for e in minus]}
            mid, rad = _round_ball(*AK.row_image(mid, rad))
    return None


def mode_refutation(ctx: Any) -> dict | None:
    """A ``mode`` refutation (SPEC.md): a real eigenvalue λ >= 1 of A_K whose left eigenvector
    l is bounded by C and excited by W: l'T_r (w+ - w-) > 2 η, η = Σ_j |ε_j| M_j,
    ε = A_K'l - λ l over the whole enclosure, M the box of C (every entry needed)."""
    if ctx.sets is None:
        return None
    es = None if ctx.Q_e is None else EllipsoidSupport(ctx.Q_e)
    C = ctx.C
    box, box_ev = box_radius(C)
    if any(b is None for b in box):
        return None
    AKc, R, Tr = ctx.model.A_K.centre, ctx.model.A_K.radius, ctx.model.reset_T
    for m in ctx.sets.terminal.modes:
        lam_f = complex(m["eigenvalue"])
        if abs(lam_f.imag) > 1e-12 or lam_f.real < 1 - 1e-9:
            continue
        left = np.real(np.asarray(m["left"], dtype=float))
        if not np.any(left):
            continue
        lam = max(Fraction(1), dyadic(lam_f.real, 52))
        l_ = [dyadic(float(v), 40) for v in left / np.max(np.abs(left))]
        mid = [a - lam * b for a, b in zip(row_times(l_, AKc), l_, strict=True)]
        rad = row_times([abs(v) for v in l_], R)
        eta = sum(((abs(a) + r) * M for a, r, M in zip(mid, rad, box, strict=True)), ZERO)
        d = row_times(l_, Tr)
        pts = _points(ctx, es, d)
        if pts is None:
            continue
        wp, wm = pts
        if dot(d, [a - b for a, b in zip(wp, wm, strict=True)]) > 2 * eta:
            return {"kind": "mode", "l": [qs(v) for v in l_], "lambda": qs(lam),
                    "C_box": box_json(box_ev, C.m), "w_plus": [qs(v) for v in wp],
                    "w_minus": [qs(v) for v in wm]}
    return None


def _corrector(XF: QPoly, box_ev: list):
    """``fix(delta)``: multipliers ``y >= 0`` with ``H' y = delta`` exactly, or None.

    Each coordinate ``delta_k e_k`` is taken by a row ``±e_k`` of X_F when it has one (a unit
    multiplier), else by the exact multipliers of the box of X_F along ``±e_k``; so a
    direction known up to a small exact residual ``delta`` gets exact multipliers whose
    extra value ``y' h`` is at most ``Σ_k |delta_k| M_k``.
    """
    n = XF.n
    unit: dict[tuple[int, int], dict] = {}
    for i, r in enumerate(XF.H):
        nz = [k for k, v in enumerate(r) if v]
        if len(nz) == 1 and abs(r[nz[0]]) == 1:
            unit.setdefault((nz[0], 1 if r[nz[0]] > 0 else -1), {i: Fraction(1)})
    for k, ev in enumerate(box_ev):
        if ev is not None:
            unit.setdefault((k, 1), ev[0].y)
            unit.setdefault((k, -1), ev[1].y)

    def fix(delta: list) -> dict | None:
        y: dict[int, Fraction] = {}
        for k in range(n):
            if delta[k]:
                u = unit.get((k, 1 if delta[k] > 0 else -1))
                if u is None:
                    return None
                for i, v in u.items():
                    y[i] = y.get(i, ZERO) + abs(delta[k]) * v
        return y
    return fix


@dataclass(frozen=True)
class Corrected(Support):
    """Multipliers that include the exact correction of a residual (:func:`_with_correction`)."""


def _with_correction(XF: QPoly, y: dict, d: list, fix) -> Support | None:
    """``y`` plus the exact correction of its residual ``d - H'y`` (None if none exists)."""
    if any(v < 0 for v in y.values()):
        return None
    Hy = row_times([y.get(i, ZERO) for i in range(XF.m)], XF.H)
    extra = fix([a - b for a, b in zip(d, Hy, strict=True)])
    if extra is None:
        return None
    total = dict(y)
    for i, v in extra.items():
        total[i] = total.get(i, ZERO) + v
    total = {i: v for i, v in total.items() if v}
    val = bound_with(XF, total, d, [ZERO] * XF.n, [None] * XF.n)     # None unless exact
    return None if val is None else Corrected(val, total)


#: A multiplier whose ``p/q`` text is longer than this is used only when nothing shorter works.
SHORT_DIGITS = 100


def _length(s: Support) -> int:
    return max(len(qs(v)) for v in (s.value, *s.y.values()))


def _short(s: Support) -> bool:
    return _length(s) <= SHORT_DIGITS


def _shortest(found) -> Support | None:
    """The first of ``found`` that is short, else the shortest of them (None if none)."""
    best = None
    for s in found:
        if _short(s):
            return s
        if best is None or _length(s) < _length(best):
            best = s
    return best


def _multipliers(XF: QPoly, d: list, succ: int | None, fl: tuple, fix):
    """Exact ``mu >= 0`` with ``H' mu = d`` (for a facet ``d = Ã' H_i``), short ones first: LP
    duals re-solved exactly on their active rows (tight) when their numbers are short; the
    successor row ``succ = shift_row(H_i, Ã)`` with the correction of its rounding; LP duals
    rounded to dyadics with the correction of their residual; the exact re-solve however
    long (a Cramer quotient). Yields each one found (a :class:`Support`); the caller takes the
    first short one that proves the facet, else the shortest (:func:`_shortest`)."""
    yf = _float_duals(fl, d)              # one LP: support_evidence's, without its second solve
    ex = None
    if yf is not None:
        ye = _exact_on_active(XF, yf, d)
        val = None if ye is None else bound_with(XF, ye, d, [ZERO] * XF.n, [None] * XF.n)
        ex = None if val is None else Support(val, ye)
    if ex is not None and _short(ex):
        yield ex
    if succ is not None:
        got = _with_correction(XF, {succ: Fraction(1)}, d, fix)
        if got is not None:
            yield got
    if yf is not None:
        y = {int(i): dyadic(float(yf[i]), 40) for i in np.flatnonzero(yf > 0)}
        got = _with_correction(XF, {i: v for i, v in y.items() if v}, d, fix)
        if got is not None:
            yield got
    if ex is not None and not _short(ex):
        yield ex


def _float_duals(fl: tuple, d: list) -> np.ndarray | None:
    """HiGHS's dual multipliers of max d'x over the float rows (as :func:`support_evidence`)."""
    if not any(d):
        return np.zeros(fl[0].shape[0])
    return _lp_dual(fl[0], fl[1], np.array([float(v) for v in d]))


#: What the method says when some facets' multipliers carry a correction.
CORRECTED = ("; for {} facets, where those are long, the shifted row's unit multiplier or "
             "dyadic duals plus the exact correction of the residual through the rows ±e_k or "
             "the box of the set")


def _facet_evidence(ctx: Any, XF: QPoly, box: list, box_ev: list) -> tuple[list, list | None, int]:
    """(mu, nu) per facet, the list of facets whose inequality could not be shown (or None),
    and how many facets' multipliers carry a correction (:class:`Corrected`)."""
    AKc, R = ctx.model.A_K.centre, ctx.model.A_K.radius
    Tr, p = ctx.model.reset_T, ctx.model.reset_p
    fl, gl = XF.floats(), ctx.S_bar.floats()
    es = EllipsoidSupport(ctx.Q_e) if uses_ellipsoid(ctx) else None
    index = {tuple(r): i for i, r in enumerate(XF.H)}
    fix = _corrector(XF, box_ev)
    fix_g = _corrector(ctx.S_bar, ctx.S_box_ev)
    facets, bad, corrected = [], [], 0
    for i, (Hi, hi) in enumerate(zip(XF.H, XF.b, strict=True)):
        if es is not None:     # h(T_r S_e, H_i) <= w, exactly: W is the ellipsoid itself
            nus = [_Stated(es.exact(row_times(Hi, Tr)))]
        else:                  # the first found (shortest), then the least
            nus = list(_multipliers(ctx.S_bar, row_times(Hi, Tr), None, gl, fix_g))
            nus = nus[:1] + [min(nus, key=lambda s: s.value)] if nus else []
        coef = row_times([abs(v) for v in Hi], R)
        if not nus or any(cj and box[j] is None for j, cj in enumerate(coef)):
            bad.append(i)
            continue
        pert = sum((cj * box[j] for j, cj in enumerate(coef) if cj), ZERO)
        d = row_times(Hi, AKc)
        succ = index.get(tuple(shift_row(Hi, AKc)))
        mu = None
        for nu in nus:
            rest = pert + nu.value + dot(Hi, p)
            mu = _shortest(m for m in _multipliers(XF, d, succ, fl, fix) if m.value + rest <= hi)
            if mu is not None:
                break
        if mu is None:
            bad.append(i)
            continue
        entry = {"mu": [qs(mu.y.get(r, ZERO)) for r in range(XF.m)]}
        corrected += isinstance(mu, Corrected) or isinstance(nu, Corrected)
        if es is not None:
            entry["w"] = qs(nu.value)
        else:
            entry["nu"] = [qs(nu.y.get(r, ZERO)) for r in range(ctx.S_bar.m)]
        facets.append(entry)
    return facets, (bad or None), corrected


class _Stated:
    """A stated bound of h(T_r S_e, H_i) (the ellipsoid form has no multipliers)."""

    def __init__(self, value: Fraction):
        self.value = value


def claim_terminal_set_rpi(ctx: Any) -> dict:
    kw = {"words": RPI_WORDS, "symbols": RPI_SYMBOLS, "depends_on": []}
    XF = ctx.X_F
    if XF is None and _gain_is_stated(ctx):
        return claim("terminal_set_rpi", status=ClaimStatus.INCONCLUSIVE, method="none", **kw,
                     remaining=_no_set_reason(ctx) + "; no refutation is attempted: K is the "
                               "LQR gain computed in floating point (data.K is stated), and "
                               "a refutation for the stated K refutes nothing of the design")
    if XF is None:
        ref = width_refutation(ctx) if ctx.sets is not None else None
        if ref is not None:
            return claim("terminal_set_rpi", status=ClaimStatus.FAILED, evidence={"refutation": ref},
                         method=f"width refutation along c after k = {ref['k']} steps: the tube "
                                "E_k is wider than C = X ∩ {x : K x ∈ V}, so no nonempty RPI "
                                "set lies in C", **kw)
        ref = mode_refutation(ctx)
        if ref is not None:
            return claim("terminal_set_rpi", status=ClaimStatus.FAILED, evidence={"refutation": ref},
                         method=f"mode refutation: A_K has the eigenvalue {ref['lambda']} >= 1 "
                                "whose left eigenvector C bounds and W excites, so no nonempty "
                                "RPI set lies in C", **kw)
        return claim("terminal_set_rpi", status=ClaimStatus.INCONCLUSIVE, method="none", **kw,
                     remaining=_no_set_reason(ctx) + "; neither an invariant set nor a "
                               "refutation (with its points in S_e = {e : e' Q_e e <= 1}) was "
                               "found" + ("" if ctx.Q_e is not None else
                                          "; S_e is given by an expression, so none is tried"))
    box, box_ev = box_radius(XF)
    facets, bad, corrected = _facet_evidence(ctx, XF, box, box_ev)
    if bad:
        return claim("terminal_set_rpi", status=ClaimStatus.INCONCLUSIVE, method="exact LP duality", **kw,
                     remaining=f"the invariance inequality of facets {bad[:10]} of X_F could "
                               "not be shown with exact multipliers on the stated enclosure")
    ev = {"X_F_box": box_json(box_ev, XF.m), "facets": facets}
    if uses_ellipsoid(ctx):
        ev["Q_e_inverse"] = [[qs(v) for v in r] for r in EllipsoidSupport(ctx.Q_e).Qinv]
    return claim("terminal_set_rpi", status=ClaimStatus.PROVED, evidence=ev, **kw,
                 method="exact LP-duality multipliers per facet (HiGHS duals re-solved exactly "
                        "on their active rows" + (CORRECTED.format(corrected) if corrected else "")
                        + "); the enclosure radius charged to the box of X_F")


def claim_assumption_3(ctx: Any, rpi: dict) -> dict:
    kw = {"words": A3_WORDS, "symbols": A3_SYMBOLS, "depends_on": ["terminal_set_rpi"],
          "trusted": []}
    XF = ctx.X_F
    if XF is None:
        ref = rpi["evidence"].get("refutation")
        if rpi["status"] == ClaimStatus.FAILED and ref is not None:
            return claim("assumption_3", status=ClaimStatus.FAILED, evidence={"refutation": ref}, **kw,
                         method="the refutation of terminal_set_rpi: no RPI set lies in C")
        return claim("assumption_3", status=ClaimStatus.INCONCLUSIVE, method="none", **kw,
                     remaining=_no_set_reason(ctx))
    fl = XF.floats()
    fix = _corrector(XF, box_radius(XF)[1])
    xs, vs = [], []
    for rows, rhs, dirs, out in ((ctx.X.H, ctx.X.b, None, xs),
                                 (ctx.V.H, ctx.V.b, True, vs)):
        for i, (a, b) in enumerate(zip(rows, rhs, strict=True)):
            c = ctx.input_direction(i) if dirs else list(a)
            s = _shortest(s for s in _multipliers(XF, c, None, fl, fix) if s.value <= b)
            if s is None:
                which = "V" if dirs else "X"
                return claim("assumption_3", status=ClaimStatus.INCONCLUSIVE, method="exact LP duality",
                             **kw, remaining=f"X_F ⊆ C could not be shown for row {i} of {which}")
            out.append(bound_json(s, XF.m))
    status = (ClaimStatus.PROVED if rpi["status"] == ClaimStatus.PROVED
              else ClaimStatus.INCONCLUSIVE)
    return claim("assumption_3", status=status, evidence={"X": xs, "V": vs}, **kw,
                 method="exact LP-duality bounds of the rows of X and of V K over X_F",
                 remaining=None if status == ClaimStatus.PROVED else "terminal_set_rpi is not proved")
