"""Rational numbers: conversions, the ``"p/q"`` text and outward rounding.

A float is an exact rational, so :func:`to_fraction` loses nothing; a
non-finite float has no rational value and raises
:class:`mrverify.errors.SetError` (a ``ValueError``). :func:`shortest_decimal`
is the other reading of a float: the rational of its shortest decimal text,
the literal a user typed (``0.1 -> 1/10``).

Rounding is outward and exact: :func:`up` / :func:`down` to a number of
significant decimals, :func:`round_bits` / :func:`dyadic` to a number of
significant bits, :func:`bounded_denominator` to the nearest rational of
bounded denominator (a short proposal, not a bound).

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
    "arb_hull", "arb_to_fraction", "bounded_denominator", "down", "dyadic", "from_sympy",
    "parse_q", "qs", "round_bits", "shortest_decimal", "to_arb", "to_fraction", "to_fractions",
    "to_sympy", "up",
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
    """The arb ball of a rational (a Fraction or a sympy Rational): exact when representable,
    else arb's tight enclosure at the current precision."""
    if isinstance(x, Fraction):
        return arb(fmpq(x.numerator, x.denominator))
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
