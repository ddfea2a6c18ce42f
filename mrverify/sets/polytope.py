"""Convex polyhedra in H- and V-representation, with sound floating-point rounding.

SOUNDNESS
---------
A ``Polytope`` stands for an exact set ``S``: the exact mathematical result of
the operations that built it from the float data given by the user.  It never
stores ``S`` itself (it is generally not representable in floats) but sound
enclosures of it, and every query is answered soundly with respect to ``S``:

* H-bracket: ``{A x <= b_in}  subset  S  subset  {A x <= b_out}``.  ``.A``
  and ``.b`` are the OUTER side (``b_out``); :meth:`Polytope.inner_hrep`
  gives the inner side.  For a polytope given by inequalities
  ``b_in == b_out == b``.
* V-representation with an error radius ``verr``: the Hausdorff distance
  (inf-norm) between ``conv(V) + cone(R)`` and ``S`` is at most ``verr``.
  It is exactly 0 for data given by the user and grows only by the exactly
  computed rounding error (TwoSum, rational residuals) of forming vertices.
* Operations: forward ones (``M @ P``, ``P + Q``, ``P + v``, ``alpha * P``,
  ``P & Q``) produce OUTER enclosures of the exact result (their outer side
  is outer; their inner side, when they have one, is inner).  The Pontryagin
  difference ``P - Q`` is INNER: its ``b_in`` rows are ``b_in(P) - h_Q^+``
  rounded down, with ``h_Q^+`` a proven upper bound of the support of ``Q``
  (its ``b_out`` side uses a lower bound of ``h_Q``).
* Decisions: ``P <= Q`` / ``Q.contains(P, tol=0)`` return True only if ``P``
  is provably inside ``Q`` (an upper support bound of ``P`` against the
  inner side of ``Q``, or for a polytope known by its vertices an exact
  convex-combination certificate); ``tol > 0`` relaxes by
  ``tol * max(1, |b_i|)``.
* cdd (floating point) loses vertices when converting V->H (it keeps only 31
  of the 40 true vertices of the Minkowski sum of 10 squares), and merges
  features thinner than its internal tolerance.  After every V->H
  conversion only cdd's normals are kept (together with brute-force normals
  through every ``n`` points, for small inputs); every offset is recomputed as
  the *exact* maximum of ``a_i . v`` over the generators rounded up
  (:mod:`mrverify.sets.core.rounding`), plus ``verr * ||a_i||_1``, so every
  generator satisfies every row exactly, whatever cdd lost (re-check with
  :func:`mrverify.sets.exact.points_in_hrep_exact`).  Facets cdd lost are
  recovered by LP separation; the remaining distance by which the
  H-polytope sticks out of the hull is measured and subtracted for ``b_in``.
  Minkowski-sum pruning drops a candidate only if it satisfies every row
  exactly (and, if the facets are not tight, only with a certified distance
  to the hull of the kept points, which is added to ``verr``).
* After H->V (cdd, plus all ``n``-row intersections for small inputs) every
  vertex is checked against ``A v <= b + 1e-12 (1 + |b| + |A||v|)``
  (violators are discarded), its outward error is bounded exactly, and
  vertices cdd lost are recovered by LP (each facet of the hull of the found
  vertices is pushed against the H-polytope).

Known limits (documented, logged): LP-based checks (facet and vertex
recovery, lower support bounds of H-polytopes, the inner side of V-polytopes
after facet recovery) are exact only up to HiGHS tolerances (1e-10); a
V-polytope's inner side is therefore flagged *uncertified* and containment
in it uses the exact vertex certificate instead.  For unbounded sets, ray
directions are rounded to nearest by linear maps, an invertible map of an
unbounded H-polytope is exact only up to rounding of ``A M^{-1}``, and the
inner side of an unbounded V-polytope is taken empty.  ``support`` of an
H-polytope whose vertices are not yet known is an LP value: accurate to HiGHS
tolerances only (it can be off by ~1e-5 relative on slivers with 1e-9-thin
features); ``support_bounds`` uses the verified vertices instead.
"""

from __future__ import annotations

import itertools
import logging
from typing import Any

import numpy as np

from . import _hull, _lp
from ._extreme import count_extreme
from ._polytope_binary import PolytopeBinary
from ._polytope_containment import PolytopeContainment
from ._polytope_unary import PolytopeUnary
from ._validate import SetError, as_matrix, as_vector, readonly
from .core.rounding import add_up, l1_up, mul_up, sub_down

logger = logging.getLogger(__name__)

__all__ = ["Polytope", "DEFAULT_TOL"]

#: Default relative tolerance of ``x in P`` and ``P <= Q``.
DEFAULT_TOL = 1e-9


def _rebuild(state: dict) -> Polytope:
    return Polytope._new(**state)


