"""Exact numbers for the certificate generator (floats propose, rationals decide).

* :func:`design_number` / :func:`design_array`: the design file's numbers as
  :class:`~fractions.Fraction`. They read ``design.exact`` (the file's decimals
  parsed exactly, keyed by dotted key) when the loader provides it; otherwise the
  shortest decimal of the float (``Fraction(repr(x))``), which is the literal the
  user wrote for every short decimal the example designs use. This is the one
  place that choice is made.
* :func:`q` (a float exactly), :func:`dyadic` (a float rounded to a short
  dyadic rational), :func:`up` / :func:`down` (a rational rounded outward to a
  short decimal), :func:`qs` / :func:`parse_q` (the certificate's ``"p/q"``
  strings).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from fractions import Fraction
from typing import Any

import numpy as np

__all__ = ["design_array", "design_number", "down", "dyadic", "parse_q", "q", "qs", "qvec",
           "qmat", "round_bits", "up"]


def q(x: Any) -> Fraction:
    """The exact rational value of a float (or int, or Fraction)."""
    if isinstance(x, Fraction):
        return x
    if isinstance(x, int | np.integer):
        return Fraction(int(x))
    v = float(x)
    if not math.isfinite(v):
        raise ValueError(f"expected a finite number, got {x!r}")
    return Fraction(v)


def qvec(v: Any) -> list[Fraction]:
    """Exact rationals of a float vector."""
    return [q(x) for x in np.asarray(v, dtype=float).reshape(-1)]


def qmat(M: Any) -> list[list[Fraction]]:
    """Exact rationals of a float matrix (a 1-D array is one row)."""
    return [[q(x) for x in row] for row in np.atleast_2d(np.asarray(M, dtype=float))]


def _decimal(x: float) -> Fraction:
    if not math.isfinite(x):
        raise ValueError(f"expected a finite number, got {x!r}")
    return Fraction(repr(float(x)))


def design_number(design: Any, key: str, value: float) -> Fraction:
    """The number the design file wrote at ``key`` (``value`` is the loaded float)."""
    exact = getattr(design, "exact", None)
    if isinstance(exact, Mapping) and key in exact:
        got = exact[key]
        if isinstance(got, Fraction | int):
            return Fraction(got)
    return _decimal(float(value))


def design_array(design: Any, key: str, values: Any) -> list:
    """Nested lists of the numbers the design file wrote at ``key`` (same shape as ``values``).

    ``design.exact`` may hold the whole array under ``key`` or its entries under
    ``key.i`` / ``key.i.j``; entries not found fall back to the float's decimal.
    """
    arr = np.asarray(values, dtype=float)
    exact = getattr(design, "exact", None)
    whole = exact.get(key) if isinstance(exact, Mapping) else None

    def pick(idx: tuple, x: float) -> Fraction:
        node = whole
        for i in idx:
            if isinstance(node, list | tuple) and i < len(node):
                node = node[i]
            else:
                node = None
                break
        if isinstance(node, Fraction | int):
            return Fraction(node)
        dotted = ".".join([key, *map(str, idx)])
        return design_number(design, dotted, x)

    if arr.ndim == 0:
        return pick((), float(arr))
    if arr.ndim == 1:
        return [pick((i,), float(x)) for i, x in enumerate(arr)]
    return [[pick((i, j), float(x)) for j, x in enumerate(row)] for i, row in enumerate(arr)]


def dyadic(x: float, bits: int = 52) -> Fraction:
    """``x`` rounded to ``bits`` significant bits, as an exact rational (0 stays 0)."""
    if x == 0 or not math.isfinite(x):
        return Fraction(0) if x == 0 else q(x)
    m, e = math.frexp(float(x))
    scale = 2 ** bits
    return Fraction(round(m * scale)) * Fraction(2) ** (e - bits)


def round_bits(x: Fraction, bits: int) -> Fraction:
    """``x`` rounded to ``bits`` significant bits (nearest), exactly, as a dyadic rational."""
    x = Fraction(x)
    if x == 0:
        return x
    e = abs(x.numerator).bit_length() - abs(x.denominator).bit_length()
    scale = Fraction(2) ** (bits - e)
    return Fraction(round(x * scale)) / scale


def _round(x: Fraction, digits: int, ceil: bool) -> Fraction:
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
    return _round(Fraction(x), digits, ceil=True)


def down(x: Fraction, digits: int = 12) -> Fraction:
    """Largest ``digits``-significant-decimal rational ``<= x``."""
    return _round(Fraction(x), digits, ceil=False)


def qs(x: Fraction | int) -> str:
    """A rational as the certificate writes it: ``"-7399/1000"``, ``"3"``.

    Examples
    --------
    >>> qs(Fraction(-7399, 1000)), parse_q("-7399/1000") == Fraction(-7399, 1000)
    ('-7399/1000', True)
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
