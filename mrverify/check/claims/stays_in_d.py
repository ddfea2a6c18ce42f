"""Checker: does the closed loop keep x in the verification domain D (Theorem 1's deduction)?

Between two planner updates, t = t_k + s with s in [0, T], the plant state is
x(t) = x_bar(t) + e(t): the planner's state starts at the measured one (the reset is the
identity, so x_bar(t_k) = x(t_k)) and follows x_bar_dot = A x_bar + B v with v held, and
h_e(e(t)) >= 0 (e in S_e, an ellipsoid). Theorem 1's other conclusions give x(t_k) in X
(the planner's tightened rows at k = 0, s_0 >= 0) and v in V. So up to the first time x
leaves D,

    x(t_k + s) ∈ e^{As} X ⊕ Γ(s) V ⊕ S_e,    Γ(s) = ∫_0^s e^{Aτ} dτ B.

The checker encloses [[e^{As}, Γ(s)], [0, I]] = exp([[A, B], [0, 0]] s) in arb over each of
:data:`PIECES` equal pieces of [0, T] (s a ball covering the piece), bounds X and V by the
boxes their ±e_i rows give, S_e by sqrt((Q_e^-1)_ii) (Q_e^-1 exact), and requires every
coordinate's bound strictly inside D. Then x(t) lies in the interior of D at every time up to
the first exit, so there is none: "the closed loop keeps x in D" is proved, not trusted.

Derived from ``data`` only (A, B, T, the reset, Q_e, the rows of X and V, D: every one
compared with the design before any claim is checked); nothing of the certificate is read.
Where the reset is not the identity, S_e is not an ellipsoid, or X or V has no bound along
some ±e_i, the item stays trusted. Shares no code with the generator.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any

from flint import arb, arb_mat, fmpq, fmpq_mat

from mrverify.check._exact import PREC, precision

__all__ = ["PIECES", "decide"]

#: Equal pieces of the planner period (fixed: the checker does not search).
PIECES = 128


def _box(A, b, n: int) -> tuple[list, list] | None:
    """Per coordinate the least upper bound among rows e_i and the greatest lower among -e_i
    (X ⊆ this box: other rows only cut it), or None where some side has no such row."""
    up: list[Fraction | None] = [None] * n
    lo: list[Fraction | None] = [None] * n
    for row, rhs in zip(A, b, strict=True):
        nz = [j for j, v in enumerate(row) if v != 0]
        if len(nz) != 1 or abs(row[nz[0]]) != 1:
            continue
        j = nz[0]
        if row[j] == 1:
            up[j] = rhs if up[j] is None else min(up[j], rhs)
        else:
            lo[j] = -rhs if lo[j] is None else max(lo[j], -rhs)
    if any(v is None for v in up + lo) or any(a > b_ for a, b_ in zip(lo, up, strict=True)):
        return None
    return lo, up


def _ab(x: Fraction) -> arb:
    return arb(fmpq(x.numerator, x.denominator))


def decide(data: Any) -> tuple[bool, str]:
    """``(proved, why)`` for the checker's ``ExactData`` ``data`` (see the module docstring)."""
    n, d = data.n, data.d
    eye = [[Fraction(int(i == j)) for j in range(n)] for i in range(n)]
    if [list(r) for r in data.reset_T] != eye or any(p != 0 for p in data.reset_p):
        return False, "the reset is not the identity"
    if data.Q_e is None:
        return False, "S_e is not an ellipsoid"
    X = _box(data.X_A, data.X_b, n)
    V = _box(data.V_A, data.V_b, d)
    if X is None or V is None:
        return False, "X or V is not bounded along every coordinate by its own rows"
    Q = fmpq_mat(n, n, [fmpq(v.numerator, v.denominator) for row in data.Q_e for v in row])
    Qi = Q.inv()
    with precision(PREC):
        w = [arb(Qi[i, i]).sqrt() for i in range(n)]
        xm = [_ab((a + b) / 2) for a, b in zip(*X, strict=True)]
        xr = [_ab((b - a) / 2) for a, b in zip(*X, strict=True)]
        vm = [_ab((a + b) / 2) for a, b in zip(*V, strict=True)]
        vr = [_ab((b - a) / 2) for a, b in zip(*V, strict=True)]
        size = n + d
        M = arb_mat(size, size)
        for i in range(n):
            for j in range(n):
                M[i, j] = _ab(data.A[i][j])
            for j in range(d):
                M[i, n + j] = _ab(data.B[i][j])
        for k in range(PIECES):
            s = _ab(data.T * k / PIECES).union(_ab(data.T * (k + 1) / PIECES))
            E = (M * s).exp()
            for i in range(n):
                centre, spread = arb(0), w[i]
                for j in range(n):
                    centre += E[i, j] * xm[j]
                    spread += abs(E[i, j]) * xr[j]
                for j in range(d):
                    centre += E[i, n + j] * vm[j]
                    spread += abs(E[i, n + j]) * vr[j]
                if not (centre + spread < _ab(data.dom_hi[i]) and centre - spread > _ab(data.dom_lo[i])):
                    return False, (f"the reach of one planner period along {data.states[i]} is not "
                                   f"proved strictly inside D (piece {k} of {PIECES})")
    return True, (f"e^(As) X + Γ(s) V + S_e lies strictly inside D for s in [0, T] "
                  f"({PIECES} pieces, arb)")
