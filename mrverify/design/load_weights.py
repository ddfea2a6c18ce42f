"""Symmetric weight matrices of a design, checked exactly on the file's decimals."""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from mrverify.design.exact import inverse_pd, is_psd, is_symmetric
from mrverify.design.reader import Table, as_matrix, as_vector, exact_of
from mrverify.design.schema import frozen_array

__all__ = ["weight"]


def _smallest_eigenvalue(M: np.ndarray) -> float:
    """For the message only: the smallest eigenvalue, computed on the scaled matrix (no overflow)."""
    scale = float(np.abs(M).max()) or 1.0
    try:
        return float(np.linalg.eigvalsh(M / scale).min()) * scale
    except np.linalg.LinAlgError:
        return float("nan")


def weight(t: Table, name: str, n: int, *, definite: bool, default=None
           ) -> tuple[np.ndarray, tuple[tuple[Fraction, ...], ...]]:
    """A symmetric weight: a list of n diagonal entries or an n x n matrix.

    Symmetry and (semi)definiteness are decided exactly in rationals.
    Returns the read-only float matrix and its exact entries.
    """
    value = t.raw(name, default) if default is not None else t.raw(name)
    err = t.error_for(name)
    if isinstance(value, list) and value and all(isinstance(v, list) for v in value):
        M = as_matrix(value, (n, n), err)
        exact = tuple(tuple(exact_of(x) for x in row) for row in value)
    else:
        M = np.diag(as_vector(value, n, err))
        diag = [exact_of(x) for x in value]
        exact = tuple(tuple(diag[i] if i == j else Fraction(0) for j in range(n)) for i in range(n))
    if not is_symmetric(exact):
        raise err("expected a symmetric matrix")
    if definite and inverse_pd(exact) is None:
        raise err(f"expected a positive definite matrix; smallest eigenvalue {_smallest_eigenvalue(M):.3g}")
    if not definite and not is_psd(exact):
        raise err(f"expected a positive semidefinite matrix; smallest eigenvalue "
                  f"{_smallest_eigenvalue(M):.3g}")
    return frozen_array(M), exact
