"""Checker: every leaf, the cover, and the counterexample of an ``assumption_2`` claim.

The expressions are the checker's own (:mod:`mrverify.check.assumption2.derive`);
the certificate supplies only boxes, split points, rational inputs u and
witness points. Nothing here searches: each item holds or the claim is rejected.
"""

from __future__ import annotations

from fractions import Fraction

import flint
import sympy
from flint import arb

from mrverify.check._exact import CheckFailure, q, within
from mrverify.check.assumption2.arb import Tape, q_ball, q_hull
from mrverify.check.assumption2.derive import Derived
from mrverify.check.leaf_pool import run_leaves

__all__ = ["Evaluator", "walk_tree", "leaf_problem", "strict_leaf_problem", "check_point", "check_segment",
           "witness_problem", "root_problem"]


class Evaluator:
    """Enclosures of h_e, h_x, (a_i, psi_i) and of their gradients over boxes and at points."""

    def __init__(self, der: Derived) -> None:
        self.der = der
        exprs = [der.h_e] + ([der.h_x] if der.h_x is not None else [])
        self.k_row = []
        for a, psi in zip(der.row_a, der.row_psi, strict=True):
            self.k_row.append((len(exprs), len(exprs) + 1))
            exprs += [a, psi]
        self.m = len(exprs)
        self.n = len(der.symbols)
        self.val = Tape(der.symbols, exprs)
        self.grad = Tape(der.symbols, [sympy.diff(e, s) for e in exprs for s in der.symbols])

    def point(self, z) -> list:
        return self.val.run([q_ball(q) for q in z])

    def box(self, box) -> _Box:
        sides = [self._side(lo, hi) for lo, hi in box]
        X = [x for x, _ in sides]
        C = [c for _, c in sides]
        return _Box(X, C, self.val.run(X), self.val.run(C), self.grad.run(X), self.n)

    def _side(self, lo, hi) -> tuple[arb, arb]:
        """(hull of [lo, hi], ball of its midpoint), kept per side and precision: the leaves
        of a tree share most of their sides (the balls are immutable)."""
        cache = self.__dict__.setdefault("_sides", {})
        key = (lo, hi, flint.ctx.prec)
        hit = cache.get(key)
        if hit is None:
            hit = (q_hull(lo, hi), q_ball((lo + hi) / 2))
            if len(cache) >= 1 << 16:
                cache.clear()
            cache[key] = hit
        return hit


class _Box:
    def __init__(self, X, C, nat, mid, G, n) -> None:
        self.D = [x - c for x, c in zip(X, C, strict=True)]
        self.nat, self.mid, self.G, self.n = nat, mid, G, n

    def lin(self, terms: list[tuple[int, arb]]) -> arb:
        """Enclosure of sum coef * expr_k over the box (natural meet mean-value)."""
        nat = arb(0)
        mv = arb(0)
        for k, c in terms:
            nat += c * self.nat[k]
            mv += c * self.mid[k]
        for i in range(self.n):
            g = arb(0)
            for k, c in terms:
                g += c * self.G[k * self.n + i]
            mv += g * self.D[i]
        if nat.is_finite() and mv.is_finite():
            return nat.intersection(mv)
        return mv if mv.is_finite() else nat

    def gain_row(self, kp: int, ka: int, kj: int, K: arb, MU: arb) -> arb:
        """Enclosure of psi + a K a_j - MU h_e over the box (expressions kp, ka, kj; h_e is 0)."""
        n = self.n
        a = self.lin([(ka, arb(1))])
        aj = self.lin([(kj, arb(1))])
        nat = self.nat[kp] + K * self.nat[ka] * self.nat[kj] - MU * self.nat[0]
        mv = self.mid[kp] + K * self.mid[ka] * self.mid[kj] - MU * self.mid[0]
        for i in range(n):
            mv += (self.G[kp * n + i] + K * (self.G[ka * n + i] * aj + a * self.G[kj * n + i])
                   - MU * self.G[i]) * self.D[i]
        if nat.is_finite() and mv.is_finite():
            return nat.intersection(mv)
        return mv if mv.is_finite() else nat


#: Most pieces of a segment witness (the schema's maximum).
MAX_PIECES = 4096


