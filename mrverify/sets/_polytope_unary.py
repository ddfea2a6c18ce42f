"""Unary queries on a Polytope: support, emptiness, boundedness, Chebyshev ball, redundancy.

Mixed into :class:`mrverify.sets.Polytope`; see its module for the soundness
conventions (``_bin`` / ``_bout`` bracket, vertex error ``_verr``).
"""

from __future__ import annotations

import logging
from fractions import Fraction
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _cdd, _hull, _lp
from ._validate import SetError, as_directions, as_vector
from .core.rounding import add_up, l1_up, max_dot, max_dot_up, mul_up, sub_down

if TYPE_CHECKING:
    from .polytope import Polytope

logger = logging.getLogger(__name__)

_LP_MARGIN = 1e-9  # relative slack added to LP values used as bounds


def vertex_bounds(V, R, verr, C) -> tuple[np.ndarray, np.ndarray]:
    """Lower/upper bounds of ``max_{x in conv(V)+cone(R)} c.x`` widened by ``verr``."""
    lo, hi = max_dot(C, V)
    if verr:
        e = mul_up(verr, l1_up(C))
        lo, hi = sub_down(lo, e), add_up(hi, e)
    if R.shape[0]:
        unbounded = max_dot_up(C, R) > 0.0
        lo[unbounded] = hi[unbounded] = np.inf
    return lo, hi


