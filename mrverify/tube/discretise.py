"""Discrete uncertain planning model of Section IV (Rosolia & Ames).

The planning model ``x_bar' = A x_bar + B v`` is held constant over one planner
period ``T`` (zero-order hold), giving ``x_bar(t_{k+1}) = A_bar x_bar(t_k) + B_bar v``.

Conventions
-----------
* **Gain sign.**  ``K`` is always stored in the paper's convention: the planner
  applies ``v = v_bar + K x`` and the tube closed loop is
  ``A_K = T_reset (A_bar + B_bar K)``, ``B_K = T_reset B_bar``, where ``T_reset``
  is the matrix of the affine reset map ``Delta(x) = T_reset x + p``
  (Assumption 1; identity and zero by default).  The authors' published code
  uses ``A_bar - B_bar K_pub``; hence ``K = -K_pub`` (:func:`convert_gain`).
  The paper prints ``K = [0, -7.3989, -10.435, -3.7039]`` next to the "+"
  convention; taken literally, ``A_bar + B_bar K`` then has spectral radius
  about 7.93 at ``T = 0.5`` (unstable).  With the published "-" convention it is
  Schur except for the position integrator (eigenvalue exactly 1).
* **Disturbance.**  ``W = Delta(S_e_bar) = T_reset S_e_bar + p`` where
  ``S_e_bar`` is a polytope containing the low-level error set ``S_e``.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla

from mrverify.errors import SetError
from mrverify.tube._arrays import as_matrix, as_square, freeze

__all__ = ["closed_loop", "DiscreteModel", "convert_gain", "discretise", "lqr_gain", "spectral_radius"]

logger = logging.getLogger(__name__)


def discretise(A: Any, B: Any, period: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretisation by the block-matrix exponential (Van Loan).

    ``exp([[A, B], [0, 0]] T) = [[A_bar, B_bar], [0, I]]`` with ``A_bar = e^{AT}``
    and ``B_bar = int_0^T e^{A(T-s)} B ds``.

    Parameters
    ----------
    A : array_like, shape (n, n)
    B : array_like, shape (n, d) or (n,)
    period : float
        Planner period ``T > 0`` in seconds.

    Returns
    -------
    A_bar, B_bar : ndarray, shapes (n, n) and (n, d)

    Examples
    --------
    >>> Ab, Bb = discretise([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], 0.5)
    >>> Ab.round(3).tolist(), Bb.round(3).ravel().tolist()
    ([[1.0, 0.5], [0.0, 1.0]], [0.125, 0.5])
    """
    A = as_square(A, "A")
    n = A.shape[0]
    B = as_matrix(B, "B", rows=n, vector_as_column=True)
    period = _positive(period, "period")
    d = B.shape[1]
    M = np.zeros((n + d, n + d))
    M[:n, :n] = A * period
    M[:n, n:] = B * period
    E = sla.expm(M)
    return E[:n, :n].copy(), E[:n, n:].copy()


def lqr_gain(A_bar: Any, B_bar: Any, Q: Any, R: Any, *, states: Any = None) -> np.ndarray:
    """Discrete infinite-horizon LQR gain in the paper's convention ``v = K x``.

    Parameters
    ----------
    A_bar, B_bar : array_like, shapes (n, n), (n, d)
    Q : array_like, shape (m, m)
        State weight of the (sub-)system, ``m = len(states)`` or ``n``.
    R : array_like or float, shape (d, d)
    states : sequence of int, optional
        Indices of the sub-system the LQR is designed on; the gain has zero
        columns for the other states (the published Segway gain uses
        ``states=[1, 2, 3]``, i.e. (v, theta, omega), leaving position out).

    Returns
    -------
    K : ndarray, shape (d, n)
        ``K = -(R + B'PB)^{-1} B'PA`` on the sub-system.

    Examples
    --------
    >>> K = lqr_gain([[1.0]], [[1.0]], [[1.0]], 1.0)
    >>> round(float(K[0, 0]), 4)
    -0.618
    """
    A_bar = as_square(A_bar, "A_bar")
    n = A_bar.shape[0]
    B_bar = as_matrix(B_bar, "B_bar", rows=n, vector_as_column=True)
    d = B_bar.shape[1]
    idx = np.arange(n) if states is None else np.asarray(states, dtype=int).ravel()
    if idx.size == 0 or len(set(idx.tolist())) != idx.size or idx.min() < 0 or idx.max() >= n:
        raise SetError(f"states must be distinct indices in 0..{n - 1}, got {list(idx)}")
    m = idx.size
    Q = as_matrix(Q, "Q", rows=m, cols=m)
    R = as_matrix(np.atleast_2d(np.asarray(R, dtype=float)), "R", rows=d, cols=d)
    As, Bs = A_bar[np.ix_(idx, idx)], B_bar[idx]
    P = sla.solve_discrete_are(As, Bs, Q, R)
    Ks = -np.linalg.solve(R + Bs.T @ P @ Bs, Bs.T @ P @ As)
    K = np.zeros((d, n))
    K[:, idx] = Ks
    return K