def _frac(s) -> Fraction:
    r"""The rational of a certificate string; ValueError (a rejection) for anything else.

    Examples
    --------
    >>> _frac("-7/2"), _frac("0")
    (Fraction(-7, 2), Fraction(0, 1))
    >>> for bad in ("1/0", " 1", "+1", "1e5", "0x10", "1.5", "1_0", "\u0661", "1\n", 1):
    ...     try:
    ...         _frac(bad)
    ...     except ValueError:
    ...         pass
    ...     else:
    ...         print("accepted", repr(bad))
    """
    if isinstance(s, str):
        hit = _FRACS.get(s)
        if hit is not None:
            return hit
    try:
        out = q(s)
    except CheckFailure as exc:
        raise ValueError(str(exc)) from None
    if len(_FRACS) >= _FRACS_MAX:
        _FRACS.clear()
    _FRACS[s] = out
    return out


#: The rationals of the strings :func:`_frac` has read (a tree repeats its split points in
#: every leaf box below them); Fractions are immutable, so sharing one is safe.
_FRACS: dict[str, Fraction] = {}
_FRACS_MAX = 1 << 16


def _box_json(b) -> list[tuple[Fraction, Fraction]]:
    return [(_frac(lo), _frac(hi)) for lo, hi in b]


def _holds(value: arb, strict: bool) -> bool:
    """``value > 0`` (``strict``) or ``value >= 0``, proved for the whole ball."""
    return bool(value > 0) if strict else bool(value >= 0)


def _relation(value: arb, strict: bool) -> tuple[str, str] | None:
    """None when the row holds; else ``(relation, note)`` of what is not proved (``>= 0``
    first, so a row that fails outright is named as it would be without ``strict``)."""
    if not _holds(value, False):
        return ">=", ""
    if strict and not _holds(value, True):
        return ">", " (evidence.strict: every row > 0)"
    return None


def _leaf_ok(ev: Evaluator, node: dict, box, u_lo, u_hi, strict: bool = False) -> None:
    """Check that the leaf's reason holds on its box (a :class:`CheckFailure` names what fails).

    ``strict``: every row of a ``u`` or ``gain`` leaf must be proved ``> 0`` (not ``>= 0``) on
    the box (a ``sign`` leaf is strict as it is: u can be taken larger).
    """
    reason = node["leaf"]
    bx = ev.box(box)
    one = arb(1)
    if reason == "outside_S_e":
        if not bx.lin([(0, one)]) < 0:
            raise CheckFailure("h_e < 0 is not proved on the box", key="box")
        return
    if reason == "outside_S_x":
        if ev.der.h_x is None:
            raise CheckFailure("the design has no h_x", key="leaf")
        if not bx.lin([(1, one)]) < 0:
            raise CheckFailure("h_x < 0 is not proved on the box", key="box")
        return
    if reason == "sign":
        if u_lo is not None or u_hi is not None:
            raise CheckFailure("a sign leaf needs U = R", key="leaf")
        if node["sign"] not in (-1, 1) or isinstance(node["sign"], bool):
            raise CheckFailure("sign must be -1 or 1", key="sign")
        s = arb(int(node["sign"]))
        for ka, _ in ev.k_row:
            if not (bx.lin([(ka, s)]) > 0):
                raise CheckFailure("the sign of a row's L_g h is not fixed on the box", key="box")
        return
    mu = _frac(node.get("mu", "0"))
    if mu < 0:
        raise CheckFailure("mu must be >= 0", key="mu")
    MU = q_ball(mu)
    if reason == "u":
        if len(node["u"]) != 1:
            raise CheckFailure("u must have one entry", key="u")
        u = _frac(node["u"][0])
        if (u_lo is not None and u < u_lo) or (u_hi is not None and u > u_hi):
            raise CheckFailure("u is not in U", key="u")
        U = q_ball(u)
        for ka, kp in ev.k_row:
            rel = _relation(bx.lin([(kp, one), (ka, U), (0, -MU)]), strict)
            if rel is not None:
                raise CheckFailure(f"psi + a u - mu h_e {rel[0]} 0 is not proved on the box for "
                                   f"u = {node['u'][0]}{rel[1]}", key="box")
        return
    if reason == "gain":
        k = _frac(node["gain"])
        if k < 0:
            raise CheckFailure("the gain must be >= 0", key="gain")
        K = q_ball(k)
        kj = ev.k_row[-1][0]                       # u = k * (L_g h_e)(z)
        u_box = K * bx.lin([(kj, one)])
        if (u_lo is not None and not u_box >= q_ball(u_lo)) or (u_hi is not None and not u_box <= q_ball(u_hi)):
            raise CheckFailure("u = k L_g h_e is not proved inside U on the box", key="box")
        for ka, kp in ev.k_row:
            rel = _relation(bx.gain_row(kp, ka, kj, K, MU), strict)
            if rel is not None:
                raise CheckFailure(f"psi + a k L_g h_e - mu h_e {rel[0]} 0 is not proved on the box for "
                                   f"k = {node['gain']}{rel[1]}", key="box")
        return
    raise CheckFailure(f"unknown leaf reason {reason!r}", key="leaf")