class Polytope(PolytopeUnary, PolytopeBinary, PolytopeContainment):
    """Convex polyhedron ``{x : A x <= b}`` or ``conv(V) + cone(R)``, immutable.

    Parameters
    ----------
    A : (m, n) array_like, finite.  ``m = 0`` is allowed and means ``R^n``.
    b : (m,) array_like, finite.

    Examples
    --------
    >>> import numpy as np
    >>> P = Polytope(np.vstack([np.eye(2), -np.eye(2)]), np.ones(4))
    >>> P
    Polytope(H-rep, dim=2, 4 facets)
    >>> P.support([1.0, 1.0])
    2.0
    >>> bool(np.array([0.5, -1.0]) in P)
    True
    """

    __slots__ = ("_n", "_A", "_bin", "_bout", "_V", "_R", "_verr", "_vtrusted", "_empty",
                 "_bincert")
    __array_ufunc__ = None

    def __init__(self, A: Any, b: Any) -> None:
        A = as_matrix(A, "Polytope A")
        if A.shape[1] == 0:
            raise SetError(f"Polytope A must have n >= 1 columns; got shape {A.shape}")
        b = as_vector(b, "Polytope b", expected=f"({A.shape[0]},) to match A", size=A.shape[0])
        self._init(n=A.shape[1], A=A, bin=b, bout=b, bincert=True)

    # -- construction ---------------------------------------------------------------
    def _init(self, *, n, A=None, bin=None, bout=None, V=None, R=None, verr=0.0,
              vtrusted=False, empty=None, bincert=False) -> None:
        s = object.__setattr__
        s(self, "_n", int(n))
        s(self, "_A", None if A is None else readonly(A))
        s(self, "_bin", None if bin is None else readonly(bin))
        s(self, "_bout", None if bout is None else readonly(bout))
        s(self, "_V", None if V is None else readonly(V))
        s(self, "_R", None if V is None else readonly(np.zeros((0, n)) if R is None else R))
        s(self, "_verr", float(verr))
        s(self, "_vtrusted", bool(vtrusted))
        s(self, "_empty", empty)
        s(self, "_bincert", bool(bincert) and A is not None)

    @classmethod
    def _new(cls, **kw) -> Polytope:
        obj = object.__new__(cls)
        obj._init(**kw)
        return obj

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"Polytope is immutable; cannot set {name!r}")

    def __delattr__(self, name: str) -> None:
        raise AttributeError(f"Polytope is immutable; cannot delete {name!r}")

    def __reduce__(self):
        state = dict(n=self._n, A=self._A, bin=self._bin, bout=self._bout, V=self._V,
                     R=self._R, verr=self._verr, vtrusted=self._vtrusted, empty=self._empty,
                     bincert=self._bincert)
        return _rebuild, (state,)

    @classmethod
    def from_hrep(cls, A: Any, b: Any) -> Polytope:
        """Alias of ``Polytope(A, b)``.

        Examples
        --------
        >>> Polytope.from_hrep([[1.0]], [2.0]).support([1.0])
        2.0
        """
        return cls(A, b)

    @classmethod
    def universe(cls, n: int) -> Polytope:
        """The whole space ``R^n`` (no rows).

        Examples
        --------
        >>> Polytope.universe(2).support([1.0, 0.0])
        inf
        """
        if not isinstance(n, (int, np.integer)) or n < 1:
            raise SetError(f"Polytope.universe n must be a positive integer; got {n!r}")
        return cls(np.zeros((0, int(n))), np.zeros(0))

    @classmethod
    def from_box(cls, *, lower: Any, upper: Any) -> Polytope:
        """Box ``{x : lower <= x <= upper}``; infinite bounds give no row.

        ``lower > upper`` in any coordinate raises :class:`SetError` (an empty
        box is almost always a bug; build an empty set explicitly if meant).

        Examples
        --------
        >>> B = Polytope.from_box(lower=[-1, 0], upper=[1, float("inf")])
        >>> B.n_facets, B.is_bounded()
        (3, False)
        """
        lo = as_vector(lower, "Polytope.from_box lower", allow_inf=True)
        hi = as_vector(upper, "Polytope.from_box upper", expected=f"({lo.size},) to match lower",
                       size=lo.size, allow_inf=True)
        if lo.size == 0:
            raise SetError("Polytope.from_box lower must have at least one entry; got shape (0,)")
        if np.any(lo == np.inf) or np.any(hi == -np.inf):
            raise SetError("Polytope.from_box lower must be < +inf and upper > -inf")
        if np.any(lo > hi):
            bad = np.nonzero(lo > hi)[0].tolist()
            raise SetError(f"Polytope.from_box needs lower <= upper; violated at indices {bad}")
        n = lo.size
        eye = np.eye(n)
        up, dn = np.isfinite(hi), np.isfinite(lo)
        A = np.vstack([eye[up], -eye[dn]])
        b = np.concatenate([hi[up], -lo[dn]])
        V = None
        if up.all() and dn.all() and n <= 12:
            V = np.array(list(itertools.product(*zip(lo, hi, strict=True))), dtype=float)
            V = np.unique(V, axis=0)
        return cls._new(n=n, A=A, bin=b, bout=b, V=V, vtrusted=V is not None, bincert=True)

    @classmethod
    def from_vertices(cls, V: Any, *, rays: Any = None) -> Polytope:
        """``conv(V) + cone(rays)``.  ``V`` of shape ``(0, n)`` is the empty set.

        Examples
        --------
        >>> T = Polytope.from_vertices([[0, 0], [1, 0], [0, 1]])
        >>> T.n_vertices, T.support([1.0, 1.0])
        (3, 1.0)
        """
        V = as_matrix(V, "Polytope.from_vertices V", expected="(k, n)")
        n = V.shape[1]
        if n == 0:
            raise SetError("Polytope.from_vertices V must have n >= 1 columns; got shape (k, 0)")
        R = np.zeros((0, n)) if rays is None else as_matrix(
            rays, "Polytope.from_vertices rays", expected=f"(r, {n})", cols=n)
        if V.shape[0] == 0 and R.shape[0] > 0:
            raise SetError("Polytope.from_vertices needs at least one vertex when rays are given")
        R = R[np.any(R != 0.0, axis=1)]
        return cls._new(n=n, V=np.unique(V, axis=0) if V.shape[0] else V, R=R, vtrusted=True,
                        empty=V.shape[0] == 0)

    # -- lazy representations -------------------------------------------------------
    def _ensure_h(self) -> None:
        if self._A is not None:
            return
        V, R = self._V, self._R
        A, tight, tau = _hull.outer_hrep(V, R)
        l1 = l1_up(A)
        bout = add_up(tight, mul_up(self._verr, l1)) if self._verr else tight
        if V.shape[0] == 0:
            bin_ = tight
        elif R.shape[0] or not np.isfinite(tau):
            logger.warning("inner H-representation of %s V-polytope is not certified; using the"
                           " empty set as inner bound", "an unbounded" if R.shape[0] else "this")
            bin_ = np.full(A.shape[0], -np.inf)
        else:
            shrink = float(np.nextafter(tau + self._verr, np.inf))
            bin_ = sub_down(tight, mul_up(shrink, l1)) if shrink else tight
        s = object.__setattr__
        s(self, "_A", readonly(A))
        s(self, "_bout", readonly(bout))
        s(self, "_bin", readonly(bin_))

    def _ensure_v(self) -> None:
        if self._V is not None:
            return
        A, bout = self._A, self._bout
        report: dict = {}
        V, R, err = _hull.verified_vrep(A, bout, report=report)
        if V.shape[0] == 0:
            x = _lp.feasible_point(A, bout)
            if x is not None:  # cdd says empty, the LP disagrees: rebuild from the LP point
                logger.warning("cdd found a polytope empty but an LP found a point")
                V = x[None, :]
        if V.shape[0] and R.shape[0] == 0 and not report.get("complete"):
            full = _hull.complete(A, bout, V)
            if full.shape[0] > V.shape[0]:
                V, err = full, _hull.vertex_error(A, bout, full)
        s = object.__setattr__
        s(self, "_V", readonly(V))
        s(self, "_R", readonly(R))
        s(self, "_verr", float(err))

    def _hbracket(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        self._ensure_h()
        return self._A, self._bin, self._bout

    # -- properties -----------------------------------------------------------------
    @property
    def dim(self) -> int:
        """Ambient dimension ``n``."""
        return self._n

    @property
    def A(self) -> np.ndarray:
        """(m, n) read-only array of the (outer) H-representation."""
        self._ensure_h()
        return self._A

    @property
    def b(self) -> np.ndarray:
        """(m,) read-only array of the (outer) H-representation."""
        self._ensure_h()
        return self._bout

    @property
    def vertices(self) -> np.ndarray:
        """(k, n) read-only array of vertices (cdd-enumerated and verified if not given)."""
        self._ensure_v()
        return self._V

    @property
    def rays(self) -> np.ndarray:
        """(r, n) read-only array of rays; lines appear as two opposite rays."""
        self._ensure_v()
        return self._R

    @property
    def n_facets(self) -> int:
        """Number of rows of the H-representation (may include redundant rows)."""
        return self.A.shape[0]

    @property
    def n_vertices(self) -> int:
        """Number of extreme points (what a report calls vertices).

        :attr:`vertices` holds every generator that could not be proved
        redundant, so it may include near-duplicates of a vertex that rounding
        cannot separate; this count merges them (Qhull at its precision). For an
        unbounded or lower-dimensional set it is the number of stored vertices.
        Informational only: nothing sound depends on it.
        """
        if self.rays.shape[0]:
            return self.vertices.shape[0]
        return count_extreme(self.vertices)

    def __repr__(self) -> str:
        try:
            parts = []
            if self._A is not None:
                parts.append(f"{self._A.shape[0]} facets")
            if self._V is not None:
                parts.append(f"{self._V.shape[0]} vertices")
                if self._R.shape[0]:
                    parts.append(f"{self._R.shape[0]} rays")
            rep = {(True, False): "H-rep", (False, True): "V-rep"}.get(
                (self._A is not None, self._V is not None), "H- and V-rep")
            return f"Polytope({rep}, dim={self._n}, {', '.join(parts)})"
        except Exception:  # noqa: BLE001 - repr must never raise
            return "Polytope(<unprintable>)"
