"""Constraint tightening of the tube MPC (Section IV, eq. (ftocp)).

``x_bar_k ∈ X ⊖ E_k``, ``v_bar_k + K x_bar_k ∈ V ⊖ K E_k`` for ``k = 0..N`` and
``x_bar_N ∈ X_F ⊖ E_N``, where ``E_k`` is the tube of :mod:`mrverify.tube.tube`
(paper convention for ``K``; ``W = T_reset S_e_bar + p``).  For an H-polytope,
``P ⊖ E = {x : a_i'x <= b_i - h(E, a_i)}``.

Soundness: the supports are certified upper bounds and ``b_i - h_i`` is rounded
down (TwoSum error, then ``np.nextafter`` toward ``-inf`` when the float
difference is above the exact one), so every tightened set is inner to the exact
one.  A tightened set that is empty is reported (set, ``k``, rows).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import linprog

from mrverify.errors import SetError
from mrverify.sets import Polytope
from mrverify.sets.core import sub_down
from mrverify.sets.core.outcomes import LINPROG_OPTIMAL
from mrverify.tube._arrays import (
    as_matrix,
    as_square,
    freeze,
    inner_hrep,
    power_rows,
    product_error,
)
from mrverify.tube._certify import SupportOracle
from mrverify.tube.tube import _horizon, tube_support

__all__ = ["Emptiness", "TightenedConstraints", "tighten", "tightened_constraints"]

logger = logging.getLogger(__name__)

def tighten(P: Polytope, supports_along_rows: Any) -> Polytope:
    """``P ⊖ E`` from ``h(E, a_i)`` for every row ``a_i`` of ``P``: ``b_i - h_i`` rounded down.

    Exact for an H-representation (redundant rows included).  ``h_i = +inf``
    gives ``-inf`` (an empty set); check with :meth:`Polytope.is_empty`.

    Examples
    --------
    >>> from mrverify.sets import Polytope
    >>> X = Polytope.from_box(lower=[-1.0], upper=[1.0])
    >>> Xt = tighten(X, [0.25, 0.25])
    >>> sorted(np.asarray(Xt.b).tolist())
    [0.75, 0.75]
    """
    A, b = inner_hrep(P)             # tighten the inner side of P's bracket
    h = np.asarray(supports_along_rows, dtype=float).reshape(-1)
    if h.shape != b.shape:
        raise SetError(f"supports_along_rows must have one entry per row of P ({b.size}), "
                         f"got shape {np.shape(supports_along_rows)}")
    if np.any(np.isnan(h)):
        raise SetError("supports_along_rows must not contain NaN")
    with np.errstate(invalid="ignore"):
        bt = np.where(np.isposinf(h), -np.inf, sub_down(b, h))
    return Polytope(A, bt)


@dataclass(frozen=True)
class Emptiness:
    """A tightened set found empty: which set, which step ``k``, which rows."""

    kind: str          # "state", "input" or "terminal"
    k: int
    rows: tuple
    reason: str


@dataclass(frozen=True)
class TightenedConstraints:
    """``X ⊖ E_k``, ``V ⊖ K E_k`` for ``k = 0..N`` and ``X_F ⊖ E_N`` (inner, rounded down).

    Attributes
    ----------
    N : int
    state_A : ndarray (m_x, n); state_b : ndarray (N+1, m_x)
    input_A : ndarray (m_v, d); input_b : ndarray (N+1, m_v)
        Constraint on the nominal input ``v_bar_k + K x_bar_k``.
    state_support, input_support : ndarray
        The certified ``h(E_k, a_i)`` and ``h(K E_k, a_j)`` that were subtracted.
    terminal_A, terminal_b : ndarray or None
    empty : tuple of Emptiness
        Every tightened set found empty (an empty tuple when all are nonempty).
    """

    N: int
    state_A: np.ndarray
    state_b: np.ndarray
    input_A: np.ndarray
    input_b: np.ndarray
    state_support: np.ndarray
    input_support: np.ndarray
    terminal_A: np.ndarray | None
    terminal_b: np.ndarray | None
    empty: tuple

    @property
    def feasible(self) -> bool:
        """``True`` when no tightened set is empty."""
        return not self.empty

    def state_set(self, k: int) -> Polytope:
        return Polytope(self.state_A, self.state_b[k])

    def input_set(self, k: int) -> Polytope:
        return Polytope(self.input_A, self.input_b[k])

    def terminal_set(self) -> Polytope | None:
        return None if self.terminal_A is None else Polytope(self.terminal_A, self.terminal_b)


def tightened_constraints(X: Polytope, V: Polytope, K: Any, A_K: Any, W: Any, N: int, *,
                          terminal: Polytope | None = None) -> TightenedConstraints:
    """Tightened state, input and terminal constraints of the tube MPC (certified, inner).

    Parameters
    ----------
    X : Polytope (state constraints ``X_d ∩ S_x``), dimension n
    V : Polytope (input set), dimension d
    K : array_like (d, n), paper convention
    A_K : array_like (n, n)
    W : Polytope or Ellipsoid, dimension n
    N : int
    terminal : Polytope, optional
        ``X_F``; its tightening ``X_F ⊖ E_N`` is included.

    Examples
    --------
    >>> from mrverify.sets import Polytope
    >>> X = Polytope.from_box(lower=[-3.0], upper=[3.0])
    >>> V = Polytope.from_box(lower=[-1.0], upper=[1.0])
    >>> W = Polytope.from_box(lower=[-0.5], upper=[0.5])
    >>> tc = tightened_constraints(X, V, [[-0.5]], [[0.5]], W, 2)
    >>> tc.feasible, float(tc.state_b[2].max()) <= 2.25
    (True, True)
    """
    A_K = as_square(A_K, "A_K")
    n = A_K.shape[0]
    N = _horizon(N)
    if X.dim != n:
        raise SetError(f"X must have dimension {n}, got {X.dim}")
    K = as_matrix(np.atleast_2d(np.asarray(K, dtype=float)), "K", rows=V.dim, cols=n)
    XA, VA = inner_hrep(X)[0], inner_hrep(V)[0]
    blocks = [XA, VA @ K]
    if terminal is not None:
        if terminal.dim != n:
            raise SetError(f"terminal must have dimension {n}, got {terminal.dim}")
        blocks.append(inner_hrep(terminal)[0])
    C = np.vstack(blocks)
    # the exact input direction K'a_j is computed in floats: take its error into account
    sizes = np.cumsum([0] + [b.shape[0] for b in blocks])
    h = tube_support(A_K, W, C, N, sound=True)
    if VA.shape[0]:
        extra = _input_direction_error(VA, K, A_K, W, N)
        h[:, sizes[1]:sizes[2]] = np.nextafter(h[:, sizes[1]:sizes[2]] + extra, np.inf)
    hx, hv = h[:, : sizes[1]], h[:, sizes[1]: sizes[2]]
    xb = np.vstack([np.asarray(tighten(X, hx[k]).b, float) for k in range(N + 1)])
    vb = np.vstack([np.asarray(tighten(V, hv[k]).b, float) for k in range(N + 1)])
    empty = [e for k in range(N + 1) for e in (_emptiness("state", k, XA, xb[k]),
                                               _emptiness("input", k, VA, vb[k])) if e]
    TA = Tb = None
    if terminal is not None:
        TA = inner_hrep(terminal)[0]
        Tb = np.asarray(tighten(terminal, h[N, sizes[2]:]).b, float)
        e = _emptiness("terminal", N, TA, Tb)
        if e:
            empty.append(e)
    for e in empty:
        logger.warning("tightened %s set at k = %d is empty: %s", e.kind, e.k, e.reason)
    TA, Tb = (None, None) if TA is None else (freeze(TA), freeze(Tb))
    return TightenedConstraints(N, freeze(XA), freeze(xb), freeze(VA), freeze(vb), freeze(hx),
                                freeze(hv), TA, Tb, tuple(empty))


def _input_direction_error(VA: np.ndarray, K: np.ndarray, A_K: np.ndarray, W: Any,
                           N: int) -> np.ndarray:
    """Bound on ``h(E_k, K'a) - h(E_k, fl(K'a))``: ``|ΔK'a|' Σ_j |A^j|' R_W``."""
    dK = product_error(VA, K, VA @ K)          # exact |fl(a'K) - a'K| (0 for a = ±e_j)
    if not np.any(dK):
        return np.zeros((N + 1, VA.shape[0]))
    R = SupportOracle(W, A_K.shape[0]).upper(np.vstack([np.eye(len(A_K)), -np.eye(len(A_K))]))
    R = np.maximum(R[: len(A_K)], R[len(A_K):])
    D, E = power_rows(np.abs(A_K), dK, N)        # |dK| |A|^j bounds |dK A^j| (then inflate)
    per = ((D + E) @ R) * (1 + 1e-12)            # (N, m_v)
    return np.vstack([np.zeros((1, VA.shape[0])), np.cumsum(per, axis=0) * (1 + 1e-12)])


