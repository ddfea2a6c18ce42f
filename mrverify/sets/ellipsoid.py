"""Ellipsoids ``{x : (x - c)' Q (x - c) <= 1}`` with exactly verified outer operations.

SOUNDNESS: the linear image ``M @ E``, translation ``E + v`` and scaling
``alpha * E`` are OUTER: the float result is inflated until an exact
rational test (:func:`mrverify.sets.exact.image_in_ellipsoid_exact`) proves
it contains the exact image.  ``outer_polytope`` offsets, and the upper
support bounds used by ``Polytope - Ellipsoid`` and containment, are
verified with :func:`mrverify.sets.exact.halfspace_rows_exact`.
"""

from __future__ import annotations

import logging
from fractions import Fraction
from numbers import Real
from typing import TYPE_CHECKING, Any

import numpy as np

from . import exact
from ._validate import SetError, as_directions, as_matrix, as_vector, readonly
from .core.rounding import float_down

if TYPE_CHECKING:
    from .polytope import Polytope

logger = logging.getLogger(__name__)

__all__ = ["Ellipsoid"]

_SYM_TOL = 1e-10
_MAX_TRIES = 12


class Ellipsoid:
    """Ellipsoid ``{x : (x - center)' Q (x - center) <= 1}``, ``Q`` symmetric positive definite.

    Parameters
    ----------
    Q : (n, n) array_like, symmetric within ``1e-10`` relative (stored
        symmetrised) and positive definite.
    center : (n,) array_like, default the origin.

    Examples
    --------
    >>> import numpy as np
    >>> E = Ellipsoid(np.diag([1.0, 4.0]), center=[1.0, 0.0])
    >>> E
    Ellipsoid(dim=2, center=[1, 0], semi_axes=[0.5, 1])
    >>> E.support([1.0, 0.0])
    2.0
    """

    __slots__ = ("_n", "_Q", "_c", "_S", "_qinv")
    __array_ufunc__ = None

    def __init__(self, Q: Any, center: Any = None) -> None:
        Q = as_matrix(Q, "Ellipsoid Q", expected="(n, n)")
        n = Q.shape[0]
        if Q.shape != (n, n) or n == 0:
            raise SetError(f"Ellipsoid Q must be a square array of shape (n, n); got shape {Q.shape}")
        asym = float(np.max(np.abs(Q - Q.T)))
        if asym > _SYM_TOL * max(1.0, float(np.max(np.abs(Q)))):
            raise SetError(f"Ellipsoid Q must be symmetric; got max |Q - Q'| = {asym:.3g}")
        Q = (Q + Q.T) / 2.0
        try:
            np.linalg.cholesky(Q)
        except np.linalg.LinAlgError:
            raise SetError(
                f"Ellipsoid Q must be positive definite; got smallest eigenvalue "
                f"{float(np.linalg.eigvalsh(Q)[0]):.3g}") from None
        c = np.zeros(n) if center is None else as_vector(
            center, "Ellipsoid center", expected=f"({n},) to match Q", size=n)
        S = np.linalg.inv(Q)
        s = object.__setattr__
        s(self, "_n", n)
        s(self, "_Q", readonly(Q))
        s(self, "_c", readonly(c))
        s(self, "_S", readonly((S + S.T) / 2.0))
        s(self, "_qinv", None)

    @classmethod
    def from_semi_axes(cls, *, semi_axes: Any, center: Any = None) -> Ellipsoid:
        """Axis-aligned ellipsoid; ``Q = diag(1 / a^2)`` rounded down (so it is not smaller).

        Examples
        --------
        >>> Ellipsoid.from_semi_axes(semi_axes=[2.0, 1.0]).support([1.0, 0.0])
        2.0
        """
        a = as_vector(semi_axes, "Ellipsoid.from_semi_axes semi_axes")
        if a.size == 0 or np.any(a <= 0):
            raise SetError(f"Ellipsoid.from_semi_axes semi_axes must be positive; got {a.tolist()}")
        q = [float_down(1 / Fraction(float(x)) ** 2) for x in a]
        if min(q) <= 0.0:
            raise SetError("Ellipsoid.from_semi_axes semi_axes too large: 1/a^2 underflows")
        return cls(np.diag(q), center)

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"Ellipsoid is immutable; cannot set {name!r}")

    def __delattr__(self, name: str) -> None:
        raise AttributeError(f"Ellipsoid is immutable; cannot delete {name!r}")

    def __reduce__(self):
        return (Ellipsoid, (np.array(self._Q), np.array(self._c)))

    # -- properties -----------------------------------------------------------------
    @property
    def dim(self) -> int:
        """Ambient dimension ``n``."""
        return self._n

    @property
    def Q(self) -> np.ndarray:
        """(n, n) read-only matrix of the quadratic form."""
        return self._Q

    @property
    def center(self) -> np.ndarray:
        """(n,) read-only centre."""
        return self._c

    @property
    def shape_matrix(self) -> np.ndarray:
        """(n, n) read-only ``Q^{-1}`` (float)."""
        return self._S

    def _exact_qinv(self):
        if self._qinv is None:
            qinv = exact.exact_inverse(self._Q)
            if qinv is None:
                raise SetError("Ellipsoid Q is not positive definite in exact arithmetic")
            object.__setattr__(self, "_qinv", qinv)
        return self._qinv

    def is_empty(self) -> bool:
        """Always ``False``."""
        return False

    def __repr__(self) -> str:
        try:
            ax = np.sqrt(1.0 / np.linalg.eigvalsh(self._Q))[::-1]
            fmt = lambda v: "[" + ", ".join(f"{x:.4g}" for x in v) + "]"  # noqa: E731
            return f"Ellipsoid(dim={self._n}, center={fmt(self._c)}, semi_axes={fmt(np.sort(ax))})"
        except Exception:  # noqa: BLE001 - repr must never raise
            return "Ellipsoid(<unprintable>)"

    # -- support --------------------------------------------------------------------
    def support(self, c: Any) -> float | np.ndarray:
        """``h(c) = c'center + sqrt(c' Q^{-1} c)`` (float).

        Examples
        --------
        >>> Ellipsoid.from_semi_axes(semi_axes=[2.0, 1.0]).support([[0.0, 1.0], [-1.0, 0.0]])
        array([1., 2.])
        """
        C, single = as_directions(c, self._n)
        out = C @ self._c + np.sqrt(np.maximum(np.einsum("ij,jk,ik->i", C, self._S, C), 0.0))
        return float(out[0]) if single else out

    def support_bounds(self, c: Any) -> tuple[np.ndarray, np.ndarray]:
        """``(lo, hi)`` with ``lo <= h(c) <= hi`` proven in exact arithmetic.

        Parameters
        ----------
        c : (n,) or (m, n) array_like

        Returns
        -------
        lo, hi : (m,) arrays

        Examples
        --------
        >>> lo, hi = Ellipsoid.from_semi_axes(semi_axes=[2.0, 1.0]).support_bounds([1.0, 0.0])
        >>> bool(lo[0] <= 2.0 <= hi[0]), bool(hi[0] - lo[0] < 1e-12)
        (True, True)
        """
        C, _ = as_directions(c, self._n)
        return self._support_bounds(C)

    def _support_bounds(self, C: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        h = np.atleast_1d(self.support(C))
        scale = (np.abs(C) @ np.abs(self._c)
                 + np.sqrt(np.abs(np.einsum("ij,jk,ik->i", C, self._S, C))) + np.finfo(float).tiny)
        qinv = self._exact_qinv()
        out = []
        for sign, check in ((1.0, exact.halfspace_rows_exact), (-1.0, exact.support_lower_rows_exact)):
            val = h.copy()
            todo = np.ones(C.shape[0], dtype=bool)
            margin = 1e-14
            for _ in range(_MAX_TRIES):
                val[todo] = np.nextafter(h[todo] + sign * margin * scale[todo], sign * np.inf)
                todo[todo] = ~check(qinv, self._c, C[todo], val[todo])
                if not todo.any():
                    break
                margin *= 10.0
            else:
                raise SetError(f"could not verify a support bound of {self!r}")
            out.append(val)
        return out[1], out[0]

    # -- operations -----------------------------------------------------------------
    def _image(self, M: np.ndarray, offset: np.ndarray) -> Ellipsoid:
        p = M.shape[0]
        Sp = M @ self._S @ M.T
        Sp = (Sp + Sp.T) / 2.0
        try:
            Qp = np.linalg.inv(Sp)
            np.linalg.cholesky(Sp)
        except np.linalg.LinAlgError:
            raise SetError(f"linear map M of shape {M.shape} must have full row rank") from None
        if np.linalg.cond(Sp) > 1e14:
            raise SetError(f"linear map M of shape {M.shape} must have full row rank (ill-conditioned)")
        cp = M @ self._c + offset
        eps = 1e-15
        for _ in range(_MAX_TRIES):
            Qt = (Qp + Qp.T) / 2.0 * (1.0 - 4.0 * eps)
            if exact.image_in_ellipsoid_exact(self._Q, self._c, M, offset, Qt, cp, eps):
                return Ellipsoid(Qt, cp)
            eps *= 10.0
        raise SetError(f"could not verify an outer bound of the image of {self!r} (p={p})")

    def __rmatmul__(self, M: Any) -> Ellipsoid:
        """``M @ E`` for ``M`` of shape ``(p, n)`` with full row rank (OUTER, exactly verified).

        Examples
        --------
        >>> import numpy as np
        >>> E = Ellipsoid.from_semi_axes(semi_axes=[1.0, 1.0])
        >>> round((np.diag([3.0, 1.0]) @ E).support([1.0, 0.0]), 9)
        3.0
        """
        if not isinstance(M, (np.ndarray, list, tuple)):
            return NotImplemented
        M = as_matrix(M, "linear map M", expected=f"(p, {self._n})", cols=self._n)
        return self._image(M, np.zeros(M.shape[0]))

    def __add__(self, v: Any) -> Ellipsoid:
        """``E + v`` translation (OUTER)."""
        if not isinstance(v, (np.ndarray, list, tuple)):
            return NotImplemented
        v = as_vector(v, "translation vector", expected=f"({self._n},)", size=self._n)
        return self._image(np.eye(self._n), v)

    __radd__ = __add__

    def __sub__(self, v: Any) -> Ellipsoid:
        """``E - v`` translation (OUTER)."""
        if not isinstance(v, (np.ndarray, list, tuple)):
            return NotImplemented
        v = as_vector(v, "translation vector", expected=f"({self._n},)", size=self._n)
        return self._image(np.eye(self._n), -v)

    def __mul__(self, alpha: Any) -> Ellipsoid:
        """``alpha * E`` for ``alpha != 0`` (OUTER)."""
        if isinstance(alpha, bool) or not isinstance(alpha, Real):
            return NotImplemented
        if not np.isfinite(alpha) or alpha == 0:
            raise SetError(f"Ellipsoid scaling alpha must be finite and non-zero; got {alpha!r}")
        return self._image(float(alpha) * np.eye(self._n), np.zeros(self._n))

    __rmul__ = __mul__

    def __contains__(self, x: Any) -> bool:
        """``x in E``: ``(x - c)' Q (x - c) <= 1 + 1e-9``."""
        x = as_vector(x, "point x", expected=f"({self._n},)", size=self._n)
        d = x - self._c
        return bool(d @ self._Q @ d <= 1.0 + 1e-9)

    def contains(self, other: Any, *, tol: float = 1e-9) -> bool:
        """Whether points ``(n,)`` / ``(k, n)`` or a bounded Polytope lie in ``E`` (up to ``tol``).

        For a polytope its vertices are tested, widened by their error radius.

        Examples
        --------
        >>> from mrverify.sets import Polytope
        >>> E = Ellipsoid.from_semi_axes(semi_axes=[2.0, 2.0])
        >>> E.contains(Polytope.from_box(lower=[-1, -1], upper=[1, 1]))
        True
        """
        from .polytope import Polytope

        if isinstance(other, Polytope):
            if other.dim != self._n:
                raise SetError(f"containment operands must have the same dimension; "
                               f"got {self._n} and {other.dim}")
            if other.is_empty():
                return True
            if not other.is_bounded():
                return False
            X, r = np.asarray(other.vertices), other._verr
        elif isinstance(other, Ellipsoid):
            raise SetError("Ellipsoid.contains(Ellipsoid) is not implemented")
        else:
            X = np.asarray(other, dtype=float)
            X = as_matrix(X[None, :] if X.ndim == 1 else X, "points", expected=f"(k, {self._n})",
                          cols=self._n)
            r = 0.0
        D = X - self._c
        norms = np.sqrt(np.einsum("ij,jk,ik->i", D, self._Q, D))
        widen = r * np.sqrt(self._n * float(np.linalg.eigvalsh(self._Q)[-1]))
        return bool(np.all(norms + widen <= 1.0 + tol))

    def __le__(self, other: Any) -> Any:
        """``E <= P``: ``E`` is a subset of polytope ``P`` (sound, see ``Polytope.contains``)."""
        from .polytope import Polytope

        if not isinstance(other, Polytope):
            return NotImplemented
        return other.contains(self)

    def outer_polytope(self, *, facets: int | None = None) -> Polytope:
        """Polytope containing ``E``; every offset is verified exactly.

        Parameters
        ----------
        facets : None or even int >= 2n
            ``None``: the bounding box.  Otherwise the box rows plus
            ``(facets - 2n) / 2`` further +- normals: quasi-uniform directions
            on the sphere (golden-angle in 2-D, Halton otherwise) mapped
            through the ellipsoid, so facets spread evenly over its surface.

        Examples
        --------
        >>> E = Ellipsoid.from_semi_axes(semi_axes=[2.0, 1.0])
        >>> P = E.outer_polytope(facets=8)
        >>> P.n_facets, P.support([1.0, 0.0]) >= 2.0
        (8, True)
        """
        from ._ellipsoid_outer import outer_polytope

        return outer_polytope(self, facets)
