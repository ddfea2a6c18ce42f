"""Rigorous enclosures of the discrete planning model, from exact rationals.

``A_bar = e^{A T}`` and ``B_bar = ∫_0^T e^{A s} ds B`` are the blocks of
``exp([[A, B], [0, 0]] T)`` (Van Loan). python-flint's ``arb_mat.exp`` returns
balls that contain the exact exponential of the exact input (the input is
built with ``arb(fmpq(p, q))``, so no decimal rounding enters).
``A_K = T_r (A_bar + B_bar K)`` and ``B_K = T_r B_bar`` follow in ball
arithmetic.

Examples
--------
>>> from fractions import Fraction as F
>>> enc = enclose(((F(0),),), ((F(1),),), F(1, 2), ((F(1),),), ((F(-1),),))
>>> str(enc.A_K[0, 0])
'0.500000000000000'
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from flint import arb_mat

from mrverify.check._exact import Mat, arb_matrix, precision

__all__ = ["Enclosure", "enclose", "contains"]


@dataclass(frozen=True)
class Enclosure:
    """Ball matrices containing the exact A_bar, B_bar, A_K, B_K."""

    A_bar: arb_mat
    B_bar: arb_mat
    A_K: arb_mat
    B_K: arb_mat


def enclose(A: Mat, B: Mat, T: Fraction, reset_T: Mat, K: Mat) -> Enclosure:
    n, d = len(A), len(B[0]) if B else 0
    with precision():
        M = arb_mat(n + d, n + d)
        for i in range(n):
            for j in range(n):
                M[i, j] = arb_matrix(((A[i][j] * T,),))[0, 0]
            for j in range(d):
                M[i, n + j] = arb_matrix(((B[i][j] * T,),))[0, 0]
        E = M.exp()
        A_bar, B_bar = arb_mat(n, n), arb_mat(n, d)
        for i in range(n):
            for j in range(n):
                A_bar[i, j] = E[i, j]
            for j in range(d):
                B_bar[i, j] = E[i, n + j]
        Tr = arb_matrix(reset_T)
        A_K = Tr * (A_bar + B_bar * arb_matrix(K))
        B_K = Tr * B_bar
    return Enclosure(A_bar, B_bar, A_K, B_K)


def contains(center: Mat, radius: Mat, M: arb_mat) -> tuple[int, int] | None:
    """None when every ball M[i, j] lies in center ± radius; else the first (i, j) outside."""
    from mrverify.check._exact import CheckFailure, lower, upper

    if len(center) != M.nrows() or len(radius) != M.nrows() or any(
            len(c) != M.ncols() or len(r) != M.ncols() for c, r in zip(center, radius, strict=True)):
        return (0, 0)                      # shapes are parse_data's; never trust them here
    for i in range(M.nrows()):
        for j in range(M.ncols()):
            if radius[i][j] < 0:           # the schema's non-negative pattern, checked again
                return (i, j)
            try:
                lo, hi = lower(M[i, j]), upper(M[i, j])
            except CheckFailure:
                return (i, j)
            if lo < center[i][j] - radius[i][j] or hi > center[i][j] + radius[i][j]:
                return (i, j)
    return None
