"""Directed rounding: the float quantities that decide soundness, rounded the safe way.

Every float is an exact rational, so ``a + b`` or ``max_j a_i . v_j`` has an
exact value; the functions here return the nearest float on the documented
side of it. Sums use Knuth's TwoSum (the rounding error of a float addition
is itself a float, recovered exactly); dot products are bracketed with the
a-priori bound ``|fl(a.v) - a.v| <= gamma_{n+2} |a|.|v|`` (Higham, *Accuracy
and Stability of Numerical Algorithms*, eq. 3.5) and the candidates that may
attain a maximum are evaluated exactly (Dekker's TwoProduct and
``math.fsum``, or rationals out of TwoProduct's range).

One behaviour on special values, everywhere in this module:

* Inputs are extended reals: ``±inf`` is a value (``b - inf = -inf``,
  ``b + inf = inf``; bounds of unbounded sets are infinite).
* NaN input, and the undefined sum of opposite infinities, raise
  :class:`mrverify.errors.SetError` naming the operation. No function returns NaN.
* A finite result beyond the float range rounds as IEEE directed rounding
  does: upward it is ``+inf`` above the range and ``-max`` below it.
* Subnormals are ordinary floats (TwoSum is exact with gradual underflow).
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

from mrverify.errors import SetError

__all__ = [
    "U", "TINY", "gamma", "dot_error_bound", "float_up", "float_down",
    "add_up", "add_down", "sub_up", "sub_down", "mul_up", "max_dot", "max_dot_up", "l1_up",
    "sum_error", "matmul_error", "violates",
]

#: Unit roundoff of IEEE double (2**-53).
U = np.finfo(float).eps / 2.0
#: Smallest positive normal double.
TINY = np.finfo(float).tiny
_MAX = float(np.finfo(float).max)
_QMAX = Fraction(_MAX)


def gamma(k: int) -> float:
    """Higham's ``gamma_k = k u / (1 - k u)`` (the relative error bound of a k-term dot product).

    Examples
    --------
    >>> bool(gamma(1) > U)
    True
    """
    return k * U / (1.0 - k * U)


def dot_error_bound(absA: np.ndarray, absB: np.ndarray, n: int) -> np.ndarray:
    """Bound of ``|fl(A @ B) - A @ B|`` from ``|A| @ |B|`` for inner dimension ``n``.

    ``gamma_{n+2}`` covers the products and the sum, ``(1 + 4u)`` the bound's own
    rounding, and ``n * TINY`` underflow of the products.
    """
    return gamma(n + 2) * (absA @ absB) * (1.0 + 4.0 * U) + n * TINY


def float_up(x: Fraction) -> float:
    """Smallest float ``>= x`` (``+inf`` above the float range, ``-max`` below it)."""
    if x > _QMAX:
        return math.inf
    if x < -_QMAX:
        return -_MAX
    f = float(x)
    return float(np.nextafter(f, np.inf)) if Fraction(f) < x else f


def float_down(x: Fraction) -> float:
    """Largest float ``<= x`` (``-inf`` below the float range, ``max`` above it)."""
    return -float_up(-x)


def _operand(x, what: str) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if np.isnan(a).any():
        raise SetError(f"{what}: NaN input ({int(np.isnan(a).sum())} entries); expected "
                       "numbers or infinities")
    return a


def _directed_sum(a, b, *, up: bool, what: str) -> np.ndarray:
    a, b = np.broadcast_arrays(_operand(a, what), _operand(b, what))
    if np.any(np.isinf(a) & np.isinf(b) & (a != b)):
        raise SetError(f"{what}: undefined sum of opposite infinities; expected at most one "
                       "infinite operand per entry, or infinities of the same sign")
    with np.errstate(over="ignore", invalid="ignore"):
        s = a + b
        bb = s - a
        err = (a - (s - bb)) + (b - bb)
    finite_in = np.isfinite(a) & np.isfinite(b)
    out = np.where(err > 0, np.nextafter(s, np.inf), s) if up else \
        np.where(err < 0, np.nextafter(s, -np.inf), s)
    # overflow of finite operands (TwoSum is exact only without it): decide in rationals
    odd = finite_in & ~(np.isfinite(s) & np.isfinite(err))
    for idx in zip(*np.nonzero(odd), strict=True):
        q = Fraction(float(a[idx])) + Fraction(float(b[idx]))
        out[idx] = float_up(q) if up else float_down(q)
    return np.array(out, dtype=float)


def add_up(a, b) -> np.ndarray:
    """Elementwise smallest float ``>= a + b`` (exact), broadcasting."""
    return _directed_sum(a, b, up=True, what="add_up")


def add_down(a, b) -> np.ndarray:
    """Elementwise largest float ``<= a + b`` (exact), broadcasting."""
    return _directed_sum(a, b, up=False, what="add_down")


def sub_down(a, b) -> np.ndarray:
    """Elementwise largest float ``<= a - b`` (exact); ``a - inf = -inf``."""
    return _directed_sum(a, -_operand(b, "sub_down"), up=False, what="sub_down")


def sub_up(a, b) -> np.ndarray:
    """Elementwise smallest float ``>= a - b`` (exact); ``a + inf = inf``."""
    return _directed_sum(a, -_operand(b, "sub_up"), up=True, what="sub_up")


def mul_up(r: float, x: np.ndarray) -> np.ndarray:
    """Elementwise smallest float ``>= r * x`` for a scalar ``r >= 0``.

    ``0 * x`` is 0 for every ``x``, infinite included (a zero multiple of an
    unbounded support is the point 0); ``r * inf = inf`` for ``r > 0``.
    """
    r = float(r)
    if math.isnan(r) or r < 0:
        raise SetError(f"mul_up: factor r must be a number >= 0; got {r!r}")
    x = _operand(x, "mul_up")
    if r == 0.0:
        return np.zeros(x.shape)
    if math.isinf(r):
        return np.where(x > 0, np.inf, np.where(x < 0, -np.inf, 0.0))
    flat = [float_up(Fraction(r) * Fraction(xi)) if math.isfinite(xi) else xi
            for xi in x.ravel().tolist()]
    return np.array(flat, dtype=float).reshape(x.shape)


_SPLIT = 134217729.0  # 2^27 + 1 (Dekker)
_SAFE_LO, _SAFE_HI = 2.0**-450, 2.0**450  # TwoProduct is exact for factors in this range


def _dots_directed(P: np.ndarray, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Row-wise ``P[j] . Q[j]`` rounded down and up, exactly.

    Each product is split exactly into two floats (TwoProduct); ``math.fsum``
    returns the correctly rounded sum of those ``2n`` floats, and the sign of a
    second ``fsum`` of the residual says which way it was rounded. Rows whose
    products leave TwoProduct's exact range fall back to rationals.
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


def _finite_pair(A: np.ndarray, B: np.ndarray, what: str) -> None:
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B))):
        raise SetError(f"{what}: expected finite arrays; got NaN or infinite entries")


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
    _finite_pair(A, V, "max_dot")
    D = A @ V.T
    E = dot_error_bound(np.abs(A), np.abs(V).T, n)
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


def sum_error(X: np.ndarray, Y: np.ndarray) -> tuple[np.ndarray, float]:
    """``S = X + Y`` (broadcast) and the exact max rounding error ``max |S - (X + Y)|``."""
    _finite_pair(np.asarray(X), np.asarray(Y), "sum_error")
    S = X + Y
    if not np.all(np.isfinite(S)):
        raise SetError("sum_error: the sum overflows the float range")
    bp = S - X
    e = (X - (S - bp)) + (Y - bp)
    return S, float(np.max(np.abs(e), initial=0.0))


def matmul_error(V: np.ndarray, M: np.ndarray, *, exact_limit: int = 200_000,
                 ) -> tuple[np.ndarray, float]:
    """``W = V @ M.T`` and a bound on ``max |W - exact|`` (exact when the problem is small)."""
    _finite_pair(V, M, "matmul_error")
    W = V @ M.T
    n = V.shape[1]
    if W.size == 0:
        return W, 0.0
    if V.shape[0] * M.shape[0] * n > exact_limit:
        bound = dot_error_bound(np.abs(V), np.abs(M).T, n)
        return W, float(np.nextafter(bound.max(), np.inf))
    Mf = [[Fraction(x) for x in row] for row in M.tolist()]
    worst = Fraction(0)
    for v, w in zip(V.tolist(), W.tolist(), strict=True):
        fv = [Fraction(x) for x in v]
        for row, wj in zip(Mf, w, strict=True):
            d = abs(Fraction(wj) - sum((x * y for x, y in zip(row, fv, strict=True)), Fraction(0)))
            worst = max(worst, d)
    return W, float_up(worst)


def violates(A: np.ndarray, b: np.ndarray, X: np.ndarray) -> np.ndarray:
    """For each point ``X[j]``: whether some row has ``A[i] . X[j] > b[i]`` exactly.

    Float products decide whenever the a-priori error bound allows; the rest
    are decided exactly (``A[i] . x > b[i]`` iff its upward rounding is).
    """
    k, n = X.shape
    if A.shape[0] == 0 or k == 0:
        return np.zeros(k, dtype=bool)
    _finite_pair(A, X, "violates")
    _operand(b, "violates")
    D = X @ A.T
    E = dot_error_bound(np.abs(X), np.abs(A).T, n)
    out = np.any(D - E > b, axis=1)
    pts, rows = np.nonzero(~out[:, None] & (D + E > b))
    if pts.size:
        _, up = _dots_directed(X[pts], A[rows])
        np.logical_or.at(out, pts[up > b[rows]], True)
    return out
