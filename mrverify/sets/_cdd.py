"""Every call into pycddlib (module ``cdd``, floating point) lives here.

The functions below are *raw*: they translate between numpy arrays in the
conventions of :mod:`mrverify.sets` (``A x <= b``; points ``V``; rays ``R``)
and cdd matrices, and nothing else.  cdd in floating point can lose
vertices and facets, so callers must never use these results without the
checks in :mod:`mrverify.sets._hull`.

Conventions of cdd: an H-row ``[b, -a]`` means ``0 <= b - a x``; a V-row
``[1, v]`` is a point and ``[0, r]`` a ray; rows listed in ``lin_set`` are
equalities (H) or lines (V).
"""

from __future__ import annotations

import logging

import cdd
import numpy as np

from ._validate import SetError

logger = logging.getLogger(__name__)

__all__ = ["h_to_v", "v_to_h", "redundant_h_rows", "redundant_points"]


def _h_matrix(A: np.ndarray, b: np.ndarray) -> cdd.Matrix:
    n = A.shape[1]
    rows = np.hstack([b[:, None], -A])
    if rows.shape[0] == 0:  # cdd needs at least one row: the trivial 0 <= 1
        rows = np.hstack([np.ones((1, 1)), np.zeros((1, n))])
    return cdd.matrix_from_array(rows, rep_type=cdd.RepType.INEQUALITY)


def _v_matrix(V: np.ndarray, R: np.ndarray) -> cdd.Matrix:
    rows = np.vstack(
        [np.hstack([np.ones((V.shape[0], 1)), V]), np.hstack([np.zeros((R.shape[0], 1)), R])]
    )
    return cdd.matrix_from_array(rows, rep_type=cdd.RepType.GENERATOR)


def _polyhedron(mat: cdd.Matrix, what: str) -> cdd.Polyhedron:
    try:
        return cdd.polyhedron_from_matrix(mat)
    except (RuntimeError, ValueError) as err:  # pragma: no cover - cdd internal failure
        raise SetError(f"cdd failed while {what}: {err}") from err


def h_to_v(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Raw H->V: return points ``V`` (k, n) and rays ``R`` (r, n); lines become +-rays.

    An empty ``V`` with empty ``R`` means cdd found the set empty.  When cdd
    returns rays but no point (a cone), the origin is added as the apex; the
    caller verifies every point against ``A x <= b``.
    """
    n = A.shape[1]
    gen = cdd.copy_generators(_polyhedron(_h_matrix(A, b), "converting H- to V-representation"))
    arr = np.array(gen.array, dtype=float).reshape(-1, n + 1)
    lin = np.zeros(arr.shape[0], dtype=bool)
    lin[list(gen.lin_set)] = True
    is_point = arr[:, 0] != 0.0
    V = arr[is_point, 1:] / arr[is_point, :1]
    R = arr[~is_point & ~lin, 1:]
    lines = arr[~is_point & lin, 1:]
    R = np.vstack([R, lines, -lines])
    if V.shape[0] == 0 and R.shape[0] > 0:
        V = np.zeros((1, n))
    return V, R


def v_to_h(V: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Raw V->H: return ``(A, b)`` with equalities split into two inequalities.

    The trivial row ``0 x <= 1`` that cdd emits is dropped.  Requires at
    least one point.
    """
    n = V.shape[1]
    ineq = cdd.copy_inequalities(
        _polyhedron(_v_matrix(V, R), "converting V- to H-representation")
    )
    arr = np.array(ineq.array, dtype=float).reshape(-1, n + 1)
    lin = np.zeros(arr.shape[0], dtype=bool)
    lin[list(ineq.lin_set)] = True
    b = arr[:, 0]
    A = -arr[:, 1:]
    A = np.vstack([A, -A[lin]])
    b = np.concatenate([b, -b[lin]])
    nontrivial = np.any(A != 0.0, axis=1)
    return A[nontrivial], b[nontrivial]


def redundant_h_rows(A: np.ndarray, b: np.ndarray) -> set[int]:
    """Indices of rows cdd *believes* redundant (to be confirmed by the caller)."""
    if A.shape[0] == 0:
        return set()
    try:
        return set(cdd.redundant_rows(_h_matrix(A, b)))
    except (RuntimeError, ValueError) as err:
        raise SetError(f"cdd failed while testing rows for redundancy: {err}") from err


def redundant_points(V: np.ndarray) -> set[int]:
    """Indices of points cdd *believes* are not extreme (to be confirmed by the caller)."""
    if V.shape[0] <= 1:
        return set()
    try:
        return set(cdd.redundant_rows(_v_matrix(V, np.zeros((0, V.shape[1])))))
    except (RuntimeError, ValueError) as err:
        raise SetError(f"cdd failed while testing points for redundancy: {err}") from err
