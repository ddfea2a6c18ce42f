"""Directed rounding for the few quantities that decide soundness.

Every float is an exact rational, so a bound such as ``max_j a_i . v_j`` can
be computed exactly with :class:`fractions.Fraction` and then rounded in the
safe direction.  To keep this fast, the float products are first bracketed
with the a-priori error bound ``|fl(a.v) - a.v| <= gamma_{n+2} |a|.|v|``
(Higham, *Accuracy and Stability of Numerical Algorithms*, eq. 3.5), and only
the candidates that may attain the maximum are evaluated exactly.  Results
are therefore the correctly rounded-up value of the exact maximum: exact
whenever it is representable (so ``[-1, 1]^2 - [-1, 1]^2`` is exactly
``{0}``), and never below it.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

__all__ = [
    "max_dot", "max_dot_up", "l1_up", "mul_up", "float_up", "float_down",
    "sub_down", "sub_up", "add_up", "add_down", "sum_error", "matmul_error", "violates",
]

_U = np.finfo(float).eps / 2.0
_TINY = np.finfo(float).tiny


def float_up(x: Fraction) -> float:
    """Smallest float ``>= x`` (``float(Fraction)`` rounds to nearest)."""
    f = float(x)
    if Fraction(f) < x:
        f = float(np.nextafter(f, np.inf))
    return f


def float_down(x: Fraction) -> float:
    """Largest float ``<= x``."""
    f = float(x)
    if Fraction(f) > x:
        f = float(np.nextafter(f, -np.inf))
    return f


def _gamma(n: int) -> float:
    k = n + 2
    return k * _U / (1.0 - k * _U)


def max_dot(A: np.ndarray, V: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Down- and up-rounded ``max_j A[i] . V[j]`` for each row ``i``.

    Parameters
    ----------
    A : (m, n) finite float array
    V : (k, n) finite float array

    Returns
    -------
    lo, hi : (m,) arrays, the largest float ``<=`` and the smallest float
    ``>=`` the exact maximum (both ``-inf`` if ``V`` is empty).
    """
    m, n = A.shape
    if V.shape[0] == 0:
        return np.full(m, -np.inf), np.full(m, -np.inf)
    if m == 0:
        return np.zeros(0), np.zeros(0)
    D = A @ V.T
    E = _gamma(n) * (np.abs(A) @ np.abs(V).T) * (1.0 + 4.0 * _U) + n * _TINY
    lower_best = np.max(D - E, axis=1)
    lo = np.empty(m)
    hi = np.empty(m)
    for i in range(m):
        cand = np.nonzero(D[i] + E[i] >= lower_best[i])[0]
        a = [Fraction(x) for x in A[i].tolist()]
        best = max(
            sum((ai * Fraction(vj) for ai, vj in zip(a, V[j].tolist(), strict=True)), Fraction(0))
            for j in cand
        )
        lo[i] = float_down(best)
        hi[i] = float_up(best)
    return lo, hi


def max_dot_up(A: np.ndarray, V: np.ndarray) -> np.ndarray:
    """Smallest float ``>= max_j A[i] . V[j]`` (exact) for each row ``i``; see :func:`max_dot`."""
    return max_dot(A, V)[1]


def l1_up(C: np.ndarray) -> np.ndarray:
    """Upper-rounded ``||C[i]||_1`` for each row."""
    return max_dot_up(np.abs(C), np.ones((1, C.shape[1])))


def mul_up(r: float, x: np.ndarray) -> np.ndarray:
    """Elementwise smallest float ``>= r * x`` for ``r >= 0`` (``0 * inf`` is 0)."""
    if r == 0.0:
        return np.zeros(x.shape)
    return np.array([float_up(Fraction(r) * Fraction(xi)) if np.isfinite(xi) else xi
                     for xi in x.tolist()])


def sum_error(X: np.ndarray, Y: np.ndarray) -> tuple[np.ndarray, float]:
    """``S = X + Y`` (broadcast) and the exact max rounding error ``max |S - (X + Y)|``.

    Uses Knuth's TwoSum, which recovers the rounding error of a float addition
    exactly (barring overflow).
    """
    S = X + Y
    bp = S - X
    e = (X - (S - bp)) + (Y - bp)
    return S, float(np.max(np.abs(e), initial=0.0))


def matmul_error(V: np.ndarray, M: np.ndarray, *, exact_limit: int = 200_000) -> tuple[np.ndarray, float]:
    """``W = V @ M.T`` and a bound on ``max |W - exact|`` (exact when the problem is small)."""
    W = V @ M.T
    k, n = V.shape
    p = M.shape[0]
    if W.size == 0:
        return W, 0.0
    if k * p * n > exact_limit:
        bound = _gamma(n) * (np.abs(V) @ np.abs(M).T) * (1.0 + 4.0 * _U) + n * _TINY
        return W, float(np.nextafter(bound.max(), np.inf))
    Mf = [[Fraction(x) for x in row] for row in M.tolist()]
    worst = Fraction(0)
    for v, w in zip(V.tolist(), W.tolist(), strict=True):
        fv = [Fraction(x) for x in v]
        for row, wj in zip(Mf, w, strict=True):
            d = abs(Fraction(wj) - sum((x * y for x, y in zip(row, fv, strict=True)), Fraction(0)))
            worst = max(worst, d)
    return W, float_up(worst)


def _directed(b: np.ndarray, t: np.ndarray, rnd) -> np.ndarray:
    out = np.empty(np.shape(b))
    for i, (bi, ti) in enumerate(zip(np.ravel(b).tolist(), np.ravel(t).tolist(), strict=True)):
        if np.isfinite(bi) and np.isfinite(ti):
            out[i] = rnd(Fraction(bi) + Fraction(ti))
        else:
            out[i] = bi + ti
            if np.isnan(out[i]):
                raise ValueError("undefined sum of opposite infinities")
    return out


def sub_down(b: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Elementwise largest float ``<= b - h`` (exact); ``b - inf = -inf``, ``b + inf = inf``."""
    return _directed(b, -np.asarray(h, dtype=float), float_down)


def add_up(b: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Elementwise smallest float ``>= b + t`` (exact)."""
    return _directed(b, t, float_up)


def sub_up(b: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Elementwise smallest float ``>= b - h`` (exact), infinities as in :func:`sub_down`."""
    return -add_down(-b, h)


def add_down(b: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Elementwise largest float ``<= b + t`` (exact)."""
    return _directed(b, t, float_down)


def violates(A: np.ndarray, b: np.ndarray, X: np.ndarray) -> np.ndarray:
    """For each point ``X[j]``: whether some row has ``A[i] . X[j] > b[i]`` exactly.

    Float products decide whenever the a-priori error bound allows; the rest
    are decided in rationals.
    """
    k, n = X.shape
    if A.shape[0] == 0 or k == 0:
        return np.zeros(k, dtype=bool)
    D = X @ A.T
    E = _gamma(n) * (np.abs(X) @ np.abs(A).T) * (1.0 + 4.0 * _U) + n * _TINY
    out = np.any(D - E > b, axis=1)
    unsure = ~out & np.any(D + E > b, axis=1)
    for j in np.nonzero(unsure)[0]:
        xs = [Fraction(x) for x in X[j].tolist()]
        for i in np.nonzero(D[j] + E[j] > b)[0]:
            lhs = sum((Fraction(a) * x for a, x in zip(A[i].tolist(), xs, strict=True)), Fraction(0))
            if lhs > Fraction(float(b[i])):
                out[j] = True
                break
    return out
