"""Small exact linear algebra on lists of Fractions, and elementwise rational balls.

A :class:`Ball` is a matrix of intervals ``[C - R, C + R]`` with rational centre
``C`` and radius ``R >= 0``; products with rational vectors are exact
(``c' M`` lies in ``c'C ± |c|'R``), so everything the generator re-verifies on
its side is decided in rationals.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np

__all__ = ["Ball", "dot", "mat_abs", "mat_add", "mat_mul", "row_times", "vec_abs"]

ZERO = Fraction(0)


def dot(a: list, b: list) -> Fraction:
    """Exact inner product."""
    return sum((x * y for x, y in zip(a, b, strict=True) if x and y), ZERO)


def vec_abs(v: list) -> list:
    return [abs(x) for x in v]


def mat_abs(M: list) -> list:
    return [[abs(x) for x in row] for row in M]


def mat_add(P: list, Q: list) -> list:
    return [[a + b for a, b in zip(r, s, strict=True)] for r, s in zip(P, Q, strict=True)]


def mat_mul(P: list, Q: list) -> list:
    cols = list(zip(*Q, strict=True))
    return [[dot(row, list(c)) for c in cols] for row in P]


def row_times(v: list, M: list) -> list:
    """Exact ``v' M``."""
    out = [ZERO] * len(M[0])
    for x, row in zip(v, M, strict=True):
        if x:
            for j, y in enumerate(row):
                if y:
                    out[j] += x * y
    return out


@dataclass(frozen=True)
class Ball:
    """Elementwise ball ``{M : |M - centre| <= radius}`` of rational matrices."""

    centre: list
    radius: list

    def float_centre(self) -> np.ndarray:
        return np.array([[float(x) for x in row] for row in self.centre])

    def row_image(self, mid: list, rad: list) -> tuple[list, list]:
        """Ball of ``v' M`` over ``v ∈ mid ± rad`` and ``M`` in this ball (exact, outer)."""
        m = row_times(mid, self.centre)
        absm = vec_abs(mid)
        r = row_times(absm, self.radius)
        if any(rad):
            r1 = row_times(rad, mat_abs(self.centre))
            r2 = row_times(rad, self.radius)
            r = [a + b + c for a, b, c in zip(r, r1, r2, strict=True)]
        return m, r

    def col_image(self, mid: list, rad: list) -> tuple[list, list]:
        """Ball of ``M v`` over ``v ∈ mid ± rad`` and ``M`` in this ball."""
        m = [dot(row, mid) for row in self.centre]
        r = [dot(row, vec_abs(mid)) for row in self.radius]
        if any(rad):
            r = [a + dot(row_c, rad) + dot(row_r, rad)
                 for a, row_c, row_r in zip(r, mat_abs(self.centre), self.radius, strict=True)]
        return m, r
