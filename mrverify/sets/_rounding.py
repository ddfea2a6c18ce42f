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

import math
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


_SPLIT = 134217729.0  # 2^27 + 1 (Dekker)
_SAFE_LO, _SAFE_HI = 2.0**-450, 2.0**450  # TwoProduct is exact for factors in this range


def _dots_directed(P: np.ndarray, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Row-wise ``P[j] . Q[j]`` rounded down and up, exactly.

    Each product is split exactly into two floats (Dekker's TwoProduct);
    ``math.fsum`` returns the correctly rounded sum of those ``2n`` floats,
    i.e. of the exact dot product, and the sign of a second ``fsum`` of the
    residual says which way it was rounded.  Rows whose products leave the
    range where TwoProduct is exact fall back to rationals.
    """
    with np.errstate(all="ignore"):
        prod = P * Q
        ca, cb = _SPLIT * P, _SPLIT * Q
        ah, bh = ca - (ca - P), cb - (cb - Q)
        al, bl = P - ah, Q - bh
        err = ((ah * bh - prod) + ah * bl + al * bh) + al * bl
    aP, aQ = np.abs(P), np.abs(Q)
    zero = (aP == 0.0) | (aQ == 0.0)
    ranged = (aP >= _SAFE_LO) & (aP <= _SAFE_HI) & (aQ >= _SAFE_LO) & (aQ <= _SAFE_HI)
    safe = np.all(zero | ranged, axis=1)
    terms = np.concatenate([prod, err], axis=1).tolist()
    lo = np.empty(P.shape[0])
    hi = np.empty(P.shape[0])
    for j, row in enumerate(terms):
        if safe[j]:
            r = math.fsum(row)
            res = math.fsum(row + [-r])
            lo[j] = r if res >= 0 else float(np.nextafter(r, -np.inf))
            hi[j] = r if res <= 0 else float(np.nextafter(r, np.inf))
        else:
            x = sum((Fraction(a) * Fraction(b) for a, b in zip(P[j].tolist(), Q[j].tolist(),
                                                               strict=True)), Fraction(0))
            lo[j], hi[j] = float_down(x), float_up(x)
    return lo, hi


def max_dot(A: np.ndarray, V: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Down- and up-rounded ``max_j A[i] . V[j]`` for each row ``i``.

    Parameters
    ----------
    A : (m, n) finite float array
    V : (k, n) finite float array

    Returns
    -------
    lo, hi : (m,) arrays, the largest float ``<=`` and the smallest float
    ``>=`` the exact maximum (both ``-inf`` if ``V`` is empty).  Rounding is
    monotone, so these are the maxima of the rounded candidates.
    """
    m, n = A.shape
    if V.shape[0] == 0:
        return np.full(m, -np.inf), np.full(m, -np.inf)
    if m == 0:
        return np.zeros(0), np.zeros(0)
    D = A @ V.T
    E = _gamma(n) * (np.abs(A) @ np.abs(V).T) * (1.0 + 4.0 * _U) + n * _TINY
    lower_best = np.max(D - E, axis=1)
    rows, cols = np.nonzero(D + E >= lower_best[:, None])
    clo, chi = _dots_directed(A[rows], V[cols])
    lo = np.full(m, -np.inf)
    hi = np.full(m, -np.inf)
    np.maximum.at(lo, rows, clo)
    np.maximum.at(hi, rows, chi)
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
    are decided exactly (``A[i] . x > b[i]`` iff its upward rounding is).
    """
    k, n = X.shape
    if A.shape[0] == 0 or k == 0:
        return np.zeros(k, dtype=bool)
    D = X @ A.T
    E = _gamma(n) * (np.abs(X) @ np.abs(A).T) * (1.0 + 4.0 * _U) + n * _TINY
    out = np.any(D - E > b, axis=1)
    pts, rows = np.nonzero(~out[:, None] & (D + E > b))
    if pts.size:
        _, up = _dots_directed(X[pts], A[rows])
        np.logical_or.at(out, pts[up > b[rows]], True)
    return out
