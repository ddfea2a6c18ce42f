"""Rational upper bounds of the ellipsoid's support, for ``S_e_outer.kind = "exact"``.

h(M S_e, c) = sqrt(c' M Q_e^{-1} M' c) for S_e = {e : e' Q_e e <= 1}. For a direction
d = M' c known exactly, :func:`sqrt_up` gives a short rational u >= 0 with
u^2 >= d' Q_e^{-1} d, checked in rationals. For a ball d ∈ m ± r (the stated enclosure
of A_K), the triangle inequality of the norm ||x|| = sqrt(x' Q_e^{-1} x) gives
sqrt(d' Q_e^{-1} d) <= ||m|| + Σ_i r_i ||e_i||, each term bounded above in rationals.
"""

from __future__ import annotations

import math
from fractions import Fraction

from mrverify.exact import ZERO, dot, inverse, up

__all__ = ["EllipsoidSupport", "sqrt_up"]


def sqrt_up(x: Fraction, digits: int = 12) -> Fraction:
    """A ``digits``-significant-decimal rational ``u >= 0`` with ``u^2 >= x`` (exact check).

    Examples
    --------
    >>> u = sqrt_up(Fraction(2)); u * u >= 2, float(u) - 2 ** 0.5 < 1e-10
    (True, True)
    """
    if x <= 0:
        return ZERO
    u = up(Fraction(math.sqrt(float(x))), digits)
    while u * u < x:
        u = up(u * (1 + Fraction(1, 10 ** (digits - 1))), digits)
    return u


class EllipsoidSupport:
    """Q_e^{-1} (exact) and the support bounds of S_e along exact or ball directions."""

    #: relative margin on ball bounds, so that the checker's own arb enclosure of A_K
    #: (not the generator's ball) is covered as well
    MARGIN = Fraction(1, 10 ** 9)

    def __init__(self, Q_e: list):
        self.Qinv = inverse(Q_e)
        self.roots = [sqrt_up(self.Qinv[i][i]) for i in range(len(Q_e))]

    def quad(self, d: list) -> Fraction:
        """``d' Q_e^{-1} d`` exactly."""
        return dot(d, [dot(row, d) for row in self.Qinv])

    def exact(self, d: list) -> Fraction:
        """Upper bound of ``sqrt(d' Q_e^{-1} d)`` for an exact ``d``."""
        return sqrt_up(self.quad(d))

    def ball(self, mid: list, rad: list) -> Fraction:
        """Upper bound of ``sqrt(d' Q_e^{-1} d)`` over every ``d`` with ``|d - mid| <= rad``."""
        s = sqrt_up(self.quad(mid)) + sum((r * t for r, t in zip(rad, self.roots, strict=True)
                                          if r), ZERO)
        return up(s * (1 + self.MARGIN)) if s and any(rad) else s
