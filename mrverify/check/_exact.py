"""The checker's own small exact and interval core: rationals, arb balls, duality bounds.

Nothing here is shared with the generator. Rationals are :class:`fractions.Fraction`
(the hot loops, :func:`dual_value` and the ``*_fmpq`` readers, use python-flint's exact
``fmpq`` / ``fmpq_mat``: the same rationals, faster; no float decides anything);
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
import re
from collections.abc import Iterator, Sequence
from fractions import Fraction
from typing import Any

import flint
from flint import arb, arb_mat, fmpq, fmpq_mat

__all__ = [
    "PREC", "CheckFailure", "within", "precision", "q", "qvec", "qmat", "fmt", "short", "to_arb", "arb_matrix",
    "upper", "lower", "certainly_le", "dot", "matvec", "transpose", "matmul",
    "column", "entries", "verify_bound", "verify_box", "ball", "in_polytope", "dual_value",
    "q_fmpq", "qvec_fmpq", "qmat_fmpq", "as_fmpq", "as_fraction", "fmpq_matrix", "upper_fmpq", "fmpq_rows",
]

#: Working precision (bits) of every arb computation of the checker.
PREC = 200

Vec = tuple[Fraction, ...]
Mat = tuple[Vec, ...]


class CheckFailure(Exception):
    """Evidence that does not verify; the message names the item (caught by the claim verifier).

    The one way the checker reports a failure. ``str(exc)`` is the message alone; ``key``
    names the certificate key at fault (e.g. ``"evidence.sos.rows[h_e]"``, or None), and
    ``claim`` the claim being verified (filled in by the dispatcher, ``verify._verify_one``).

    >>> exc = CheckFailure("row 0: too wide", key="evidence.rows[0]")
    >>> str(exc), exc.key, exc.claim
    ('row 0: too wide', 'evidence.rows[0]', None)
    """

    def __init__(self, message: str = "", *, key: str | None = None, claim: str | None = None):
        super().__init__(message)
        self.key = key
        self.claim = claim


def _join(outer: str | None, inner: str | None) -> str | None:
    return f"{outer}.{inner}" if outer and inner else outer or inner


@contextlib.contextmanager
def within(prefix: str = "", key: str | None = None) -> Iterator[None]:
    """Re-raise a :class:`CheckFailure` from inside with ``prefix`` before its message and
    ``key`` before its key (the caller's place in the certificate). A failure with no key (a
    rational :func:`q` cannot read: malformed evidence) passes unchanged.

    >>> try:
    ...     with within("sos: ", key="evidence"):
    ...         raise CheckFailure("sos.rows must be a list", key="sos.rows")
    ... except CheckFailure as exc:
    ...     print(exc, "|", exc.key)
    sos: sos.rows must be a list | evidence.sos.rows
    """
    try:
        yield
    except CheckFailure as exc:
        if exc.key is None:
            raise
        raise CheckFailure(f"{prefix}{exc}", key=_join(key, exc.key), claim=exc.claim) from None


@contextlib.contextmanager
def precision(bits: int = PREC) -> Iterator[None]:
    """Run arb arithmetic at ``bits`` of precision, restoring the previous setting."""
    old = flint.ctx.prec
    flint.ctx.prec = bits
    try:
        yield
    finally:
        flint.ctx.prec = old


#: A rational as SPEC.md writes it, matched in full: ASCII digits, an optional minus, an
#: optional denominator without sign or leading zero. ``Fraction`` would also read blanks,
#: ``+``, exponents, underscores, decimal points and non-ASCII digits; the checker does not.
_SIMPLE = re.compile(r"(-?[0-9]+)(?:/([1-9][0-9]*))?", re.ASCII)


def _parts(text: Any, what: str) -> tuple[int, int]:
    if not isinstance(text, str) or isinstance(text, bool):
        raise CheckFailure(f"{what}: expected a rational string, got {type(text).__name__}")
    m = _SIMPLE.fullmatch(text)
    if m is None:
        raise CheckFailure(f"{what}: not a rational: {text[:40]!r}")
    try:
        return int(m.group(1)), int(m.group(2) or 1)
    except ValueError:          # more digits than Python converts (the schema allows 4,300)
        raise CheckFailure(f"{what}: not a rational: {text[:40]!r}...") from None


def q(text: Any, what: str = "value") -> Fraction:
    r"""A rational from its certificate text (``"-7399/1000"``); anything else is a failure.

    Examples
    --------
    >>> q("-7399/1000"), q("3")
    (Fraction(-7399, 1000), Fraction(3, 1))
    >>> for bad in ("1/0", " 1", "+1", "1e5", "0x10", "1.5", "1_0", "\u0661", "1\n", 1, "1/-2"):
    ...     try:
    ...         q(bad)
    ...     except CheckFailure:
    ...         pass
    ...     else:
    ...         print("accepted", repr(bad))
    """
    num, den = _parts(text, what)
    return Fraction(num, den)


def q_fmpq(text: Any, what: str = "value") -> fmpq:
    """:func:`q` as an exact ``fmpq`` (the same texts accepted, the same failures)."""
    num, den = _parts(text, what)
    return fmpq(num, den)


def as_fmpq(x: Fraction | int | fmpq) -> fmpq:
    """An exact ``fmpq`` of a Fraction, an int or an fmpq."""
    if isinstance(x, fmpq):
        return x
    if isinstance(x, int):
        return fmpq(x)
    x = Fraction(x)
    return fmpq(x.numerator, x.denominator)


def as_fraction(x: fmpq | Fraction | int) -> Fraction:
    """The Fraction of an ``fmpq`` (exact)."""
    if isinstance(x, fmpq):
        return Fraction(int(x.p), int(x.q))
    return Fraction(x)


def qvec_fmpq(items: Any, what: str, length: int | None = None) -> list[fmpq]:
    """:func:`qvec` as a list of ``fmpq`` (the same checks, in the same order)."""
    if not isinstance(items, list):
        raise CheckFailure(f"{what}: expected a list of rationals")
    out = [q_fmpq(t, what) for t in items]
    if length is not None and len(out) != length:
        raise CheckFailure(f"{what}: expected {length} entries, got {len(out)}")
    return out


def qmat_fmpq(rows: Any, what: str,
              shape: tuple[int | None, int | None] = (None, None)) -> list[list[fmpq]]:
    """:func:`qmat` as rows of ``fmpq`` (the same checks, in the same order)."""
    if not isinstance(rows, list):
        raise CheckFailure(f"{what}: expected a list of rows")
    out = [qvec_fmpq(r, what, shape[1]) for r in rows]
    if shape[0] is not None and len(out) != shape[0]:
        raise CheckFailure(f"{what}: expected {shape[0]} rows, got {len(out)}")
    if shape[1] is None and out and len({len(r) for r in out}) != 1:
        raise CheckFailure(f"{what}: rows of different lengths")
    return out


#: fmpq_mat of the matrices :func:`fmpq_matrix` converted, by id (the matrix is kept alive
#: in the entry, so an id is never reused while it is here).
_FMPQ_MATS: dict[int, tuple[Any, int, fmpq_mat]] = {}


def fmpq_matrix(M: Sequence[Sequence[Fraction]], cols: int) -> fmpq_mat:
    """The exact ``fmpq_mat`` of the first ``cols`` columns of M (rows of length >= cols),
    cached for the checker's immutable (tuple) matrices."""
    key = id(M)
    hit = _FMPQ_MATS.get(key)
    if hit is not None and hit[0] is M and hit[1] == cols:
        return hit[2]
    out = fmpq_mat(len(M), cols, [as_fmpq(row[j]) for row in M for j in range(cols)])
    if isinstance(M, tuple) and all(isinstance(row, tuple) for row in M):     # immutable
        if len(_FMPQ_MATS) > 256:
            _FMPQ_MATS.clear()
        _FMPQ_MATS[key] = (M, cols, out)
    return out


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






