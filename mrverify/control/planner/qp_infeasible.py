"""Infeasibility of the condensed FTOCP proved by a Farkas certificate, checked here.

The condensed QP of :mod:`mrverify.control.planner.qp_dense` has the rows
``G V <= b_in - E x`` (all inequality rows of the sparse QP, unscaled). By
Farkas' lemma it is infeasible at ``x`` when some ``y >= 0`` has ``G' y = 0``
and ``y' (b_in - E x) < 0``.

Where the certificate comes from does not matter to the proof;
:class:`~mrverify.control.planner.qp_dense.DenseMpcQp` takes the multipliers of the
least-violation problem ``min 0.5 s^2 + 0.5 eps |V|^2`` s.t. ``G V - s <= bu``
(always feasible; DAQP solves it in microseconds), which meet ``G' y =
-eps V`` and ``y' bu = -s^2 - eps |V|^2``: a certificate up to a small
``r = G' y``. The test (:meth:`FarkasTest.margin`) is the one that holds
despite ``r``: for any feasible ``V``, ``0 <= y' (b_in - E x - G V) = y'
(b_in - E x) - r' V`` and ``|V_i| <= w_i`` (the bounds :func:`input_bounds`
computes once, by linear programs over the polytope of all ``(V, x)`` that
meet the rows, padded), so

    y' (b_in - E x) + |r|' w < -MARGIN * (|y|' |b_in| + (|E|' y)' |x| + |r|' w)

proves the start infeasible. :data:`MARGIN` (1e-6, relative) is far above the
rounding of these sums (about 1e-16 times the scale per term) and above
Clarabel's feasibility tolerance (1e-8), so a start proved infeasible here is
one Clarabel would not call solved either. The answer depends on ``x`` alone.
"""

from __future__ import annotations

import logging

import numpy as np

__all__ = ["MARGIN", "FarkasTest", "input_bounds"]

logger = logging.getLogger(__name__)

#: Relative margin by which a certificate must prove a start infeasible.
MARGIN = 1e-6

_BOUNDS: dict[bytes, np.ndarray | None] = {}


def input_bounds(G: np.ndarray, E: np.ndarray, b_in: np.ndarray) -> np.ndarray | None:
    """``w`` with ``|V_i| <= w_i`` for every ``(V, x)`` with ``G V + E x <= b_in``, or None.

    Each bound is the optimum of a linear program (scipy's HiGHS), padded by 0.1 %
    and 1e-3 so that the LP's tolerances cannot make it too small. None when a
    program is unbounded or not solved to optimality (no certificate is then
    accepted). Computed once per distinct ``(G, E, b_in)`` in a process.

    Examples
    --------
    >>> G, E = np.array([[1.0], [-1.0]]), np.zeros((2, 1))
    >>> input_bounds(G, E, np.array([2.0, 3.0])).round(6).tolist()    # 3 * 1.001 + 1e-3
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
                logger.info("no input bounds for checking infeasibility certificates: the LP "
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


class FarkasTest:
    """Whether ``y`` proves the condensed rows infeasible at ``x`` (module docstring).

    Parameters
    ----------
    G : ndarray, shape (m, nV)
        The condensed rows on the inputs (unscaled, all of them).
    E : ndarray, shape (m, n)
    b_in : ndarray, shape (m,)
    bounds : ndarray, shape (nV,) or None
        :func:`input_bounds`; None: nothing is ever proved.
    """

    def __init__(self, G: np.ndarray, E: np.ndarray, b_in: np.ndarray,
                 bounds: np.ndarray | None) -> None:
        self._Gt, self._Et = np.ascontiguousarray(G.T), np.ascontiguousarray(E.T)
        self._b = np.asarray(b_in, dtype=float)
        self._absb, self._absEt = np.abs(self._b), np.abs(self._Et)
        self._w = bounds

    def margin(self, y: np.ndarray, x: np.ndarray) -> float | None:
        """The relative margin by which ``y`` (clipped to >= 0) proves ``x`` infeasible, or None.

        Examples
        --------
        >>> G, E, b = np.array([[1.0], [-1.0]]), np.array([[0.0], [-1.0]]), np.array([1.0, -3.0])
        >>> test = FarkasTest(G, E, b, np.array([1.0]))      # V <= 1 and V >= 3 - x
        >>> round(test.margin(np.array([1.0, 1.0]), np.array([0.0])), 3)   # (1 - 3) / (1 + 3)
        0.5
        >>> test.margin(np.array([1.0, 1.0]), np.array([2.5])) is None      # feasible there
        True
        """
        if self._w is None:
            return None
        y = np.maximum(np.asarray(y, dtype=float).reshape(-1), 0.0)
        x = np.asarray(x, dtype=float).reshape(-1)
        if y.shape != self._b.shape or x.shape != (self._Et.shape[0],):
            return None
        slack = np.abs(self._Gt @ y) @ self._w
        value = y @ self._b - (self._Et @ y) @ x + slack
        scale = y @ self._absb + (self._absEt @ y) @ np.abs(x) + slack
        # written so that NaN (and a zero y) proves nothing
        if value < -MARGIN * scale and scale > 0.0:
            return float(-value / scale)
        return None
