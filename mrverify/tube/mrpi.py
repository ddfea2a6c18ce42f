"""Outer ε-approximation of the minimal RPI set (Raković, Kerrigan, Kouramas, Mayne,
IEEE TAC 2005), for ``x+ = A_K x + w``, ``w ∈ W`` (paper convention, see
:mod:`mrverify.tube.discretise`).

Soundness: the returned set ``{a_i'x <= b_i}`` uses the facet normals of the
computed hull of ``F_s`` but right-hand sides ``b_i >= h(F_s, a_i) / (1 - α)``
that are certified upper bounds (exact support sums, ``α`` rounded up), so it
contains ``F_∞`` even when the floating-point hull lost vertices.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any

import numpy as np

from mrverify.errors import SetError, SetResult
from mrverify.sets import Polytope
from mrverify.sets.core import U
from mrverify.tube._arrays import as_square, convex_hull, inner_hrep, power_rows
from mrverify.tube._certify import SupportOracle
from mrverify.tube.tube import tube_support

__all__ = ["MRPIResult", "mrpi_outer"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class MRPIResult:
    """Outcome of :func:`mrpi_outer` (Raković et al., IEEE TAC 2005).

    Attributes
    ----------
    status : {"converged", "unbounded-mode", "iteration-limit"}
        Values of :class:`mrverify.errors.SetResult`.
    set : Polytope or None
        ``(1 - α)^{-1} F_s ⊇ F_∞``, right-hand sides certified upper bounds.
    s : int
    alpha : float
        Certified upper bound of ``α(s)``.
    M : float
        ``M(s)``.
    reason : str
    """

    status: str
    set: Polytope | None
    s: int
    alpha: float
    M: float
    reason: str


def mrpi_outer(A_K: Any, W: Polytope, *, eps: float, max_s: int = 200) -> MRPIResult:
    """Outer ε-approximation of the minimal RPI set ``F_∞ = ⊕_{i>=0} A_K^i W``.

    Smallest ``s`` with ``α(s) <= ε / (ε + M(s))``, where
    ``α(s) = max_i h(W, (A_K^s)' f_i) / g_i`` (``W = {f_i'w <= g_i}``, ``g_i > 0``) and
    ``M(s) = max_j Σ_{i<s} max(h(W, (A_K^i)' e_j), h(W, -(A_K^i)' e_j))``; then
    ``F_∞ ⊆ (1 - α)^{-1} F_s ⊆ F_∞ ⊕ ε B_∞``, ``F_s = ⊕_{i<s} A_K^i W``.

    Examples
    --------
    >>> from mrverify.sets import Polytope
    >>> W = Polytope.from_box(lower=[-1.0], upper=[1.0])
    >>> r = mrpi_outer([[0.5]], W, eps=1e-3)
    >>> r.status, r.s, float(r.set.support(np.array([1.0]))) >= 2.0
    ('converged', 11, True)
    """
    A = as_square(A_K, "A_K")
    n = A.shape[0]
    eps = float(eps)
    if not np.isfinite(eps) or eps <= 0:
        raise SetError(f"eps must be a positive number, got {eps!r}")
    oracle = SupportOracle(W, n)
    f, gw = inner_hrep(W)            # A^s W ⊆ α {f w <= g_in} ⊆ α W
    if f.shape[0] == 0 or np.any(gw <= 0):
        raise SetError("mrpi_outer needs W = {f_i'w <= g_i} with g_i > 0 (0 in the interior)")
    rho = float(np.max(np.abs(np.linalg.eigvals(A))))
    if rho >= 1:
        return MRPIResult(SetResult.UNBOUNDED_MODE.value, None, 0, np.nan, np.nan,
                          f"A_K is not Schur (spectral radius {rho:.6g}): F_∞ is unbounded "
                          f"or not defined")
    axes = np.vstack([np.eye(n), -np.eye(n)])
    Aj, M = np.eye(n), np.zeros(n)
    for s in range(1, int(max_s) + 1):
        hax = oracle.value(axes @ Aj)
        M = M + np.maximum(hax[:n], hax[n:])
        Aj = Aj @ A
        alpha = float(np.max(oracle.value(f @ Aj) / gw))
        Ms = float(np.max(M))
        if alpha <= eps / (eps + Ms):
            return _mrpi_set(A, W, oracle, f, gw, s, Ms)
    return MRPIResult(SetResult.ITERATION_LIMIT.value, None, int(max_s), alpha, Ms,
                      f"α(s) <= ε/(ε + M(s)) not reached for s <= {max_s}")


def _mrpi_set(A, W, oracle, f, gw, s, Ms) -> MRPIResult:
    n = A.shape[0]
    D, E = _powers(A, f, s)
    a_up = float(np.max(np.nextafter(oracle.upper(D, E) / gw, np.inf)))
    a_up = float(np.nextafter(a_up, np.inf))
    if a_up >= 1:
        return MRPIResult(SetResult.ITERATION_LIMIT.value, None, s, a_up, Ms, "certified α(s) >= 1")
    V, VW, Aj = np.zeros((1, n)), np.asarray(W.vertices, float), np.eye(n)
    for _ in range(s):                  # vertices of F_{i+1} = F_i ⊕ A^i W, pruned by a hull
        V, normals = convex_hull((V[:, None, :] + (VW @ Aj.T)[None, :, :]).reshape(-1, n))
        Aj = Aj @ A
    normals = np.vstack([normals, np.eye(n), -np.eye(n)])
    h = tube_support(A, oracle, normals, s, sound=True)[s]
    scale = np.nextafter(1.0 / np.nextafter(1.0 - a_up, -np.inf), np.inf)
    b = np.nextafter(np.nextafter(h * scale, np.inf) + 4 * U * np.abs(h * scale), np.inf)
    P = Polytope(normals, b).remove_redundancy()
    return MRPIResult(SetResult.CONVERGED.value, P, s, a_up, Ms,
                      f"s = {s}: α(s) <= {a_up:.3g} <= ε/(ε + M(s)) with M(s) = {Ms:.6g}")


def _powers(A, C, s):
    D, E = power_rows(A, C, s + 1)
    return D[s], E[s]
