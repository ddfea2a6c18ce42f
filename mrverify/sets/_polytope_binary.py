"""Binary operations on a Polytope: ``+ - & * @ <= >=`` and ``contains``.

Mixed into :class:`mrverify.sets.Polytope`.  Forward operations (sum, map,
translation, scaling, intersection) are OUTER; the Pontryagin difference is
INNER; containment is a sound decision.  See :mod:`mrverify.sets.polytope`.
"""

from __future__ import annotations

import logging
from fractions import Fraction
from numbers import Real
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _hull
from ._validate import SetError, as_matrix, as_vector
from .core.rounding import (
    add_up,
    float_up,
    l1_up,
    matmul_error,
    max_dot,
    mul_up,
    sub_down,
    sub_up,
    sum_error,
)

if TYPE_CHECKING:
    from .polytope import Polytope

logger = logging.getLogger(__name__)

_VECTOR_TYPES = (np.ndarray, list, tuple)


def _up_sum(*xs: float) -> float:
    return float_up(sum((Fraction(x) for x in xs), Fraction(0)))


def _is_set(x: Any) -> bool:
    from .ellipsoid import Ellipsoid
    from .polytope import Polytope

    return isinstance(x, (Polytope, Ellipsoid))


class PolytopeBinary:
    """Operations that combine a polytope with another set, a vector, a scalar or a matrix."""

    __slots__ = ()

    def _same_dim(self, other: Any, op: str) -> None:
        if other.dim != self._n:
            raise SetError(f"{op} operands must have the same dimension; got {self._n} and {other.dim}")

    def _empty_like(self, n: int | None = None) -> Polytope:
        n = self._n if n is None else n
        return self._new(n=n, A=np.zeros((1, n)), bin=np.array([-1.0]), bout=np.array([-1.0]),
                         V=np.zeros((0, n)), vtrusted=True, empty=True, bincert=True)

    def _full_vrep(self) -> tuple[np.ndarray, np.ndarray, float]:
        self._ensure_v()
        return self._V, self._R, self._verr

    # -- translation and Minkowski sum ---------------------------------------------
    def _translate(self, v: np.ndarray) -> Polytope:
        kw: dict[str, Any] = {"n": self._n}
        if self._A is not None:
            A = self._A
            one = np.append(v, 1.0)[None, :]
            kw["A"] = A
            kw["bout"] = max_dot(np.hstack([A, self._bout[:, None]]), one)[1]
            fin = np.isfinite(self._bin)
            bin_ = self._bin.copy()
            bin_[fin] = max_dot(np.hstack([A[fin], self._bin[fin, None]]), one)[0]
            kw["bin"] = bin_
            kw["bincert"] = self._bincert
        if self._V is not None and (self._vtrusted or self._A is None):
            W, err = sum_error(self._V, v[None, :])
            kw.update(V=W, R=self._R, verr=_up_sum(self._verr, err), vtrusted=True)
        return self._new(**kw)

    def __add__(self, other: Any) -> Polytope:
        """``P + Q`` Minkowski sum (OUTER) or ``P + v`` translation.

        Examples
        --------
        >>> from mrverify.sets import Polytope
        >>> S = Polytope.from_box(lower=[-1, -1], upper=[1, 1])
        >>> (S + S).support([1.0, 0.0]), (S + [2.0, 0.0]).support([1.0, 0.0])
        (2.0, 3.0)
        """
        from .polytope import Polytope

        if isinstance(other, Polytope):
            self._same_dim(other, "Minkowski sum")
            if self.is_empty() or other.is_empty():
                return self._empty_like()
            V1, R1, e1 = self._full_vrep()
            V2, R2, e2 = other._full_vrep()
            S, err = sum_error(V1[:, None, :], V2[None, :, :])
            S = S.reshape(-1, self._n)
            R = np.vstack([R1, R2])
            tau = 0.0
            if R.shape[0] == 0:
                S, tau = _hull.prune(S)
            else:
                S = np.unique(S, axis=0)
            return self._new(n=self._n, V=S, R=R, verr=_up_sum(e1, e2, err, tau), vtrusted=True)
        if _is_set(other):
            return NotImplemented
        if isinstance(other, _VECTOR_TYPES):
            v = as_vector(other, "translation vector", expected=f"({self._n},)", size=self._n)
            return self._translate(v)
        return NotImplemented

    __radd__ = __add__

    def __sub__(self, other: Any) -> Polytope:
        """``P - Q`` Pontryagin difference ``{x : x + Q subset P}`` (INNER), or ``P - v``.

        Examples
        --------
        >>> from mrverify.sets import Polytope
        >>> S = Polytope.from_box(lower=[-1, -1], upper=[1, 1])
        >>> (S - S).vertices
        array([[0., 0.]])
        """
        if _is_set(other):
            self._same_dim(other, "Pontryagin difference")
            A, bin_, bout = self._hbracket()
            if other.is_empty():
                return self.universe(self._n)
            lo, hi = other._support_bounds(A)
            new_in, new_out = sub_down(bin_, hi), sub_up(bout, lo)
            if np.isneginf(new_out).any():
                return self._empty_like()
            return self._new(n=self._n, A=A, bin=new_in, bout=new_out, bincert=self._bincert)
        if isinstance(other, _VECTOR_TYPES):
            v = as_vector(other, "translation vector", expected=f"({self._n},)", size=self._n)
            return self._translate(-v)
        return NotImplemented

    def __and__(self, other: Any) -> Polytope:
        """``P & Q`` intersection (stacked H-representations).

        Examples
        --------
        >>> from mrverify.sets import Polytope
        >>> P = Polytope.from_box(lower=[0], upper=[2]) & Polytope.from_box(lower=[1], upper=[3])
        >>> P.support([1.0]), P.support([-1.0])
        (2.0, -1.0)
        """
        from .polytope import Polytope

        if not isinstance(other, Polytope):
            return NotImplemented
        self._same_dim(other, "intersection")
        A1, i1, o1 = self._hbracket()
        A2, i2, o2 = other._hbracket()
        return self._new(n=self._n, A=np.vstack([A1, A2]), bin=np.concatenate([i1, i2]),
                         bout=np.concatenate([o1, o2]), bincert=self._bincert and other._bincert)

    # -- scaling and linear maps ----------------------------------------------------
    def __mul__(self, alpha: Any) -> Polytope:
        """``alpha * P`` (OUTER).

        Examples
        --------
        >>> from mrverify.sets import Polytope
        >>> (2 * Polytope.from_box(lower=[-1], upper=[1])).support([1.0])
        2.0
        """
        if isinstance(alpha, bool) or not isinstance(alpha, Real):
            return NotImplemented
        a = float(alpha)
        if not np.isfinite(a):
            raise SetError(f"scaling factor alpha must be finite; got {alpha!r}")
        if self.is_empty():
            return self._empty_like()
        if a == 0.0:
            return self._new(n=self._n, V=np.zeros((1, self._n)), vtrusted=True)
        kw: dict[str, Any] = {"n": self._n}
        if self._A is not None:
            r = abs(a)
            kw.update(A=np.sign(a) * self._A, bout=mul_up(r, self._bout),
                      bin=-mul_up(r, -self._bin), bincert=self._bincert)
        if self._V is not None and (self._vtrusted or self._A is None):
            W, err = matmul_error(self._V, a * np.eye(self._n))
            kw.update(V=W, R=np.sign(a) * self._R, verr=_up_sum(abs(a) * self._verr, err),
                      vtrusted=True)
        return self._new(**kw)

    __rmul__ = __mul__

    def __rmatmul__(self, M: Any) -> Polytope:
        """``M @ P`` linear image (OUTER); ``M`` has shape ``(p, n)``.

        An invertible square ``M`` maps an H-polytope exactly as ``A M^{-1}``
        (offsets widened by the exact residual of the inverse); otherwise
        the vertices and rays are mapped.

        Examples
        --------
        >>> import numpy as np
        >>> from mrverify.sets import Polytope
        >>> P = Polytope.from_box(lower=[-1, -1], upper=[1, 1])
        >>> (np.array([[2.0, 0.0], [0.0, 1.0]]) @ P).support([1.0, 0.0])
        2.0
        """
        if _is_set(M) or not isinstance(M, _VECTOR_TYPES):
            return NotImplemented
        n = self._n
        M = as_matrix(M, "linear map M", expected=f"(p, {n})", cols=n)
        p = M.shape[0]
        if self.is_empty():
            return self._empty_like(p)
        if not self._vtrusted and p == n and np.linalg.cond(M) < 1e10:
            return self._map_hrep(M)
        V, R, verr = self._full_vrep()
        W, err = matmul_error(V, M)
        RM = R @ M.T
        RM = RM[np.any(RM != 0.0, axis=1)]
        if R.shape[0]:
            logger.info("linear map of an unbounded set: ray directions rounded to nearest")
        norm_inf = float(np.max(l1_up(M))) if verr else 0.0
        verr_new = _up_sum(float(mul_up(verr, np.array([norm_inf]))[0]), err)
        return self._new(n=p, V=W, R=RM, verr=verr_new, vtrusted=True)

    def _map_hrep(self, M: np.ndarray) -> Polytope:
        A, bin_, bout = self._hbracket()
        n = self._n
        Ap = np.linalg.solve(M.T, A.T).T
        E = np.abs(Ap @ M - A) + 4 * (n + 2) * np.finfo(float).eps * (np.abs(Ap) @ np.abs(M)
                                                                       + np.abs(A))
        cert = self._bincert
        kw: dict[str, Any] = {}
        if self.is_bounded():
            V, _, verr = self._full_vrep()
            xmax = np.max(np.abs(V), axis=0) + verr
            delta = add_up(E @ xmax * (1 + 1e-6), np.zeros(A.shape[0]))
            # the mapped vertices too: widening rows moves the tip of a sharp wedge far
            # (by delta / angle), mapping the vertices does not
            W, err = matmul_error(V, M)
            verr_new = _up_sum(float(mul_up(verr, np.array([float(np.max(l1_up(M)))]))[0]), err)
            kw = dict(V=W, verr=verr_new)
        else:
            logger.warning("linear map of an unbounded H-polytope: rows exact only up to rounding")
            delta, cert = np.zeros(A.shape[0]), False
        return self._new(n=n, A=Ap, bin=sub_down(bin_, delta), bout=add_up(bout, delta),
                         bincert=cert, **kw)