def _emptiness(kind: str, k: int, A: np.ndarray, b: np.ndarray) -> Emptiness | None:
    """Detect an empty ``{A x <= b}``: ``-inf`` rows, opposite rows, then an LP with Farkas rows."""
    if A.shape[0] == 0:
        return None
    bad = np.flatnonzero(np.isneginf(b))
    if bad.size:
        return Emptiness(kind, k, tuple(int(i) for i in bad),
                         f"row(s) {bad.tolist()}: the tube is unbounded along them")
    zero = ~np.any(A, axis=1)                    # 0'x <= b_i: empty iff b_i < 0, else no row
    bad = np.flatnonzero(zero & (b < 0))
    if bad.size:
        return Emptiness(kind, k, (int(bad[0]),),
                         f"row {int(bad[0])} reads 0 <= {b[bad[0]]:.6g}: no point satisfies it")
    keep = np.flatnonzero(~zero)
    if keep.size == 0:
        return None
    A, b = A[keep], b[keep]
    An = A / np.linalg.norm(A, axis=1, keepdims=True)
    for i in range(A.shape[0]):
        opp = np.flatnonzero(np.all(np.abs(An + An[i]) <= 1e-12, axis=1))
        for j in opp:
            si = b[i] / np.linalg.norm(A[i])
            sj = b[j] / np.linalg.norm(A[j])
            if j > i and si + sj < 0:
                return Emptiness(kind, k, (int(keep[i]), int(keep[j])),
                                 f"rows {int(keep[i])} and {int(keep[j])} are opposite and their tightened bounds "
                                 f"{b[i]:.6g}, {b[j]:.6g} leave a width of {si + sj:.3g} < 0")
    n = A.shape[1]
    # max t s.t. A x + t |a_i| <= b: t* < 0 means empty; the duals name the conflicting rows
    norms = np.linalg.norm(A, axis=1)
    res = linprog(np.r_[np.zeros(n), -1.0], A_ub=np.c_[A, norms], b_ub=b,
                  bounds=[(None, None)] * n + [(None, 1.0)], method="highs")
    if res.status == LINPROG_OPTIMAL and -res.fun < -1e-9 * (1 + np.abs(b).max()):
        y = -np.asarray(res.ineqlin.marginals)
        rows = tuple(int(keep[i]) for i in np.flatnonzero(y > 1e-9 * max(1.0, y.max())))
        return Emptiness(kind, k, rows, f"rows {list(rows)} are jointly inconsistent "
                                        f"(Chebyshev radius {-res.fun:.3g} < 0)")
    return None