def convert_gain(K: Any, *, convention: str) -> np.ndarray:
    """Return a gain in the paper's convention (``v = v_bar + K x``).

    Parameters
    ----------
    K : array_like, shape (d, n) or (n,)
    convention : {"plus", "minus"}
        ``"plus"``: ``K`` already multiplies ``x`` with a plus sign (paper);
        ``"minus"``: published code, closed loop ``A_bar - B_bar K``.

    Examples
    --------
    >>> convert_gain([0.0, -7.3989], convention="minus").tolist()
    [[-0.0, 7.3989]]
    """
    K = np.atleast_2d(np.asarray(K, dtype=float))
    if K.ndim != 2:
        raise SetError(f"gain K must be a (d, n) matrix, got shape {K.shape}")
    if convention == "plus":
        return K.copy()
    elif convention == "minus":
        return -K
    else:
        raise SetError(f"unknown gain convention {convention!r}; accepted: 'plus', 'minus'")


def spectral_radius(M: Any) -> float:
    """Largest eigenvalue modulus of a square matrix.

    Examples
    --------
    >>> spectral_radius([[0.5, 1.0], [0.0, -0.9]])
    0.9
    """
    return float(np.max(np.abs(np.linalg.eigvals(as_square(M, "M")))))


@dataclass(frozen=True)
class DiscreteModel:
    """Discrete uncertain model ``x+ = A_K x + B_K v_bar + w``, ``w in W``.

    Attributes
    ----------
    A_bar, B_bar : ndarray
        ZOH discretisation at the planner period.
    K : ndarray, shape (d, n)
        Tube gain, paper convention.
    A_K, B_K : ndarray
        ``T_reset (A_bar + B_bar K)`` and ``T_reset B_bar``.
    W : Polytope
        ``T_reset S_e_bar + p``.
    reset_T, reset_p : ndarray
    """

    A_bar: np.ndarray
    B_bar: np.ndarray
    K: np.ndarray
    A_K: np.ndarray
    B_K: np.ndarray
    W: Any
    reset_T: np.ndarray
    reset_p: np.ndarray
    period: float

    @classmethod
    def build(cls, A: Any, B: Any, period: float, K: Any, S_e_outer: Any,
              reset_T: Any = None, reset_p: Any = None) -> DiscreteModel:
        """Discretise, close the loop with ``K`` (paper convention) and map ``S_e_bar``.

        Examples
        --------
        >>> from mrverify.sets import Polytope
        >>> S = Polytope.from_box(lower=[-0.1, -0.1], upper=[0.1, 0.1])
        >>> m = DiscreteModel.build([[0, 1], [0, 0]], [0, 1], 0.5, [[-1.0, -1.5]], S)
        >>> round(m.spectral_radius, 3) < 1
        True
        """
        A_bar, B_bar = discretise(A, B, period)
        n, d = B_bar.shape
        K = as_matrix(np.atleast_2d(np.asarray(K, dtype=float)), "K", rows=d, cols=n)
        T = np.eye(n) if reset_T is None else as_matrix(reset_T, "reset_T", rows=n, cols=n)
        p = np.zeros(n) if reset_p is None else np.asarray(reset_p, dtype=float).reshape(-1)
        if p.shape != (n,):
            raise SetError(f"reset_p must have shape ({n},), got {np.shape(reset_p)}")
        if getattr(S_e_outer, "dim", None) != n:
            raise SetError(f"S_e_outer must be a set of dimension {n}, "
                             f"got {type(S_e_outer).__name__} of dim {getattr(S_e_outer, 'dim', None)}")
        W = S_e_outer if reset_T is None else T @ S_e_outer
        if np.any(p != 0.0):
            W = W + p
        A_K, B_K = closed_loop(A_bar, B_bar, K, T)
        model = cls(freeze(A_bar), freeze(B_bar), freeze(K), A_K, B_K, W,
                    freeze(T), freeze(p), float(period))
        logger.debug("DiscreteModel: T=%g, spectral radius of A_K %.6g", period,
                     model.spectral_radius)
        return model

    @property
    def spectral_radius(self) -> float:
        """Spectral radius of ``A_K``."""
        return spectral_radius(self.A_K)


def closed_loop(A_bar: Any, B_bar: Any, K: Any, reset_T: Any = None) -> tuple[np.ndarray, np.ndarray]:
    """``(A_K, B_K) = (T (A_bar + B_bar K), T B_bar)``, read-only (the one place they are formed).

    ``K`` is in the paper's convention; ``reset_T`` defaults to the identity.

    Examples
    --------
    >>> A_K, B_K = closed_loop([[1.0]], [[1.0]], [[-0.5]])
    >>> A_K.tolist(), B_K.tolist()
    ([[0.5]], [[1.0]])
    """
    A_bar = as_square(A_bar, "A_bar")
    n = A_bar.shape[0]
    B_bar = as_matrix(B_bar, "B_bar", rows=n, vector_as_column=True)
    K = as_matrix(np.atleast_2d(np.asarray(K, dtype=float)), "K", rows=B_bar.shape[1], cols=n)
    T = np.eye(n) if reset_T is None else as_matrix(reset_T, "reset_T", rows=n, cols=n)
    return freeze(T @ (A_bar + B_bar @ K)), freeze(T @ B_bar)


def _positive(value: Any, name: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a positive number, got {value!r}") from None
    if not np.isfinite(v) or v <= 0:
        raise SetError(f"{name} must be a positive finite number, got {value!r}")
    return v
