"""The tube ``E_{k+1} = A_K E_k ⊕ W``, ``E_0 = {0}``, and the constraint tightening.

``E_k = ⊕_{j<k} A_K^j W`` bounds the deviation ``x_k - x_bar_k`` of the uncertain
model from the nominal plan after ``k`` planner steps (Section IV, tube MPC with
time-varying cross-section).  Its support function is the exact sum
``h(E_k, c) = Σ_{j<k} h(W, (A_K^j)' c)``.

Conventions: ``K`` in the paper's convention (planner input ``v = v_bar + K x``,
``A_K = T_reset (A_bar + B_bar K)``), ``W = T_reset S_e_bar + p``; see
:mod:`mrverify.tube.discretise`.  The nominal input constraint is on
``v_bar_k + K x_bar_k ∈ V ⊖ K E_k`` (the applied input adds ``K e_k``).

Soundness: with ``sound=True`` every support value is a certified upper bound of
the exact one (see :mod:`mrverify.sets.core`), tightened right-hand sides are
then rounded **down** (inner sets) and the polytopes ``E_k`` get right-hand sides
rounded **up** (outer sets).
"""

from __future__ import annotations

import logging
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from mrverify.errors import SetError
from mrverify.sets import Polytope
from mrverify.sets.core import add_up
from mrverify.tube._arrays import as_matrix, as_square, convex_hull, power_rows
from mrverify.tube._certify import SupportOracle

__all__ = ["PolytopeTube", "interface_dict", "outer_bound_ratios", "sound_sum", "tube_interface",
           "tube_polytopes", "tube_support"]

logger = logging.getLogger(__name__)


def sound_sum(H: np.ndarray) -> np.ndarray:
    """Cumulative sums over axis 0 with a leading zero row, each rounded up.

    ``out[k] >= Σ_{j<k} H[j]`` exactly: each addition is rounded up with the exact
    TwoSum error, so representable sums stay exact.
    """
    out = np.zeros((H.shape[0] + 1,) + H.shape[1:])
    for j in range(H.shape[0]):
        out[j + 1] = add_up(out[j], H[j])
    return out


def tube_support(A_K: Any, W: Any, directions: Any, N: int, *, sound: bool = False) -> np.ndarray:
    """Support of ``E_0..E_N`` along each direction: ``h[k, i] = h(E_k, c_i)``.

    Parameters
    ----------
    A_K : array_like, shape (n, n)
    W : Polytope, Ellipsoid or object with vectorised ``support``
    directions : array_like, shape (m, n) or (n,)
    N : int
        Horizon, ``N >= 0``.
    sound : bool
        ``False`` (default): float sums, fast.  ``True``: certified upper bounds.

    Returns
    -------
    ndarray, shape (N + 1, m); row 0 is zero (``E_0 = {0}``).

    Examples
    --------
    >>> from mrverify.sets import Polytope
    >>> W = Polytope.from_box(lower=[-1.0], upper=[1.0])
    >>> tube_support([[0.5]], W, [[1.0]], 3).ravel().tolist()
    [0.0, 1.0, 1.5, 1.75]
    """
    A_K = as_square(A_K, "A_K")
    n = A_K.shape[0]
    C = as_matrix(np.atleast_2d(np.asarray(directions, dtype=float)), "directions", cols=n)
    N = _horizon(N)
    oracle = W if isinstance(W, SupportOracle) else SupportOracle(W, n)
    m = C.shape[0]
    if not sound:
        D = np.empty((N, m, n))
        if N:
            D[0] = C
        for j in range(1, N):
            D[j] = D[j - 1] @ A_K
        h = oracle.value(D.reshape(-1, n)).reshape(N, m)
        return np.vstack([np.zeros((1, m)), np.cumsum(h, axis=0)])
    D, E = power_rows(A_K, C, N)
    h = oracle.upper(D.reshape(-1, n), E.reshape(-1, n)).reshape(N, m)
    return sound_sum(h)


