"""The checker's own small exact and interval core: rationals, arb balls, duality bounds.

Nothing here is shared with the generator. Rationals are :class:`fractions.Fraction`;
irrational quantities are python-flint ``arb`` balls built from exact rationals
(``arb(fmpq(p, q))``, never from decimal text). An arb ball is compared with a
rational through its exact endpoints (mid ± rad, both dyadic), so a comparison
that is not certain is reported as false.

Examples
--------
>>> from fractions import Fraction
>>> x = to_arb(Fraction(1, 3))
>>> upper(x) >= Fraction(1, 3) >= lower(x)
True
>>> certainly_le(x, Fraction(1, 3)), certainly_le(x, Fraction(1, 2))   # 1/3 is not dyadic
(False, True)
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator, Sequence
from fractions import Fraction
from typing import Any

import flint
from flint import arb, arb_mat, fmpq

__all__ = [
    "PREC", "CheckFailure", "precision", "q", "qvec", "qmat", "fmt", "to_arb", "arb_matrix",
    "upper", "lower", "certainly_le", "dot", "matvec", "transpose", "matmul",
    "column", "entries", "verify_bound", "verify_box", "ball", "in_polytope", "dual_value",
]

#: Working precision (bits) of every arb computation of the checker.
PREC = 200

Vec = tuple[Fraction, ...]
Mat = tuple[Vec, ...]


class CheckFailure(Exception):
    """Evidence that does not verify; the message names the item (caught by the claim verifier)."""


@contextlib.contextmanager
def precision(bits: int = PREC) -> Iterator[None]:
    """Run arb arithmetic at ``bits`` of precision, restoring the previous setting."""
    old = flint.ctx.prec
    flint.ctx.prec = bits
    try:
        yield
    finally:
        flint.ctx.prec = old


def q(text: Any, what: str = "value") -> Fraction:
    """A rational from its certificate text (``"-7399/1000"``); anything else is a failure."""
    if not isinstance(text, str):
        raise CheckFailure(f"{what}: expected a rational string, got {type(text).__name__}")
    try:
        return Fraction(text)
    except (ValueError, ZeroDivisionError):
        raise CheckFailure(f"{what}: not a rational: {text[:40]!r}") from None


def qvec(items: Any, what: str, length: int | None = None) -> Vec:
    if not isinstance(items, list):
        raise CheckFailure(f"{what}: expected a list of rationals")
    out = tuple(q(t, what) for t in items)
    if length is not None and len(out) != length:
        raise CheckFailure(f"{what}: expected {length} entries, got {len(out)}")
    return out


def qmat(rows: Any, what: str, shape: tuple[int | None, int | None] = (None, None)) -> Mat:
    if not isinstance(rows, list):
        raise CheckFailure(f"{what}: expected a list of rows")
    out = tuple(qvec(r, what, shape[1]) for r in rows)
    if shape[0] is not None and len(out) != shape[0]:
        raise CheckFailure(f"{what}: expected {shape[0]} rows, got {len(out)}")
    if shape[1] is None and out and len({len(r) for r in out}) != 1:
        raise CheckFailure(f"{what}: rows of different lengths")
    return out






def fmt(x: Fraction, limit: int = 32) -> str:
    """A rational for a message: exact when short, else a 12-digit decimal marked as such.

    Examples
    --------
    >>> fmt(Fraction(-7399, 1000)), fmt(Fraction(1, 3**80))
    ('-7399/1000', '~6.76549570119e-39')
    """
    text = str(x.numerator) if x.denominator == 1 else f"{x.numerator}/{x.denominator}"
    return text if len(text) <= limit else f"~{float(x):.12g}"


def to_arb(x: Fraction | int) -> arb:
    """An exact arb ball (radius 0 when dyadic, else a tight ball) containing ``x``."""
    x = Fraction(x)
    return arb(fmpq(x.numerator, x.denominator))


def arb_matrix(M: Sequence[Sequence[Fraction]]) -> arb_mat:
    rows = len(M)
    cols = len(M[0]) if rows else 0
    out = arb_mat(rows, cols)
    for i in range(rows):
        for j in range(cols):
            out[i, j] = to_arb(M[i][j])
    return out


def column(v: Sequence[Fraction]) -> arb_mat:
    """A rational vector as an n x 1 ball matrix."""
    return arb_matrix(tuple((x,) for x in v))


def entries(M: arb_mat) -> list[arb]:
    """The entries of a column (or row) ball matrix, as a list."""
    return [M[i, j] for i in range(M.nrows()) for j in range(M.ncols())]


def _dyadic(x: arb) -> Fraction:
    m, e = x.man_exp()
    m, e = int(m), int(e)
    return Fraction(m * 2**e) if e >= 0 else Fraction(m, 2**-e)


def _ends(x: arb) -> tuple[Fraction, Fraction]:
    if not x.is_finite():
        raise CheckFailure("an interval enclosure is not finite")
    mid, rad = _dyadic(x.mid()), _dyadic(x.rad())
    return mid - rad, mid + rad


def upper(x: arb) -> Fraction:
    """The exact upper end of the ball ``x`` (a failure if it is not finite)."""
    return _ends(x)[1]


def lower(x: arb) -> Fraction:
    """The exact lower end of the ball ``x``."""
    return _ends(x)[0]


def certainly_le(x: arb, bound: Fraction) -> bool:
    return x.is_finite() and upper(x) <= bound






def dot(a: Sequence[Fraction], b: Sequence[Fraction]) -> Fraction:
    return sum((x * y for x, y in zip(a, b, strict=True)), Fraction(0))


def matvec(M: Sequence[Sequence[Fraction]], v: Sequence[Fraction]) -> Vec:
    return tuple(dot(row, v) for row in M)


def transpose(M: Sequence[Sequence[Fraction]], cols: int | None = None) -> Mat:
    if not M:
        return tuple(() for _ in range(cols or 0))
    return tuple(tuple(row[j] for row in M) for j in range(len(M[0])))


def matmul(A: Sequence[Sequence[Fraction]], B: Sequence[Sequence[Fraction]]) -> Mat:
    Bt = transpose(B)
    return tuple(tuple(dot(r, c) for c in Bt) for r in A)


def ball(lo: Fraction, hi: Fraction) -> arb:
    """A ball containing the interval [lo, hi]."""
    mid, rad = (lo + hi) / 2, (hi - lo) / 2
    return to_arb(mid) + arb(0, fmpq(rad.numerator, rad.denominator))


def in_polytope(F: Mat, f: Vec, x: Sequence[Fraction]) -> int | None:
    """None when F x <= f exactly; else the first violated row."""
    for i, (row, rhs) in enumerate(zip(F, f, strict=True)):
        if dot(row, x) > rhs:
            return i
    return None


def verify_bound(F: Mat, f: Vec, c: Sequence[Fraction], bound: Any, what: str) -> Fraction:
    """Check a ``bound`` object: y >= 0, F' y = c exactly, y' f <= value; returns value.

    This shows h({x : F x <= f}, c) <= value (weak LP duality).
    """
    if not isinstance(bound, dict):
        raise CheckFailure(f"{what}: missing bound")
    value = q(bound.get("value"), f"{what}.value")
    total = dual_value(F, f, c, bound.get("multipliers"), f"{what}.multipliers")
    if total > value:
        raise CheckFailure(f"{what}: y'b = {fmt(total)} exceeds the stated value {fmt(value)}")
    return value


def dual_value(F: Mat, f: Vec, c: Sequence[Fraction], multipliers: Any, what: str) -> Fraction:
    """y' f for multipliers y >= 0 with F' y = c exactly (an upper bound of h({F x <= f}, c))."""
    y = qvec(multipliers, what, len(F))
    if any(t < 0 for t in y):
        raise CheckFailure(f"{what}: a multiplier is negative")
    n = len(c)
    Fty = tuple(sum((y[i] * F[i][j] for i in range(len(F))), Fraction(0)) for j in range(n))
    if Fty != tuple(c):
        j = next(j for j in range(n) if Fty[j] != c[j])
        raise CheckFailure(f"{what}: multipliers do not reproduce the direction "
                           f"(component {j}: {fmt(Fty[j])} != {fmt(Fraction(c[j]))})")
    return dot(y, f)


def verify_box(F: Mat, f: Vec, box: Any, n: int, what: str, *,
               complete: bool = False) -> tuple[Fraction | None, ...]:
    """Check a ``box`` of {F x <= f}; returns M_i >= |x_i| (None where a side is missing)."""
    if not isinstance(box, dict):
        raise CheckFailure(f"{what}: missing box")
    ups, los = box.get("upper"), box.get("lower")
    if not isinstance(ups, list) or not isinstance(los, list) or len(ups) != n or len(los) != n:
        raise CheckFailure(f"{what}: expected upper and lower lists of {n} entries")
    out = []
    for i in range(n):
        e = [Fraction(int(j == i)) for j in range(n)]
        u = None if ups[i] is None else verify_bound(F, f, e, ups[i], f"{what}.upper[{i}]")
        lo = None if los[i] is None else verify_bound(F, f, [-t for t in e], los[i],
                                                      f"{what}.lower[{i}]")
        if complete and (u is None or lo is None):
            raise CheckFailure(f"{what}: coordinate {i} is not bounded on both sides")
        out.append(None if u is None or lo is None else max(abs(u), abs(lo)))
    return tuple(out)