def short(x: Fraction | int, digits: int = 6) -> str:
    """A rational as a decimal of ``digits`` significant digits, as the ``g`` format prints it.

    Computed in integers, never through a float, so a number of any size prints (``float``
    overflows beyond ~1e308 and underflows below ~1e-308). Rounded to nearest.

    Examples
    --------
    >>> short(Fraction(1, 3)), short(Fraction(-7399, 1000), 3), short(10**4000 + 1), short(0)
    ('0.333333', '-7.4', '1e+4000', '0')
    >>> short(Fraction(1, 80000)), short(Fraction(12345678)), short(Fraction(-1, 3), 3)
    ('1.25e-05', '1.23457e+07', '-0.333')
    >>> short(Fraction(1, 3 * 10**5000))
    '3.33333e-5001'
    """
    x = Fraction(x)
    if x == 0:
        return "0"
    digits = max(1, int(digits))
    sign = "-" if x < 0 else ""
    p, qq = abs(x.numerator), x.denominator
    # e = floor(log10(p / qq)): estimate from the bit lengths, then correct
    e = int((p.bit_length() - qq.bit_length()) * 0.30102999566398120)
    while _pow10_le(e + 1, p, qq):
        e += 1
    while not _pow10_le(e, p, qq):
        e -= 1
    shift = digits - 1 - e               # m = round(x * 10^shift) has `digits` digits
    num, den = (p * 10**shift, qq) if shift >= 0 else (p, qq * 10**-shift)
    m, r = divmod(num, den)
    if 2 * r >= den:
        m += 1
    if m >= 10**digits:                  # rounded up to the next power of ten
        m //= 10
        e += 1
    text = str(m)
    if -4 <= e < digits:                 # plain decimal, as the ``g`` format
        if e >= 0:
            whole, frac = text[: e + 1], text[e + 1:]
        else:
            whole, frac = "0", "0" * (-e - 1) + text
        frac = frac.rstrip("0")
        return sign + whole + ("." + frac if frac else "")
    frac = text[1:].rstrip("0")
    return f"{sign}{text[0]}{'.' + frac if frac else ''}e{'+' if e >= 0 else '-'}{abs(e):02d}"


