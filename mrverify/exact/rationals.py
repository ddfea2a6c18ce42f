"""Rational numbers: conversions, the ``"p/q"`` text and outward rounding.

A float is an exact rational, so :func:`to_fraction` loses nothing; a
non-finite float has no rational value and raises
:class:`mrverify.errors.SetError` (a ``ValueError``). :func:`shortest_decimal`
is the other reading of a float: the rational of its shortest decimal text,
the literal a user typed (``0.1 -> 1/10``).

Rounding is exact: :func:`up` / :func:`down` (outward) to a number of
significant decimals, :func:`up_bits` / :func:`down_bits` (outward) and
:func:`round_bits` / :func:`dyadic` (nearest) to a number of significant bits,
:func:`round_row` (nearest) of a vector to bits relative to its largest entry,
:func:`bounded_denominator` to the nearest rational of bounded denominator (a
short proposal, not a bound). Every quantity an iteration carries (a radius, a
support, a row) goes through one of them at each step, so that its digits stay
bounded: a bound is rounded outward, a proposal to nearest with the rounding
error accounted for by the caller.

Examples
--------
>>> to_fraction(0.5), shortest_decimal(0.1), dyadic(1 / 3, 4)
(Fraction(1, 2), Fraction(1, 10), Fraction(11, 32))
>>> qs(Fraction(-7399, 1000)), parse_q("-7399/1000") == Fraction(-7399, 1000)
('-7399/1000', True)
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

import numpy as np
import sympy
from flint import arb, fmpq

from mrverify.errors import SetError

__all__ = [
    "arb_hull", "arb_to_fraction", "bounded_denominator", "down", "down_bits", "dyadic",
    "float_down", "float_up", "from_sympy", "parse_q", "qs", "round_bits", "round_row", "shortest_decimal", "to_arb",
    "to_fraction", "to_fractions", "to_sympy", "up", "up_bits",
]


def to_fraction(x: Any) -> Fraction:
    """The exact rational value of a float (an int or a Fraction is returned exactly).

    Examples
    --------
    >>> to_fraction(0.5), to_fraction(Fraction(1, 3)), to_fraction(2**60 + 1)
    (Fraction(1, 2), Fraction(1, 3), Fraction(1152921504606846977, 1))
    >>> to_fraction(float("inf"))
    Traceback (most recent call last):
    ...
    mrverify.errors.SetError: to_fraction: expected a finite number; got inf
    """
    if isinstance(x, Fraction):
        return x
    if isinstance(x, int | np.integer):
        return Fraction(int(x))
    f = float(x)
    if not math.isfinite(f):
        raise SetError(f"to_fraction: expected a finite number; got {f!r}")
    return Fraction(f)


def to_fractions(M: Any) -> list[list[Fraction]]:
    """A float matrix (or vector, as one row) as exact rationals, row by row."""
    A = np.atleast_2d(np.asarray(M, dtype=float))
    if not np.all(np.isfinite(A)):
        raise SetError(f"to_fractions: expected finite entries; got {int((~np.isfinite(A)).sum())} "
                       "NaN or infinite")
    return [[Fraction(x) for x in row] for row in A.tolist()]


def shortest_decimal(x: float) -> Fraction:
    """The rational of a float's shortest decimal text (``repr``): ``0.1 -> 1/10``.

    Examples
    --------
    >>> shortest_decimal(9.8), shortest_decimal(-3.0)
    (Fraction(49, 5), Fraction(-3, 1))
    """
    f = float(x)
    if not math.isfinite(f):
        raise SetError(f"shortest_decimal: expected a finite number; got {f!r}")
    return Fraction(repr(f))


def dyadic(x: float, bits: int = 52) -> Fraction:
    """``x`` rounded to ``bits`` significant bits, as an exact rational (0 stays 0)."""
    if x == 0 or not math.isfinite(x):
        return Fraction(0) if x == 0 else to_fraction(x)
    m, e = math.frexp(float(x))
    scale = 2 ** bits
    return Fraction(round(m * scale)) * Fraction(2) ** (e - bits)


def bounded_denominator(x: float, max_denominator: int) -> Fraction:
    """The rational nearest the float ``x`` with denominator at most ``max_denominator``.

    Examples
    --------
    >>> bounded_denominator(0.333333, 1000)
    Fraction(1, 3)
    """
    return Fraction(float(x)).limit_denominator(max_denominator)


def round_bits(x: Fraction, bits: int) -> Fraction:
    """``x`` rounded to ``bits`` significant bits (nearest), exactly, as a dyadic rational."""
    x = Fraction(x)
    if x == 0:
        return x
    e = abs(x.numerator).bit_length() - abs(x.denominator).bit_length()
    scale = Fraction(2) ** (bits - e)
    return Fraction(round(x * scale)) / scale


def _bits_scale(x: Fraction, bits: int) -> Fraction:
    """``2^(bits - e)`` with ``2^(e-1) <= |x| < 2^(e+1)``: ``x`` times it has about ``bits`` bits."""
    e = abs(x.numerator).bit_length() - x.denominator.bit_length()
    return Fraction(2) ** (bits - e)


def up_bits(x: Fraction, bits: int = 53) -> Fraction:
    """A dyadic ``>= x`` with about ``bits`` significant bits (outward: for upper bounds).

    Examples
    --------
    >>> up_bits(Fraction(1, 3), 4), down_bits(Fraction(1, 3), 4)
    (Fraction(11, 32), Fraction(5, 16))
    >>> up_bits(Fraction(-1, 3), 4), up_bits(Fraction(0), 4)
    (Fraction(-5, 16), Fraction(0, 1))
    """
    x = Fraction(x)
    if x == 0:
        return x
    scale = _bits_scale(x, bits)
    return Fraction(math.ceil(x * scale)) / scale


def down_bits(x: Fraction, bits: int = 53) -> Fraction:
    """A dyadic ``<= x`` with about ``bits`` significant bits (outward: for lower bounds)."""
    x = Fraction(x)
    if x == 0:
        return x
    scale = _bits_scale(x, bits)
    return Fraction(math.floor(x * scale)) / scale


def round_row(v: list, bits: int = 64) -> list:
    """The vector ``v`` rounded to nearest on one grid, ``bits`` bits below its largest entry.

    Every entry becomes a multiple of the same power of two, so the row's denominators are
    one power of two of about ``bits`` bits more than its largest entry needs; entries below
    ``2^-bits`` of the largest become 0. A proposal, not a bound: the caller accounts for the
    difference ``v - round_row(v)`` (each entry at most ``2^-bits`` times the largest).

    Examples
    --------
    >>> round_row([Fraction(1, 3), Fraction(-1, 7), Fraction(1, 10**30)], 8)
    [Fraction(171, 512), Fraction(-73, 512), Fraction(0, 1)]
    """
    v = [Fraction(x) for x in v]
    top = max((abs(x) for x in v), default=Fraction(0))
    if top == 0:
        return v
    scale = _bits_scale(top, bits)
    return [Fraction(round(x * scale)) / scale if x else x for x in v]


def _round_decimal(x: Fraction, digits: int, ceil: bool) -> Fraction:
    if x == 0:
        return Fraction(0)
    mag = math.floor(math.log10(abs(float(x)))) if abs(float(x)) > 0 else -300
    unit = Fraction(10) ** (mag - digits + 1)
    k = x / unit
    n = math.ceil(k) if ceil else math.floor(k)
    return n * unit


def up(x: Fraction, digits: int = 12) -> Fraction:
    """Smallest ``digits``-significant-decimal rational ``>= x``.

    Examples
    --------
    >>> up(Fraction(1, 3), 3), down(Fraction(1, 3), 3)
    (Fraction(167, 500), Fraction(333, 1000))
    """
    return _round_decimal(Fraction(x), digits, ceil=True)


def down(x: Fraction, digits: int = 12) -> Fraction:
    """Largest ``digits``-significant-decimal rational ``<= x``."""
    return _round_decimal(Fraction(x), digits, ceil=False)


def qs(x: Fraction | int) -> str:
    """A rational as the generator writes it: ``"-7399/1000"``, ``"3"``.

    Examples
    --------
    >>> qs(Fraction(-7399, 1000)), qs(3)
    ('-7399/1000', '3')
    """
    x = Fraction(x)
    return str(x.numerator) if x.denominator == 1 else f"{x.numerator}/{x.denominator}"


def parse_q(s: str) -> Fraction:
    """Inverse of :func:`qs` (strict: integers or ``p/q``, no decimals or exponents)."""
    if not isinstance(s, str):
        raise TypeError(f"expected a rational string such as \"-7399/1000\", got {s!r}")
    num, slash, den = s.partition("/")
    digits = num[1:] if num.startswith("-") else num
    if not (digits.isascii() and digits.isdigit()) or (
            slash and not (den.isascii() and den.isdigit() and int(den) > 0)):
        raise ValueError(f"expected a rational string such as \"-7399/1000\", got {s!r}")
    return Fraction(int(num), int(den)) if slash else Fraction(int(num))


def float_down(r: Fraction | int) -> float:
    """The largest double ``<= r``.

    Examples
    --------
    >>> Fraction(float_down(Fraction(1, 10))) <= Fraction(1, 10) < Fraction(0.1)
    True
    >>> float_down(Fraction(1, 2))
    0.5
    """
    f = float(Fraction(r))
    if Fraction(f) > r:
        f = math.nextafter(f, -math.inf)
    return f


def float_up(r: Fraction | int) -> float:
    """The smallest double ``>= r``.

    Examples
    --------
    >>> Fraction(float_up(Fraction(1, 3))) >= Fraction(1, 3)
    True
    """
    f = float(Fraction(r))
    if Fraction(f) < r:
        f = math.nextafter(f, math.inf)
    return f


def to_sympy(x: Fraction | int) -> sympy.Rational:
    """A rational as a sympy Rational (exactly).

    Examples
    --------
    >>> to_sympy(Fraction(-3, 4))
    -3/4
    """
    x = Fraction(x)
    return sympy.Rational(x.numerator, x.denominator)


def from_sympy(r: Any) -> Fraction:
    """A sympy rational (or anything ``sympy.Rational`` takes exactly) as a Fraction.

    Examples
    --------
    >>> from_sympy(sympy.Rational(49, 5)), from_sympy(sympy.Integer(-2))
    (Fraction(49, 5), Fraction(-2, 1))
    """
    if not isinstance(r, sympy.Rational):
        r = sympy.Rational(r)
    return Fraction(int(r.p), int(r.q))


def to_arb(x: Any) -> arb:
    """The arb ball of a rational (a Fraction, an int or a sympy Rational): exact when
    representable, else arb's tight enclosure at the current precision."""
    if isinstance(x, Fraction):
        return arb(fmpq(x.numerator, x.denominator))
    if isinstance(x, int | np.integer):
        return arb(int(x))
    return arb(fmpq(int(x.p), int(x.q)))


def arb_hull(lo: Any, hi: Any) -> arb:
    """An arb ball containing the rational interval ``[lo, hi]``."""
    return to_arb(lo).union(to_arb(hi))


def arb_to_fraction(x: arb) -> Fraction:
    """The exact value of an exact arb (a midpoint, a radius, an endpoint).

    Examples
    --------
    >>> arb_to_fraction(to_arb(Fraction(3, 8)))
    Fraction(3, 8)
    """
    m, e = x.man_exp()
    return Fraction(int(m)) * Fraction(2) ** int(e)
