"""Infeasibility of the condensed FTOCP decided without a solve, from a certificate.

The condensed QP of :mod:`mrverify.control.qp_dense` has the rows
``G V <= b_in - E x`` (all inequality rows of the sparse QP, unscaled). By
Farkas' lemma it is infeasible at ``x`` when some ``y >= 0`` has ``G' y = 0``
and ``y' (b_in - E x) < 0``. ``G' y = 0`` does not depend on ``x``, so a
certificate Clarabel returned for one start proves every start ``x`` where
``y' (b_in - E x)`` is negative, which costs a dot product instead of a solve.

Clarabel's certificate meets ``G' y = r`` with a small ``r`` only, so the
test is the one that holds despite ``r``: for any feasible ``V``,
``0 <= y' (b_in - E x - G V) = y' (b_in - E x) - r' V`` and ``|V_i| <= w_i``
(the bounds :func:`input_bounds` computes once, by linear programs over the
polytope of all ``(V, x)`` that meet the rows, padded), so

    y' (b_in - E x) + |r|' w < -MARGIN * (|y|' |b_in| + (|E|' y)' |x| + |r|' w)

proves the start infeasible. :data:`MARGIN` (1e-6, relative) is far above the
rounding of these sums (about 1e-16 times the scale per term) and above
Clarabel's feasibility tolerance (1e-8), so a start proved infeasible here is
one Clarabel would not call solved either.

A planner keeps the certificates of its own infeasible solves since its last
``reset()`` (:class:`CertificatePool`), so that a trial's answers depend on
that trial alone.
"""

from __future__ import annotations

import logging

import numpy as np

__all__ = ["MARGIN", "CertificatePool", "input_bounds"]

logger = logging.getLogger(__name__)

#: Relative margin by which a certificate must prove a start infeasible.
MARGIN = 1e-6
#: Most certificates a pool keeps (the oldest go first).
CAPACITY = 16

_BOUNDS: dict[bytes, np.ndarray | None] = {}


def input_bounds(G: np.ndarray, E: np.ndarray, b_in: np.ndarray) -> np.ndarray | None:
    """``w`` with ``|V_i| <= w_i`` for every ``(V, x)`` with ``G V + E x <= b_in``, or None.

    Each bound is the optimum of a linear program (scipy's HiGHS), padded by 0.1 %
    and 1e-3 so that the LP's tolerances cannot make it too small. None when a
    program is unbounded or not solved to optimality (no certificate is then reused).
    Computed once per distinct ``(G, E, b_in)`` in a process.

    Examples
    --------
    >>> G, E = np.array([[1.0], [-1.0]]), np.zeros((2, 1))
    >>> input_bounds(G, E, np.array([2.0, 3.0])).tolist()
    [3.004]
    """
    key = b"".join(np.ascontiguousarray(a, dtype=float).tobytes() for a in (G, E, b_in))
    key += repr((G.shape, E.shape)).encode()
    if key in _BOUNDS:
        return _BOUNDS[key]
    from scipy.optimize import linprog

    nV, n = G.shape[1], E.shape[1]
    J = np.hstack([G, E])
    w = np.zeros(nV)
    result: np.ndarray | None = w
    for i in range(nV):
        for sign in (1.0, -1.0):
            c = np.zeros(nV + n)
            c[i] = -sign
            lp = linprog(c, A_ub=J, b_ub=b_in, bounds=[(None, None)] * (nV + n), method="highs")
            if lp.status != 0:
                logger.info("no input bounds for reusing infeasibility certificates: the LP "
                            "for V[%d] ended with status %d (%s)", i, lp.status, lp.message)
                result = None
                break
            w[i] = max(w[i], abs(float(lp.fun)))
        if result is None:
            break
    if result is not None:
        result = w * 1.001 + 1e-3
    _BOUNDS[key] = result
    return result


class CertificatePool:
    """Certificates of infeasibility of one planner's QP (module docstring).

    Parameters
    ----------
    G : ndarray, shape (m, nV)
        The condensed rows on the inputs (unscaled, all of them).
    E : ndarray, shape (m, n)
    b_in : ndarray, shape (m,)
    bounds : ndarray, shape (nV,) or None
        :func:`input_bounds`; None disables the pool (nothing is ever proved).
    """

    def __init__(self, G: np.ndarray, E: np.ndarray, b_in: np.ndarray,
                 bounds: np.ndarray | None) -> None:
        self._G, self._E, self._b = G, E, np.asarray(b_in, dtype=float)
        self._absb, self._absE = np.abs(self._b), np.abs(E)
        self._w = bounds
        self.clear()

    def clear(self) -> None:
        """Forget every certificate."""
        self._rows: list[tuple[float, np.ndarray, float, float, np.ndarray]] = []
        self._stack: tuple | None = None

    def __len__(self) -> int:
        return len(self._rows)

    def add(self, y_in: np.ndarray) -> None:
        """Keep ``y_in`` (the inequality part of a Clarabel certificate; clipped to >= 0)."""
        if self._w is None:
            return
        y = np.maximum(np.asarray(y_in, dtype=float).reshape(-1), 0.0)
        if y.shape != self._b.shape or not np.all(np.isfinite(y)) or not y.any():
            return
        slack = float(np.abs(self._G.T @ y) @ self._w)
        if not np.isfinite(slack):
            return
        self._rows.append((float(y @ self._b), self._E.T @ y, slack, float(y @ self._absb),
                           self._absE.T @ y))
        del self._rows[:-CAPACITY]
        self._stack = None

    def proves(self, x: np.ndarray) -> float | None:
        """The relative margin by which a kept certificate proves ``x`` infeasible, or None."""
        if not self._rows:
            return None
        if self._stack is None:
            c0, c, slack, sb, sE = zip(*self._rows, strict=True)
            self._stack = (np.array(c0), np.array(c), np.array(slack), np.array(sb),
                           np.array(sE))
        c0, c, slack, sb, sE = self._stack
        value = c0 - c @ x + slack
        scale = sb + sE @ np.abs(x) + slack
        rel = value / scale
        best = int(np.argmin(rel))
        # written so that NaN proves nothing
        if rel[best] < -MARGIN and scale[best] > 0.0:
            return float(-rel[best])
        return None
