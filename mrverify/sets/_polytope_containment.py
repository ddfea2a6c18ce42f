"""Containment decisions for a Polytope: ``contains``, ``<=``, ``>=``.

Mixed into :class:`mrverify.sets.Polytope`.  A True answer is a proof (with
``tol=0``) or a proof up to the stated tolerance: an upper bound of the
support of the inner set is compared with the *inner* side of the outer
polytope, or, when that side is not certified (a polytope known by its
vertices), every vertex of the inner set gets an exact convex-combination
certificate or a certified distance bound.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np

from . import _hull
from ._validate import SetError, as_matrix

logger = logging.getLogger(__name__)


def _is_set(x: Any) -> bool:
    from .ellipsoid import Ellipsoid
    from .polytope import Polytope

    return isinstance(x, (Polytope, Ellipsoid))


class PolytopeContainment:
    """Sound containment tests."""

    __slots__ = ()

    def contains(self, other: Any, *, tol: float | None = None) -> bool:
        """Whether ``other`` (Polytope, Ellipsoid, point (n,) or points (k, n)) is inside.

        Decided soundly: an upper bound of the support of ``other`` is compared
        with the inner description of this set.  Each row is relaxed by
        ``tol * max(1, |b_i|)``; ``tol=0`` gives a proof of containment.
        Default ``tol`` is :data:`~mrverify.sets.polytope.DEFAULT_TOL`.

        Examples
        --------
        >>> from mrverify.sets import Polytope
        >>> big = Polytope.from_box(lower=[-2, -2], upper=[2, 2])
        >>> big.contains(Polytope.from_box(lower=[-1, -1], upper=[2, 1]), tol=0.0)
        True
        >>> big.contains([[0.0, 2.5]])
        False
        """
        from .exact import points_in_hrep_exact
        from .polytope import DEFAULT_TOL

        tol = DEFAULT_TOL if tol is None else float(tol)
        if not tol >= 0:
            raise SetError(f"tol must be >= 0; got {tol!r}")
        if _is_set(other):
            self._same_dim(other, "containment")
            if other.is_empty():
                return True
        use_vertices = (not self._bincert and self._vtrusted and self._R.shape[0] == 0
                        and not self.is_empty())
        if use_vertices:
            return self._contains_by_vertices(other, tol)
        A, bin_, _ = self._hbracket()
        if not self._bincert:
            logger.info("containment in %r: inner description not certified", self)
        slack = tol * np.maximum(1.0, np.abs(bin_))
        if _is_set(other):
            if A.shape[0] == 0:
                return True
            return bool(np.all(other._support_bounds(A)[1] <= bin_ + slack))
        X = np.asarray(other, dtype=float)
        X = X[None, :] if X.ndim == 1 else X
        X = as_matrix(X, "points", expected=f"(k, {self._n})", cols=self._n)
        if tol == 0.0:
            return points_in_hrep_exact(X, A, bin_)
        return bool(np.all(X @ A.T - bin_ <= slack))

    def _contains_by_vertices(self, other: Any, tol: float) -> bool:
        """Containment in ``conv(V)`` for a polytope known by its vertices.

        Each point of ``other`` must be an exactly verified convex combination
        of this polytope's vertices, or (``tol > 0``) within a certified
        distance ``tol * max(1, |V|)`` of their hull.
        """
        from . import _lp
        from .exact import point_in_hull_exact
        from .polytope import Polytope

        V, n = self._V, self._n
        if isinstance(other, Polytope):
            if not other.is_bounded():
                return False
            X, err = other._full_vrep()[0], other._verr
        elif _is_set(other):  # an ellipsoid: fall back to the (outer) facets, flagged
            logger.warning("Ellipsoid in V-polytope containment uses uncertified facets")
            A, bin_, _ = self._hbracket()
            return bool(np.all(other._support_bounds(A)[1] <= bin_ + tol * np.maximum(1, abs(bin_))))
        else:
            X = np.asarray(other, dtype=float)
            X = as_matrix(X[None, :] if X.ndim == 1 else X, "points", expected=f"(k, {n})", cols=n)
            err = 0.0
        room = tol * max(1.0, float(np.abs(V).max())) - (err + self._verr) * np.sqrt(n)
        exact_ok = err == 0.0 and self._verr == 0.0
        for x in X:
            hit = (V == x).all(axis=1)
            if hit.any() and exact_ok:
                continue
            lam = _lp.hull_combination(V, x)
            if exact_ok and lam is not None and point_in_hull_exact(x, V, np.nonzero(lam > 0)[0]):
                continue
            if room < 0 or _hull.hull_distances(x[None, :], V)[0] > room:
                return False
        return True

    def __le__(self, other: Any) -> Any:
        """``P <= Q``: ``P`` is a subset of ``Q`` (see :meth:`contains`)."""
        if not _is_set(other):
            return NotImplemented
        return other.contains(self)

    def __ge__(self, other: Any) -> Any:
        """``P >= Q``: ``Q`` is a subset of ``P``."""
        if not _is_set(other):
            return NotImplemented
        return self.contains(other)