class PolytopeUnary:
    """Queries that involve one polytope."""

    __slots__ = ()

    def _directions(self, c: Any) -> tuple[np.ndarray, bool]:
        return as_directions(c, self._n)

    def support(self, c: Any) -> float | np.ndarray:
        """Support function ``h(c) = sup_{x in P} c.x``.

        Uses the vertices when they are known (an exactly rounded-up maximum,
        widened by the vertex error), otherwise one HiGHS LP per direction.

        Parameters
        ----------
        c : (n,) or (m, n) array_like

        Returns
        -------
        float or (m,) ndarray; ``+inf`` where unbounded, ``-inf`` if empty.

        Examples
        --------
        >>> from mrverify.sets import Polytope
        >>> P = Polytope.from_box(lower=[-1, -2], upper=[1, 2])
        >>> P.support([[1.0, 0.0], [0.0, -1.0]])
        array([1., 2.])
        """
        C, single = self._directions(c)
        if self.is_empty():
            out = np.full(C.shape[0], -np.inf)
        elif self._V is not None:
            out = vertex_bounds(self._V, self._R, self._verr, C)[1]
        else:
            out = np.array([_lp.lp_max(self._A, self._bout, ci) for ci in C])
        return float(out[0]) if single else out

    def _support_bounds(self, C: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Sound ``(lo, hi)`` with ``lo <= h_P(c) <= hi`` for each row of ``C``."""
        m = C.shape[0]
        if self.is_empty():
            return np.full(m, -np.inf), np.full(m, -np.inf)
        self._ensure_v()
        lo, hi = vertex_bounds(self._V, self._R, self._verr, C)
        if self._vtrusted:
            return lo, hi
        A, bin_, bout = self._hbracket()
        exact_h = np.array_equal(bin_, bout)
        for i, ci in enumerate(C):
            if self._R.shape[0]:  # unbounded: vertices were not completed; cross-check
                lp = _lp.lp_max(A, bout, ci)
                if lp > hi[i] + _LP_MARGIN * (1.0 + abs(hi[i])):
                    logger.warning("support from vertices %.17g below LP %.17g", hi[i], lp)
                    hi[i] = lp + _LP_MARGIN * (1.0 + abs(lp))
            if not exact_h:
                lp = -np.inf if np.isneginf(bin_).any() else _lp.lp_max(A, bin_, ci)
                lo[i] = lp - _LP_MARGIN * (1.0 + abs(lp)) if np.isfinite(lp) else lp
        return lo, hi

    def inner_hrep(self) -> tuple[np.ndarray, np.ndarray]:
        """``(A, b_in)`` with ``{A x <= b_in}`` inside the set (read-only arrays).

        Certified for polytopes given or computed as inequalities; for a
        polytope known by its vertices it is LP-verified only (see module
        docstring); for an unbounded V-polytope ``b_in = -inf``.

        Examples
        --------
        >>> from mrverify.sets import Ellipsoid, Polytope
        >>> D = Polytope.from_box(lower=[-2], upper=[2]) - Ellipsoid.from_semi_axes(semi_axes=[1])
        >>> bool(D.inner_hrep()[1][0] <= 1.0 <= D.b[0])
        True
        """
        A, bin_, _ = self._hbracket()
        return A, bin_

    def outer_hrep(self) -> tuple[np.ndarray, np.ndarray]:
        """``(A, b_out)`` with the set inside ``{A x <= b_out}``; same as ``(P.A, P.b)``."""
        A, _, bout = self._hbracket()
        return A, bout

    def support_bounds(self, c: Any) -> tuple[np.ndarray, np.ndarray]:
        """``(lo, hi)`` with ``lo <= h(c) <= hi`` for each direction (rows of ``c``).

        Both are the exactly rounded maximum over the vertices, widened by
        their error radius.  For a polytope known by its vertices that is a
        proof; for an H-polytope the vertex list is complete up to the LP
        check of :func:`mrverify.sets._hull.complete` (relative 1e-9), and for
        an unbounded one ``hi`` is also cross-checked against an LP.  When the
        H-bracket is not tight, ``lo`` comes from an LP on the inner side
        minus a 1e-9 relative margin.

        Examples
        --------
        >>> from mrverify.sets import Polytope
        >>> P = Polytope.from_vertices([[0.0, 0.0], [0.1, 0.2]])
        >>> lo, hi = P.support_bounds([1.0, 1.0])
        >>> float(lo[0]), float(hi[0])  # 0.1 + 0.2 is not 0.3 in exact arithmetic
        (0.3, 0.30000000000000004)
        """
        C, _ = self._directions(c)
        return self._support_bounds(C)

    def is_empty(self) -> bool:
        """Whether the set is empty (outer description; LP for H-polytopes).

        Examples
        --------
        >>> from mrverify.sets import Polytope
        >>> Polytope([[1.0], [-1.0]], [0.0, -1.0]).is_empty()  # x <= 0 and x >= 1
        True
        """
        if self._empty is None:
            if self._V is not None and self._vtrusted:
                empty = self._V.shape[0] == 0
            else:
                empty = _lp.feasible_point(self._A, self._bout) is None
            object.__setattr__(self, "_empty", bool(empty))
        return self._empty

    def is_bounded(self) -> bool:
        """Whether the set is bounded (the empty set is).

        Examples
        --------
        >>> from mrverify.sets import Polytope
        >>> Polytope([[1.0, 0.0]], [1.0]).is_bounded()
        False
        """
        if self.is_empty():
            return True
        self._ensure_v()
        return self._R.shape[0] == 0

    def chebyshev_center(self) -> tuple[np.ndarray, float]:
        """Centre and radius of a largest Euclidean ball inside the (inner) set.

        The radius is recomputed from the returned centre with downward
        rounding, so the ball is inside; it is ``inf`` when arbitrarily large
        balls fit, and may be slightly negative for a lower-dimensional set
        whose centre the LP placed just outside.

        Examples
        --------
        >>> from mrverify.sets import Polytope
        >>> c, r = Polytope.from_box(lower=[0, 0], upper=[2, 4]).chebyshev_center()
        >>> float(c[0]), float(r)
        (1.0, 1.0)
        """
        A, bin_, _ = self._hbracket()
        if np.isneginf(bin_).any() or self.is_empty():
            raise SetError(f"chebyshev_center of an empty set: {self!r}")
        res = _lp.chebyshev(A, bin_)
        if res is None:
            raise SetError(f"chebyshev_center: the inner description of {self!r} is empty")
        x, r = res
        if np.isinf(r) or A.shape[0] == 0:
            return x, np.inf
        slack = sub_down(bin_, max_dot_up(A, x[None, :]))
        norms = np.linalg.norm(A, axis=1)
        ok = norms > 0
        radius = float(np.min(slack[ok] / norms[ok]))
        if radius > 0:  # make r ||a_i|| <= slack_i hold exactly
            sq = [sum(Fraction(v) ** 2 for v in row) for row in A[ok].tolist()]
            while any(Fraction(radius) ** 2 * q > Fraction(si) ** 2
                      for q, si in zip(sq, slack[ok].tolist(), strict=True)):
                radius = float(np.nextafter(radius, -np.inf))
        return x, radius

    def remove_redundancy(self) -> Polytope:
        """An equal set with redundant rows (H) or non-extreme points (V) removed.

        A row is dropped only if an LP shows it is redundant with a margin,
        and a point only if it is strictly inside the hull of the others, so
        the set is unchanged (cdd's own redundancy test is only a hint).

        Examples
        --------
        >>> from mrverify.sets import Polytope
        >>> P = Polytope([[1.0], [1.0], [-1.0]], [1.0, 2.0, 0.0])
        >>> P.remove_redundancy().n_facets
        2
        """
        if self._vtrusted and self._A is None:
            if self._R.shape[0] or self._V.shape[0] == 0:
                return self
            V, tau = _hull.prune(self._V)
            return self._new(n=self._n, V=V, verr=float(np.nextafter(self._verr + tau, np.inf)), vtrusted=True)
        A, bin_, bout = self._hbracket()
        keep = np.ones(A.shape[0], dtype=bool)
        candidates: list[int] = []
        if np.isfinite(bin_).all():
            try:
                candidates = sorted(_cdd.redundant_h_rows(A, bout))
            except SetError:  # no hint from cdd: test every row
                candidates = list(range(A.shape[0]))
        for i in candidates:
            keep[i] = False
            for b in [bout] if np.array_equal(bin_, bout) else [bin_, bout]:
                h = _lp.lp_max(A[keep], b[keep], A[i])
                if not h <= b[i] - _LP_MARGIN * (1.0 + abs(b[i])):
                    keep[i] = True
        kw = {}
        if self._vtrusted:
            kw = dict(V=self._V, R=self._R, verr=self._verr, vtrusted=True)
        return self._new(n=self._n, A=A[keep], bin=bin_[keep], bout=bout[keep],
                         bincert=self._bincert, **kw)

    def __contains__(self, x: Any) -> bool:
        """``x in P``: ``A x <= b + tol * max(1, |b|)`` with ``tol = DEFAULT_TOL`` (1e-9)."""
        from .polytope import DEFAULT_TOL

        x = as_vector(x, "point x", expected=f"({self._n},)", size=self._n)
        A, _, bout = self._hbracket()
        return bool(np.all(A @ x - bout <= DEFAULT_TOL * np.maximum(1.0, np.abs(bout))))