def leaf_problem(ev: Evaluator, idx: int, node: dict, box) -> None:
    """Check that closed leaf ``idx`` holds on ``box`` (a :class:`CheckFailure` when not)."""
    with within(f"tree node {idx} ({node['leaf']}): ", key=f"tree[{idx}]"):
        _leaf_ok(ev, node, box, ev.der.u_lower, ev.der.u_upper)


def strict_leaf_problem(ev: Evaluator, idx: int, node: dict, box) -> None:
    """As :func:`leaf_problem`, with every row proved strictly positive (``evidence.strict``)."""
    with within(f"tree node {idx} ({node['leaf']}): ", key=f"tree[{idx}]"):
        _leaf_ok(ev, node, box, ev.der.u_lower, ev.der.u_upper, strict=True)


def walk_tree(ev: Evaluator, nodes: list, root, *, workers: int = 1, dask: str | None = None,
              design=None, shift: dict | None = None, strict: bool = False) -> tuple[int, int]:
    """Check the cover and every closed leaf; returns (leaves, open leaves), or raises a
    :class:`CheckFailure` naming the first node that fails.

    The cover is walked here; the closed leaves are re-evaluated on ``workers`` local
    processes or on the Dask scheduler ``dask`` (:mod:`mrverify.check.leaf_pool`), each
    worker building its own Evaluator from ``ev``'s derivation (any row shift, as for the
    sampled-data margin, is already in it). The result does not depend on either.
    ``design`` and ``shift`` are accepted for older callers and not used. ``strict``: every
    closed leaf's rows must be proved strictly positive (:func:`strict_leaf_problem`).
    """
    stack = [list(root)]
    leaves = opened = 0
    closed: list = []
    for idx, node in enumerate(nodes):
        if not stack:
            raise CheckFailure(f"tree node {idx}: past the end of the cover (extra nodes)",
                               key=f"tree[{idx}]")
        box = stack.pop()
        if "split" in node:
            i, at = node["split"], _frac(node["at"])
            if not isinstance(i, int) or isinstance(i, bool) or not 0 <= i < len(box) \
                    or not (box[i][0] < at < box[i][1]):
                raise CheckFailure(f"tree node {idx}: split {i} at {node['at']} is not inside its box",
                                   key=f"tree[{idx}]")
            left, right = list(box), list(box)
            left[i] = (box[i][0], at)
            right[i] = (at, box[i][1])
            stack.append(right)
            stack.append(left)
            continue
        leaves += 1
        stated = _box_json(node["box"])
        if stated != box:
            raise CheckFailure(f"tree node {idx}: the leaf's box is not the box its place in the tree implies "
                               "(the leaves do not cover the domain)", key=f"tree[{idx}].box")
        if node["leaf"] == "open":
            opened += 1
            continue
        closed.append((idx, node, box))
    if stack:
        raise CheckFailure(f"the tree ends with {len(stack)} boxes of the domain not covered",
                           key="tree")
    run_leaves(ev, closed, Evaluator, strict_leaf_problem if strict else leaf_problem,
               workers=workers, dask=dask)
    return leaves, opened


def _in_box(z, domain) -> bool:
    """z within the design's D and V (sides None, as for e, are unconstrained)."""
    return len(z) == len(domain) and all((lo is None or lo <= q) and (hi is None or q <= hi)
                                         for q, (lo, hi) in zip(z, domain, strict=True))


def _in_i(ev: Evaluator, vals) -> bool:
    return vals[0] >= 0 and (ev.der.h_x is None or vals[1] >= 0)


