"""Certified support bounds for :mod:`mrverify.tube` (private).

* :class:`HPolyCert`: upper bounds of the support of ``{x : Hx <= k}`` along a
  float direction ``d`` from an LP dual re-solved **exactly** in rationals
  (``y >= 0``, ``H'y = d`` ⇒ ``h(d) <= k'y``); when no exact certificate is
  found, the residual is charged against a certified coordinate box.  A
  vectorised variant solves on the active rows of the maximising vertex and
  charges float residuals with their a-priori error bounds.
* :class:`SupportOracle`: the disturbance set ``W`` (Polytope: vertices for the
  fast path, :class:`HPolyCert` for the certified one, points checked to lie in
  ``W`` exactly for lower bounds; Ellipsoid: the bounds of
  :meth:`mrverify.sets.Ellipsoid.support_bounds`, proved in exact arithmetic).
* :func:`nonneg_null`: exact nonnegative null vectors (Farkas certificates).
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any

import numpy as np
from scipy.optimize import linprog, nnls

from mrverify.errors import SetError
from mrverify.exact import solve_exact, to_fractions
from mrverify.sets import Ellipsoid, Polytope
from mrverify.sets.core import float_up, gamma
from mrverify.sets.core.outcomes import LINPROG_OPTIMAL
from mrverify.tube._arrays import inner_hrep


class HPolyCert:
    """Certified upper bounds of ``sup{d'x : Hx <= k}`` for one H-polytope."""

    def __init__(self, H: np.ndarray, k: np.ndarray, hint: np.ndarray | None = None):
        self.H = np.asarray(H, dtype=float)
        self.k = np.asarray(k, dtype=float)
        self.n = self.H.shape[1]
        self.hint = None if hint is None or len(hint) == 0 else np.asarray(hint, dtype=float)
        self._Hq = to_fractions(self.H) if self.H.size else [[] for _ in self.H]
        self._kq = to_fractions(self.k)[0] if self.k.size else []
        self._radius: np.ndarray | None = None

    # -- dual guesses -------------------------------------------------------------------
    def _dual_guess(self, d: np.ndarray) -> np.ndarray | None:
        if self.hint is not None:
            v = self.hint[int(np.argmax(self.hint @ d))]
            slack = self.k - self.H @ v
            act = np.flatnonzero(slack <= 1e-9 * (1.0 + np.abs(self.k)))
            if act.size:
                y_act, res = nnls(self.H[act].T, d)
                if res <= 1e-10 * (1.0 + np.abs(d).sum()):
                    y = np.zeros(len(self.k))
                    y[act] = y_act
                    return y
        res = linprog(-d, A_ub=self.H, b_ub=self.k, bounds=[(None, None)] * self.n,
                      method="highs")
        if res.status != LINPROG_OPTIMAL:
            return None
        return np.maximum(-np.asarray(res.ineqlin.marginals, dtype=float), 0.0)

    def _exact(self, d: np.ndarray, y: np.ndarray) -> Fraction | None:
        dq = to_fractions(d)[0]
        order = np.argsort(-y)
        S = [int(i) for i in order if y[i] > 1e-13 * max(1.0, float(y.max()))]
        extra = [int(i) for i in order if int(i) not in S]
        cand = [S]
        if len(S) < self.n:
            cand.append(S + extra[: self.n - len(S)])
        for rows in cand:
            if not rows:
                if all(v == 0 for v in dq):
                    return Fraction(0)
                continue
            M = [[self._Hq[i][c] for i in rows] for c in range(self.n)]
            sol = solve_exact(M, dq)
            if sol is not None and all(v >= 0 for v in sol):
                return sum((v * self._kq[i] for v, i in zip(sol, rows, strict=True)), Fraction(0))
        return None

    def radius(self) -> np.ndarray:
        """Certified ``R_i >= max |x_i|`` over the set (inf when not certified)."""
        if self._radius is None:
            R = np.zeros(self.n)
            for i in range(self.n):
                e = np.zeros(self.n)
                e[i] = 1.0
                R[i] = max(self.upper(e, allow_residual=False), self.upper(-e, allow_residual=False))
            self._radius = R
        return self._radius

    def upper(self, d: np.ndarray, *, allow_residual: bool = True) -> float:
        """Certified upper bound of ``sup{d'x : Hx <= k}`` (``+inf`` if none found)."""
        d = np.asarray(d, dtype=float)
        if not np.any(d):
            return 0.0
        if self.H.shape[0] == 0:
            return np.inf
        y = self._dual_guess(d)
        if y is None:
            return np.inf
        q = self._exact(d, y)
        if q is not None:
            return float_up(q)
        if not allow_residual:
            return np.inf
        R = self.radius()
        yq = [Fraction(float(v)) for v in y]
        r = [Fraction(float(d[c])) - sum((yq[i] * self._Hq[i][c] for i in range(len(yq)) if yq[i]),
                                         Fraction(0)) for c in range(self.n)]
        if any(r[c] != 0 and not np.isfinite(R[c]) for c in range(self.n)):
            return np.inf
        val = sum((a * b for a, b in zip(yq, self._kq, strict=True) if a), Fraction(0))
        val += sum((abs(r[c]) * Fraction(float(R[c])) for c in range(self.n) if r[c]), Fraction(0))
        return float_up(val)

    def uppers(self, D: np.ndarray, E: np.ndarray | None = None) -> np.ndarray:
        """Upper bounds for each row of ``D`` where the exact direction is within ``E``.

        Vectorised float certificates grouped by the maximising hint vertex: solve
        ``H_S' y = d`` on its active rows, clip ``y >= 0`` and charge the residual
        (with its rounding-error bound) against the certified box :meth:`radius`.
        Directions that cannot be handled so go through :meth:`upper` one by one.
        """
        D = np.atleast_2d(np.asarray(D, dtype=float))
        out = np.full(D.shape[0], np.inf)
        R = self.radius() if self.hint is not None else np.full(self.n, np.inf)
        todo = np.ones(D.shape[0], dtype=bool)
        if self.hint is not None and np.all(np.isfinite(R)):
            g = 2.0 * gamma(self.H.shape[0] + self.n + 2)
            best = np.argmax(self.hint @ D.T, axis=0)
            for vi in np.unique(best):
                sel = np.flatnonzero(best == vi)
                slack = self.k - self.H @ self.hint[vi]
                act = np.flatnonzero(slack <= 1e-9 * (1.0 + np.abs(self.k)))
                if act.size == 0:
                    continue
                Hs, ks, Dg = self.H[act], self.k[act], D[sel]
                Y = np.maximum(np.linalg.lstsq(Hs.T, Dg.T, rcond=None)[0], 0.0)   # (|S|, g)
                r = Dg.T - Hs.T @ Y
                r_err = g * (np.abs(Dg.T) + np.abs(Hs.T) @ Y)
                val = ks @ Y + g * (np.abs(ks) @ Y)
                val = val + ((np.abs(r) + r_err) * R[:, None]).sum(axis=0) * (1.0 + g)
                out[sel] = np.nextafter(val + np.abs(val) * g, np.inf)
                todo[sel] = False
        for i in np.flatnonzero(todo):
            out[i] = self.upper(D[i])
        if E is not None and np.any(E):
            E = np.atleast_2d(E)
            R = self.radius()
            with np.errstate(invalid="ignore"):
                extra = np.where(E > 0, E * R, 0.0).sum(axis=1)
            out = np.nextafter(out + extra * (1 + 2.0 * gamma(self.n + 2)), np.inf)
        return out


class SupportOracle:
    """Support of one set ``W`` along many directions.

    Parameters
    ----------
    W : Polytope or Ellipsoid
        Only these two: every bound the oracle certifies comes from their own
        certified methods (exact LP duals for a polytope,
        :meth:`~mrverify.sets.Ellipsoid.support_bounds` for an ellipsoid).
    dim : int
        Expected dimension of ``W``.
    """

    def __init__(self, W: Any, dim: int):
        if not isinstance(W, Polytope | Ellipsoid):
            raise TypeError(f"W must be a Polytope or an Ellipsoid, got {type(W).__name__}")
        if W.dim != dim:
            raise SetError(f"W must have dimension {dim}, got {W.dim}")
        self.W = W
        self.dim = dim
        self.polytope = isinstance(W, Polytope)
        self._V: np.ndarray | None = None
        self._Vin: np.ndarray | None = None
        self._cert: HPolyCert | None = None
        self._radius: np.ndarray | None = None
        if self.polytope:
            if not W.is_bounded():
                raise SetError("W must be bounded (a tube of an unbounded disturbance set is "
                                 "unbounded)")
            self._V = np.asarray(W.vertices, dtype=float)

    def value(self, D: np.ndarray) -> np.ndarray:
        """Float support ``h(W, d)`` for each row of ``D`` (round to nearest)."""
        D = np.atleast_2d(D)
        if self._V is not None:
            return np.max(self._V @ D.T, axis=0)
        return np.asarray(self.W.support(D), dtype=float).reshape(D.shape[0])

    def _ellipsoid_radius(self) -> np.ndarray:
        """Certified ``R_i >= max |x_i|`` over the ellipsoid (its support along ±e_i)."""
        if self._radius is None:
            eye = np.eye(self.dim)
            hi = self.W.support_bounds(np.vstack([eye, -eye]))[1]
            self._radius = np.maximum(hi[: self.dim], hi[self.dim:])
        return self._radius

    def upper(self, D: np.ndarray, E: np.ndarray | None = None) -> np.ndarray:
        """Certified upper bound of ``h(W, d)`` for exact directions within ``E`` of ``D``."""
        D = np.atleast_2d(D)
        if self.polytope:
            if self._cert is None:
                self._cert = HPolyCert(np.asarray(self.W.A, float), np.asarray(self.W.b, float),
                                       hint=self._V)
            return self._cert.uppers(D, E)
        hi = np.asarray(self.W.support_bounds(D)[1], dtype=float)   # proved in exact arithmetic
        if E is None or not np.any(E):
            return hi
        # h(W, d + e) <= h(W, d) + |e|' R with R_i >= max |x_i| over W
        extra = np.atleast_2d(E) @ self._ellipsoid_radius()       # >= 0
        val = hi + extra
        g = 2.0 * gamma(self.dim + 2)         # rounding of the product and of the sum
        return np.nextafter(val + (np.abs(val) + extra) * g, np.inf)

    def upper_exact(self, D: np.ndarray) -> np.ndarray:
        """Like :meth:`upper` (exact directions), one exact rational certificate per row.

        Slower, but exact whenever the certificate is: use it where a bound must
        meet a right-hand side with zero slack (invariance proofs).
        """
        D = np.atleast_2d(D)
        if not self.polytope:
            return self.upper(D)
        if self._cert is None:
            self._cert = HPolyCert(np.asarray(self.W.A, float), np.asarray(self.W.b, float),
                                   hint=self._V)
        return np.array([self._cert.upper(d) for d in D])

    def lower(self, D: np.ndarray) -> np.ndarray:
        """Certified lower bound of ``h(W, d)`` (points checked to lie in ``W`` exactly)."""
        D = np.atleast_2d(D)
        if not self.polytope:
            return np.asarray(self.W.support_bounds(D)[0], dtype=float)  # proved exactly
        V = self.inside_vertices()
        if V.shape[0] == 0:
            return np.full(D.shape[0], -np.inf)
        g = 2.0 * gamma(self.dim + 2)
        val = np.max(V @ D.T - g * (np.abs(V) @ np.abs(D).T), axis=0)
        return np.nextafter(val - np.abs(val) * g, -np.inf)

    def inside_vertices(self) -> np.ndarray:
        """Points of the polytope ``W`` near its stored vertices, checked to lie in ``W`` exactly.

        A vertex enumerated in floating point may violate a row by an ulp; it is
        then pulled toward the Chebyshev centre (by 1e-9, 1e-6, 1e-3) until it
        satisfies the inner H-representation exactly. Empty for an ellipsoid.
        """
        if self._Vin is not None:
            return self._Vin
        if not self.polytope:
            self._Vin = np.zeros((0, self.dim))
            return self._Vin
        A_in, b_in = inner_hrep(self.W)
        if not np.all(np.isfinite(b_in)):            # inner side not certified
            self._Vin = self._V[:0]
            return self._Vin
        Aq = to_fractions(A_in)
        bq = to_fractions(b_in)[0]

        def inside(x):
            return all(sum((a * Fraction(float(xi)) for a, xi in zip(row, x, strict=True)),
                           Fraction(0)) <= bi for row, bi in zip(Aq, bq, strict=True))
        try:
            c = np.asarray(self.W.chebyshev_center()[0], dtype=float)
        except SetError:  # no centre (empty inner description): keep only exact vertices
            c = None
        pts = []
        for v in self._V:
            for tau in (0.0, 1e-9, 1e-6, 1e-3):
                x = v if tau == 0.0 or c is None else c + (1.0 - tau) * (v - c)
                if inside(x):
                    pts.append(x)
                    break
                if c is None:
                    break
        self._Vin = np.array(pts).reshape(-1, self.dim)
        return self._Vin


def nonneg_null(Q: list, y_guess: list) -> list | None:
    """A nonnegative ``y`` with ``Σ y_s Q_s = 0`` exactly (rationals), near ``y_guess``."""
    s = len(Q)
    for drop in range(s):          # fix y_drop = guess, solve the others exactly
        others = [i for i in range(s) if i != drop]
        fixed = Fraction(y_guess[drop]).limit_denominator(10**6)
        if fixed <= 0:
            continue
        M = [[Q[i][c] for i in others] for c in range(len(Q[0]))]
        rhs = [-fixed * Q[drop][c] for c in range(len(Q[0]))]
        sol = solve_exact(M, rhs) if others else ([] if all(v == 0 for v in rhs) else None)
        if sol is not None and all(v >= 0 for v in sol):
            y = [Fraction(0)] * s
            y[drop] = fixed
            for i, v in zip(others, sol, strict=True):
                y[i] = v
            return y
    return None
