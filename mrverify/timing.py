"""Periods as whole multiples of a base period: one check, one tolerance.

Periods computed at run time (``1 / rate_hz``, a planner's ``period``) are
floats, so ``0.05 / 0.001`` is ``50.00000000000001``. Every "is this a whole
number of low-level steps?" question in the package goes through
:func:`whole_steps`, with the single relative tolerance :data:`TIME_RTOL`.
(The design loader checks the periods a design file states exactly, on their
decimal text; see :mod:`mrverify.design.load`.)
"""

from __future__ import annotations

import math

from mrverify.errors import BadInput

__all__ = ["TIME_RTOL", "ceil_steps", "same_time", "whole_steps"]

#: Relative tolerance of every comparison of times and periods.
TIME_RTOL = 1e-9


def whole_steps(period: float, base: float, *, what: str = "period",
                base_name: str = "the low-level period") -> int:
    """The integer ``m >= 1`` with ``period = m * base`` (to :data:`TIME_RTOL`).

    Raises
    ------
    BadInput
        Naming ``what`` when ``period`` is not positive and finite, or not a
        whole multiple of ``base``.

    Examples
    --------
    >>> whole_steps(0.05, 0.001)
    50
    >>> whole_steps(1 / 3, 0.001)
    Traceback (most recent call last):
    ...
    mrverify.errors.BadInput: period 0.333333 s: expected a positive whole multiple of the low-level period 0.001 s (ratio 333.333)
    """
    p, b = float(period), float(base)
    if not (math.isfinite(p) and p > 0 and math.isfinite(b) and b > 0):
        raise BadInput(f"{what} {p:g} s: expected a positive finite multiple of a positive "
                       f"base period; got base {b:g} s")
    ratio = p / b
    m = round(ratio)
    if m < 1 or abs(ratio - m) > TIME_RTOL * max(1.0, ratio):
        raise BadInput(f"{what} {p:g} s: expected a positive whole multiple of {base_name} "
                       f"{b:g} s (ratio {ratio:.6g})")
    return int(m)


def same_time(a: float, b: float) -> bool:
    """Whether two times agree to :data:`TIME_RTOL` (relative to the larger, at least 1 s)."""
    return abs(a - b) <= TIME_RTOL * max(1.0, abs(a), abs(b))


def ceil_steps(t: float, base: float) -> int:
    """The smallest integer ``j`` with ``j * base >= t`` (up to :data:`TIME_RTOL`).

    Examples
    --------
    >>> ceil_steps(0.5, 0.1), ceil_steps(0.55, 0.1)
    (5, 6)
    """
    ratio = float(t) / float(base)
    return int(math.ceil(ratio - TIME_RTOL * max(1.0, abs(ratio))))