def _pow10_le(e: int, p: int, qq: int) -> bool:
    """Whether 10^e <= p / qq."""
    return p * 10**-e >= qq if e < 0 else p >= qq * 10**e


def fmt(x: Fraction, limit: int = 32) -> str:
    """A rational for a message: exact when short, else a 12-digit decimal marked as such.

    Long numbers (of any size: the decimal is computed in integers, never through a float)
    print as ``~`` and 12 significant digits.

    Examples
    --------
    >>> fmt(Fraction(-7399, 1000)), fmt(Fraction(1, 3**80))
    ('-7399/1000', '~6.76549570119e-39')
    >>> fmt(Fraction(10**4000 + 1, 3))
    '~3.33333333333e+3999'
    """
    x = Fraction(x)
    if x.numerator.bit_length() + x.denominator.bit_length() > 4 * limit + 8:
        return f"~{short(x, 12)}"
    text = str(x.numerator) if x.denominator == 1 else f"{x.numerator}/{x.denominator}"
    return text if len(text) <= limit else f"~{short(x, 12)}"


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


def _dyadic_fmpq(x: arb) -> fmpq:
    m, e = x.man_exp()
    m, e = int(m), int(e)
    return fmpq(m * 2**e) if e >= 0 else fmpq(m, 2**-e)


def upper_fmpq(x: arb) -> fmpq:
    """:func:`upper` as an exact ``fmpq`` (the same failure when ``x`` is not finite)."""
    if not x.is_finite():
        raise CheckFailure("an interval enclosure is not finite")
    return _dyadic_fmpq(x.mid()) + _dyadic_fmpq(x.rad())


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
    """y' f for multipliers y >= 0 with F' y = c exactly (an upper bound of h({F x <= f}, c)).

    Computed exactly in ``fmpq`` / ``fmpq_mat`` (F' y and y' f are exact rational
    products, so the result and every comparison are those of Fractions).
    """
    y = qvec_fmpq(multipliers, what, len(F))
    if any(t < 0 for t in y):
        raise CheckFailure(f"{what}: a multiplier is negative")
    n, m = len(c), len(F)
    if len(f) != m or any(len(row) < n for row in F):      # shapes parse_data never gives
        return _dual_value_fractions(F, f, c, [as_fraction(t) for t in y], what)
    rows, rhs = fmpq_rows(F, n), fmpq_rows(f, None)
    Fty = [fmpq(0)] * n
    total = fmpq(0)
    for yi, row, fi in zip(y, rows, rhs, strict=True):   # multipliers are mostly 0: skip those
        if yi:
            for j in range(n):
                Fty[j] += yi * row[j]
            total += yi * fi
    for j in range(n):
        if Fty[j] != as_fmpq(c[j]):
            raise CheckFailure(f"{what}: multipliers do not reproduce the direction "
                               f"(component {j}: {fmt(as_fraction(Fty[j]))} != "
                               f"{fmt(Fraction(c[j]))})")
    return as_fraction(total)


#: fmpq copies of the (immutable, tuple) matrices and vectors seen, by id (each kept alive
#: in its entry, so an id is not reused while it is here).
_FMPQ_ROWS: dict[tuple[int, int | None], tuple[Any, list]] = {}


def fmpq_rows(M: Sequence, cols: int | None) -> list:
    """The first ``cols`` columns of M as lists of ``fmpq`` (``cols=None``: M is a vector,
    returned as a list of ``fmpq``); cached for tuples of tuples / of numbers."""
    key = (id(M), cols)
    hit = _FMPQ_ROWS.get(key)
    if hit is not None and hit[0] is M:
        return hit[1]
    if cols is None:
        out = [as_fmpq(t) for t in M]
        frozen = isinstance(M, tuple)
    else:
        out = [[as_fmpq(row[j]) for j in range(cols)] for row in M]
        frozen = isinstance(M, tuple) and all(isinstance(row, tuple) for row in M)
    if frozen:
        if len(_FMPQ_ROWS) > 256:
            _FMPQ_ROWS.clear()
        _FMPQ_ROWS[key] = (M, out)
    return out


def _dual_value_fractions(F: Mat, f: Vec, c: Sequence[Fraction], y: Sequence[Fraction],
                          what: str) -> Fraction:
    """:func:`dual_value` in Fractions, for shapes the fmpq path does not take (its errors)."""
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
