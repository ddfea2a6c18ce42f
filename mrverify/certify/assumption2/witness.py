"""Counterexamples to Assumption 2 that interval arithmetic proves (one input).

* ``point``: a rational ``z`` in the box with ``h_e(z) >= 0`` (and ``h_x(z) >= 0``)
  at which no u in U satisfies the rows: a row with ``a = 0`` exactly and
  ``psi < 0``, or a lower bound on u (``u >= -psi/a`` from a row with a > 0, or
  U's lower side) above an upper bound.
* ``segment``: with U = R infeasibility needs ``a = 0`` exactly, a set of
  measure zero that rational points rarely hit. A segment from ``z0`` to ``z1``
  inside the box on which ``a`` changes sign (``a(z0)``, ``a(z1)`` of opposite
  strict signs) while ``psi < 0`` and ``h_e >= 0`` on the hull of each of its
  pieces: by the intermediate value theorem some point of it has ``a = 0`` and
  ``psi < 0``, and that row fails for every u.

Floats only propose the candidates; every claim is then decided by arb.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from mrverify.certify.assumption2.arbeval import BoxValues, Enclosure
from mrverify.certify.assumption2.condition import Condition
from mrverify.exact import arb_hull, bounded_denominator

__all__ = ["Witness", "certify_point", "certify_segment", "find_witness", "rational_point"]

_PIECES = (1, 2, 4, 8, 16, 32, 64)


@dataclass(frozen=True)
class Witness:
    """A certified counterexample: ``kind`` is ``"point"`` (``z``) or ``"segment"`` (``z``, ``z1``)."""

    kind: str
    z: tuple[Fraction, ...]
    z1: tuple[Fraction, ...] | None = None
    row: str | None = None
    pieces: int = 0


def _in_i(cond: Condition, vals: list) -> bool:
    return vals[0] >= 0 and (cond.h_x is None or vals[1] >= 0)


def certify_point(cond: Condition, enc: Enclosure, z: tuple[Fraction, ...]) -> bool:
    """True when ``z`` is proved to lie in I and the box with no feasible u."""
    if not all(lo <= q <= hi for q, lo, hi in zip(z, cond.lower, cond.upper, strict=True)):
        return False
    vals = enc.at_point(z)
    if not _in_i(cond, vals):
        return False
    base = 2 if cond.h_x is not None else 1
    lows = [arb_hull(cond.u_lower[0], cond.u_lower[0])] if cond.u_lower[0] is not None else []
    highs = [arb_hull(cond.u_upper[0], cond.u_upper[0])] if cond.u_upper[0] is not None else []
    for k in range(len(cond.rows)):
        a, psi = vals[base + 2 * k], vals[base + 2 * k + 1]
        if a > 0:
            lows.append(-psi / a)
        elif a < 0:
            highs.append(-psi / a)
        elif a.is_zero():
            if psi < 0:
                return True
            if not psi >= 0:
                return False
        else:
            return False
    return any(lo > hi for lo in lows for hi in highs)


def certify_segment(cond: Condition, enc: Enclosure, z0: tuple[Fraction, ...],
                    z1: tuple[Fraction, ...], row: int) -> int:
    """Pieces needed to prove the segment witness on ``row`` (0 when it is not proved)."""
    box_ok = all(lo <= q <= hi for z in (z0, z1) for q, lo, hi in zip(z, cond.lower, cond.upper, strict=True))
    if not box_ok:
        return 0
    base = 2 if cond.h_x is not None else 1
    ka, kp = base + 2 * row, base + 2 * row + 1
    a0, a1 = enc.at_point(z0)[ka], enc.at_point(z1)[ka]
    if not ((a0 < 0 and a1 > 0) or (a0 > 0 and a1 < 0)):
        return 0
    for p in _PIECES:
        ok = True
        for j in range(p):
            t0, t1 = Fraction(j, p), Fraction(j + 1, p)
            pa = [q0 + t0 * (q1 - q0) for q0, q1 in zip(z0, z1, strict=True)]
            pb = [q0 + t1 * (q1 - q0) for q0, q1 in zip(z0, z1, strict=True)]
            lo = [min(s, t) for s, t in zip(pa, pb, strict=True)]
            hi = [max(s, t) for s, t in zip(pa, pb, strict=True)]
            bv = enc.over(lo, hi)
            if not (bv.value(kp) < 0 and bv.value(0) >= 0
                    and (cond.h_x is None or bv.value(1) >= 0)):
                ok = False
                break
        if ok:
            return p
    return 0


def rational_point(z, lo, hi) -> tuple[Fraction, ...]:
    """A rational point near the float point ``z``, clipped to the box."""
    out = []
    for x, a, b in zip(z, lo, hi, strict=True):
        q = bounded_denominator(x, 10**9)
        out.append(min(max(q, a), b))
    return tuple(out)


def find_witness(cond: Condition, enc: Enclosure, lo, hi, bv: BoxValues) -> Witness | None:
    """Look for a counterexample in the box ``[lo, hi]``; None when none is proved here."""
    fc = [float(v.mid()) for v in bv.centre]
    base = 2 if cond.h_x is not None else 1
    if fc[0] < 0 or (cond.h_x is not None and fc[1] < 0):
        return None
    centre = tuple((a + b) / 2 for a, b in zip(lo, hi, strict=True))
    if not cond.u_unbounded or len(cond.rows) > 1:
        if certify_point(cond, enc, centre):
            return Witness("point", centre)
    if not cond.u_unbounded:
        return None
    n = cond.dim
    for k, r in enumerate(cond.rows):
        ka = base + 2 * k
        a_c = fc[ka]
        grad = [float(bv.G[ka * n + i].mid()) for i in range(n)]
        g2 = sum(g * g for g in grad)
        if not g2 > 0.0 or g2 == float("inf") or a_c != a_c:    # zero, or a non-finite enclosure (NaN)
            continue
        c = [float(q) for q in centre]
        star = [ci - a_c * gi / g2 for ci, gi in zip(c, grad, strict=True)]
        if any(s < float(a) or s > float(b) for s, a, b in zip(star, lo, hi, strict=True)):
            continue
        vals = enc.at_point(rational_point(star, lo, hi))
        if float(vals[ka + 1].mid()) >= 0 or float(vals[0].mid()) <= 0:
            continue
        norm = g2 ** 0.5
        width = min(float(b - a) for a, b in zip(lo, hi, strict=True))
        for frac in (0.25, 0.05, 0.01):
            step = [frac * width * gi / norm for gi in grad]
            z0 = rational_point([s - t for s, t in zip(star, step, strict=True)], lo, hi)
            z1 = rational_point([s + t for s, t in zip(star, step, strict=True)], lo, hi)
            pieces = certify_segment(cond, enc, z0, z1, k)
            if pieces:
                return Witness("segment", z0, z1, row=r.name, pieces=pieces)
    return None