@dataclass(frozen=True)
class PolytopeTube:
    """Outer polytopes of ``E_0..E_N`` (behaves like a tuple of Polytope).

    Attributes
    ----------
    sets : tuple of Polytope
        ``sets[k] ⊇ E_k``, right-hand sides are certified support upper bounds.
    exact : tuple of bool
        ``True`` where the facet normals are those of the computed hull of
        ``A_K E_{k-1} ⊕ W`` (equal to ``E_k`` up to outward rounding), ``False``
        where a template outer bound replaced it (``max_vertices`` exceeded).
    first_outer : int or None
        First ``k`` replaced by a template bound.
    n_vertices, n_facets : tuple of int
    """

    sets: tuple
    exact: tuple
    first_outer: int | None
    n_vertices: tuple
    n_facets: tuple

    def __len__(self) -> int:
        return len(self.sets)

    def __getitem__(self, k: int) -> Polytope:
        return self.sets[k]

    def __iter__(self) -> Iterator[Polytope]:
        return iter(self.sets)


def tube_polytopes(A_K: Any, W: Any, N: int, *, max_vertices: int | None = None,
                   n_random: int = 0, seed: int = 0, count_vertices: bool = True) -> PolytopeTube:
    """Polytopes ``E_0..E_N`` with complexity control.

    ``E_k = A_K E_{k-1} ⊕ W`` (vertex sums pruned by a hull) while its vertex
    count stays within ``max_vertices``.  From the first ``k0`` where it would
    exceed it, every ``E_k`` (``k >= k0``) is replaced by the template polytope
    ``{c_i' x <= h(E_k, c_i)}``, a sound outer bound with a fixed number of rows:
    ``c_i`` are the facet normals of ``E_{k0-1}``, of ``W`` and of ``A_K^j W``
    (``j < k0``, when ``A_K`` is invertible), ``±e_i`` and ``n_random`` seeded
    random directions.  In every case the right-hand sides are the certified
    support sums, so each returned set contains ``E_k``.

    Parameters
    ----------
    count_vertices : bool
        Vertex-enumerate the template bounds for ``n_vertices`` (``-1`` if
        skipped or if enumeration fails).

    Examples
    --------
    >>> from mrverify.sets import Polytope
    >>> W = Polytope.from_box(lower=[-1.0, -1.0], upper=[1.0, 1.0])
    >>> tube = tube_polytopes([[0.5, 0.0], [0.0, 0.5]], W, 2)
    >>> [P.n_vertices for P in tube]
    [1, 4, 4]
    """
    A_K = as_square(A_K, "A_K")
    n = A_K.shape[0]
    N = _horizon(N)
    oracle = SupportOracle(W, n)
    zero = Polytope.from_vertices(np.zeros((1, n)))
    sets, exact, nv, nf = [zero], [True], [1], [zero.n_facets]
    V, VW = np.zeros((1, n)), np.asarray(W.vertices, dtype=float)
    first_outer = None
    for k in range(1, N + 1):
        # vertices of A_K E_{k-1} ⊕ W: pairwise sums, pruned by a convex hull
        Vk, normals = convex_hull(((V @ A_K.T)[:, None, :] + VW[None, :, :]).reshape(-1, n))
        if max_vertices is not None and Vk.shape[0] > max_vertices:
            first_outer = k
            break
        P = Polytope(normals, tube_support(A_K, oracle, normals, k, sound=True)[k])
        V = Vk
        sets.append(P), exact.append(True), nv.append(Vk.shape[0]), nf.append(P.n_facets)
    if first_outer is not None:
        T = _template(A_K, W, sets[-1], first_outer, n_random, seed)
        logger.info("tube_polytopes: E_%d would have more than %d vertices; using a %d-direction "
                    "template outer bound for k >= %d", first_outer, max_vertices, T.shape[0],
                    first_outer)
        h = tube_support(A_K, oracle, T, N, sound=True)
        for k in range(first_outer, N + 1):
            P = Polytope(T, h[k])
            sets.append(P), exact.append(False), nf.append(P.n_facets)
            nv.append(_count_vertices(P) if count_vertices else -1)
    return PolytopeTube(tuple(sets), tuple(exact), first_outer, tuple(nv), tuple(nf))


def _count_vertices(P: Polytope) -> int:
    try:
        return int(P.n_vertices)
    except SetError:  # a count for the report only; -1 = not enumerated
        logger.info("tube_polytopes: vertex enumeration of a template bound failed")
        return -1