def check_point(ev: Evaluator, z, domain) -> None:
    """Check that no u in U satisfies the rows at the rational point z in I and the domain
    (a :class:`CheckFailure` names what is not proved)."""
    if not _in_box(z, domain):
        raise CheckFailure("the witness point is outside the domain and V", key="z")
    vals = ev.point(z)
    if not _in_i(ev, vals):
        raise CheckFailure("h_e >= 0 (and h_x >= 0) is not proved at the witness", key="z")
    lows = [] if ev.der.u_lower is None else [q_ball(ev.der.u_lower)]
    highs = [] if ev.der.u_upper is None else [q_ball(ev.der.u_upper)]
    for ka, kp in ev.k_row:
        a, psi = vals[ka], vals[kp]
        if a.is_zero():
            if psi < 0:
                return
            if psi >= 0:
                continue
            raise CheckFailure("the sign of psi is not decided at the witness (a = 0 there)", key="z")
        if a > 0:
            lows.append(-psi / a)
        elif a < 0:
            highs.append(-psi / a)
        else:
            raise CheckFailure("the sign of a row's L_g h is not decided at the witness", key="z")
    if any(lo > hi for lo in lows for hi in highs):
        return
    raise CheckFailure("the rows are not proved infeasible at the witness point", key="z")


def check_segment(ev: Evaluator, z0, z1, row: str, pieces: int, domain) -> None:
    """Check the IVT argument of a segment witness (see the generator's SPEC); a
    :class:`CheckFailure` names what fails."""
    if ev.der.u_lower is not None or ev.der.u_upper is not None:
        raise CheckFailure("a segment witness needs U = R", key="kind")
    if not isinstance(pieces, int) or not 1 <= pieces <= MAX_PIECES:
        # 0 pieces would check no psi
        raise CheckFailure(f"pieces must be an integer in [1, {MAX_PIECES}]", key="pieces")
    if not (_in_box(z0, domain) and _in_box(z1, domain)):
        raise CheckFailure("a segment end is outside the domain and V", key="z0")
    if row not in ev.der.row_names:
        raise CheckFailure(f"no row {row!r}", key="row")
    ka, kp = ev.k_row[ev.der.row_names.index(row)]
    a0, a1 = ev.point(z0)[ka], ev.point(z1)[ka]
    if not ((a0 < 0 and a1 > 0) or (a0 > 0 and a1 < 0)):
        raise CheckFailure("L_g h does not change sign between the segment's ends", key="row")
    one = arb(1)
    for j in range(pieces):
        t0, t1 = Fraction(j, pieces), Fraction(j + 1, pieces)
        pa = [p + t0 * (q - p) for p, q in zip(z0, z1, strict=True)]
        pb = [p + t1 * (q - p) for p, q in zip(z0, z1, strict=True)]
        bx = ev.box([(min(s, t), max(s, t)) for s, t in zip(pa, pb, strict=True)])
        if not bx.lin([(kp, one)]) < 0:
            raise CheckFailure(f"piece {j}: psi < 0 is not proved", key="pieces")
        if not bx.lin([(0, one)]) >= 0:
            raise CheckFailure(f"piece {j}: h_e >= 0 is not proved", key="pieces")
        if ev.der.h_x is not None and not bx.lin([(1, one)]) >= 0:
            raise CheckFailure(f"piece {j}: h_x >= 0 is not proved", key="pieces")


def witness_problem(ev: Evaluator, witness: dict, domain) -> None:
    """Check that the stated point or segment ``witness`` is proved (:func:`check_point`,
    :func:`check_segment`) within ``domain``; a :class:`CheckFailure` names what fails."""
    if witness["kind"] == "point":
        check_point(ev, [_frac(q) for q in witness["z"]], domain)
        return
    if witness["kind"] != "segment":
        raise CheckFailure(f"unknown witness kind {str(witness['kind'])[:20]!r}", key="kind")
    pieces = witness["pieces"]
    check_segment(ev, [_frac(q) for q in witness["z0"]], [_frac(q) for q in witness["z1"]],
                  witness["row"], pieces if isinstance(pieces, int) and not isinstance(pieces, bool)
                  else -1, domain)


def root_problem(der, root) -> None:
    """Check that the root box contains D x (bounding box of S_e) x V (a :class:`CheckFailure`
    names the side that does not)."""
    if len(root) != len(der.names):
        raise CheckFailure(f"the root box has {len(root)} sides, the condition {len(der.names)} variables",
                           key="box")
    for name, (lo, hi), dlo, dhi, sq in zip(der.names, root, der.lower, der.upper, der.half_sq, strict=True):
        if sq is not None:
            if not (lo <= 0 <= hi and lo * lo >= sq and hi * hi >= sq):
                raise CheckFailure(f"the root box side of {name} does not contain S_e's range", key="box")
        elif not (lo <= dlo and dhi <= hi):
            raise CheckFailure(f"the root box side of {name} does not contain [{dlo}, {dhi}]", key="box")