def _template(A_K: np.ndarray, W: Any, last: Polytope, k0: int, n_random: int,
              seed: int) -> np.ndarray:
    n = A_K.shape[0]
    WA = np.asarray(W.A, float)
    rows = [np.asarray(last.A, float), WA, np.eye(n), -np.eye(n)]
    if np.linalg.cond(A_K) < 1e8:
        Ainv, M = np.linalg.inv(A_K), np.eye(n)
        for _ in range(1, k0):
            M = M @ Ainv           # normals of A^j W are the rows of W.A A^{-j}
            rows.append(WA @ M)
    if n_random:
        rows.append(np.random.default_rng(seed).standard_normal((n_random, n)))
    T = np.vstack(rows)
    T = T[np.linalg.norm(T, axis=1) > 0]
    T = T / np.linalg.norm(T, axis=1, keepdims=True)
    _, idx = np.unique(np.round(T, 9), axis=0, return_index=True)
    return T[np.sort(idx)]


def _horizon(N: Any) -> int:
    if isinstance(N, bool) or not isinstance(N, int | np.integer) or N < 0:
        raise SetError(f"horizon N must be a non-negative integer, got {N!r}")
    return int(N)


def interface_dict(state_pos: Any, state_neg: Any, input_support: Any) -> dict:
    """The ``tube`` entry of ``mrverify sets --format json`` (docs/cli.md) from support arrays.

    Parameters
    ----------
    state_pos, state_neg : array_like (N+1, n)
        ``h(E_k, +e_i)`` and ``h(E_k, -e_i)``.
    input_support : array_like (N+1, d)
        ``h(K E_k, +e_j)``.

    Examples
    --------
    >>> interface_dict([[0.0], [1.0]], [[0.0], [1.0]], [[0.0], [0.5]])["N"]
    1
    """
    pos, neg, inp = (np.atleast_2d(np.asarray(a, dtype=float))
                     for a in (state_pos, state_neg, input_support))
    if pos.shape != neg.shape or inp.shape[0] != pos.shape[0]:
        raise SetError(f"support arrays must share N+1 rows: got {pos.shape}, {neg.shape}, "
                         f"{inp.shape}")
    return {"N": pos.shape[0] - 1, "state_support_pos": pos.tolist(),
            "state_support_neg": neg.tolist(), "input_support": inp.tolist()}


def tube_interface(A_K: Any, W: Any, K: Any, N: int) -> dict:
    """Certified tube supports along ``±e_i`` and the rows of ``K``, as :func:`interface_dict`.

    Examples
    --------
    >>> from mrverify.sets import Polytope
    >>> W = Polytope.from_box(lower=[-1.0], upper=[1.0])
    >>> d = tube_interface([[0.5]], W, [[-0.5]], 2)
    >>> np.round(d["input_support"], 12).tolist()
    [[0.0], [0.5], [0.75]]
    """
    A_K = as_square(A_K, "A_K")
    n = A_K.shape[0]
    K = as_matrix(np.atleast_2d(np.asarray(K, dtype=float)), "K", cols=n)
    C = np.vstack([np.eye(n), -np.eye(n), K])
    h = tube_support(A_K, W, C, N, sound=True)
    return interface_dict(h[:, :n], h[:, n:2 * n], h[:, 2 * n:])


def outer_bound_ratios(A_K: Any, ellipsoid: Any, directions: Any, N: int, *,
                       facets: tuple = (None, 16, 32)) -> dict:
    """How much the tube of a polytopic outer bound of ``S_e`` exceeds the ellipsoidal tube.

    For each ``facets`` value, ``ratio[k, i] = h(E_k^{poly}, c_i) / h(E_k^{ell}, c_i)``
    (``k >= 1``; row 0 is 1), where ``E^{poly}`` uses
    ``ellipsoid.outer_polytope(facets=f)`` (certified upper supports) and
    ``E^{ell}`` the exact ellipsoid support ``Σ_j sqrt(c' A^j Q^{-1} A^j' c)``.

    Examples
    --------
    >>> from mrverify.sets import Ellipsoid
    >>> E = Ellipsoid.from_semi_axes(semi_axes=[1.0, 1.0])
    >>> r = outer_bound_ratios(0.5 * np.eye(2), E, [[1.0, 1.0]], 2, facets=(None,))
    >>> round(float(r[None][1, 0]), 4)
    1.4142
    """
    exact = tube_support(A_K, ellipsoid, directions, N)
    out = {}
    for f in facets:
        poly = tube_support(A_K, ellipsoid.outer_polytope(facets=f), directions, N, sound=True)
        ratio = np.ones_like(exact)
        ratio[1:] = poly[1:] / exact[1:]
        out[f] = ratio
    return out
