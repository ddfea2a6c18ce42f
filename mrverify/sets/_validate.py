"""Argument validation shared by the set classes.

Every error names the argument, the expected shape and what was received, as a
:class:`mrverify.errors.SetError` (re-exported as ``mrverify.sets.SetError``).

Examples
--------
>>> from mrverify.sets import Polytope, SetError
>>> try:
...     Polytope([1.0, 2.0, 3.0], [1.0])
... except SetError as err:
...     print(err)
Polytope A must be a 2-D array of shape (m, n); got shape (3,)
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mrverify.errors import SetError

__all__ = ["SetError", "as_matrix", "as_square", "as_vector", "as_directions", "readonly"]


def _to_float(x: Any, name: str, expected: str) -> np.ndarray:
    try:
        arr = np.array(x, dtype=float)
    except (TypeError, ValueError) as err:
        raise SetError(
            f"{name} must be a numeric array of shape {expected}; got {type(x).__name__} "
            f"that cannot be converted to float ({err})"
        ) from None
    return arr


def _check_finite(arr: np.ndarray, name: str, allow_inf: bool) -> None:
    if np.isnan(arr).any():
        raise SetError(f"{name} must not contain NaN; got {np.isnan(arr).sum()} NaN entries")
    if not allow_inf and not np.isfinite(arr).all():
        raise SetError(
            f"{name} must be finite; got {(~np.isfinite(arr)).sum()} infinite entries"
        )


def as_matrix(
    x: Any,
    name: str,
    *,
    expected: str | None = None,
    rows: int | None = None,
    cols: int | None = None,
    allow_inf: bool = False,
    vector_as_column: bool = False,
) -> np.ndarray:
    """Return ``x`` as a fresh 2-D float array, or raise :class:`SetError`.

    ``expected`` describes the shape in messages (default: from ``rows`` and
    ``cols``, e.g. ``(4, n)``); with ``vector_as_column`` a 1-D input is one column.

    Examples
    --------
    >>> as_matrix([1.0, 2.0], "B", rows=3, vector_as_column=True)
    Traceback (most recent call last):
    ...
    mrverify.errors.SetError: B must have shape (3, n) with 3 rows; got shape (2, 1)
    """
    if expected is None:
        expected = f"({'m' if rows is None else rows}, {'n' if cols is None else cols})"
    arr = _to_float(x, name, expected)
    if arr.ndim == 1 and vector_as_column:
        arr = arr.reshape(-1, 1)
    if arr.ndim != 2:
        raise SetError(f"{name} must be a 2-D array of shape {expected}; got shape {arr.shape}")
    if rows is not None and arr.shape[0] != rows:
        raise SetError(
            f"{name} must have shape {expected} with {rows} rows; got shape {arr.shape}"
        )
    if cols is not None and arr.shape[1] != cols:
        raise SetError(
            f"{name} must have shape {expected} with {cols} columns; got shape {arr.shape}"
        )
    _check_finite(arr, name, allow_inf)
    return arr


def as_square(x: Any, name: str) -> np.ndarray:
    """Return ``x`` as a fresh non-empty square float array, or raise :class:`SetError`."""
    arr = as_matrix(x, name, expected="(n, n)")
    if arr.shape[0] != arr.shape[1] or arr.shape[0] == 0:
        raise SetError(f"{name} must be a non-empty square array of shape (n, n); got shape "
                       f"{arr.shape}")
    return arr


def as_vector(
    x: Any,
    name: str,
    *,
    expected: str = "(n,)",
    size: int | None = None,
    allow_inf: bool = False,
) -> np.ndarray:
    """Return ``x`` as a fresh 1-D float array, or raise :class:`SetError`."""
    arr = _to_float(x, name, expected)
    if arr.ndim != 1:
        raise SetError(f"{name} must be a 1-D array of shape {expected}; got shape {arr.shape}")
    if size is not None and arr.shape[0] != size:
        raise SetError(f"{name} must have shape {expected}; got shape {arr.shape}")
    _check_finite(arr, name, allow_inf)
    return arr


def readonly(arr: np.ndarray) -> np.ndarray:
    """Return a C-contiguous float copy of ``arr`` that cannot be written to."""
    out = np.array(arr, dtype=float, order="C", copy=True)
    out.flags.writeable = False
    return out


def as_directions(c: Any, n: int) -> tuple[np.ndarray, bool]:
    """Directions ``c`` of shape ``(n,)`` or ``(m, n)`` as ``(C (m, n), was_1d)``."""
    arr = _to_float(c, "support direction c", f"({n},) or (m, {n})")
    if arr.ndim == 1 and arr.shape == (n,):
        C, single = arr[None, :], True
    elif arr.ndim == 2 and arr.shape[1] == n:
        C, single = arr, False
    else:
        raise SetError(f"support direction c must have shape ({n},) or (m, {n}); got shape {arr.shape}")
    _check_finite(C, "support direction c", False)
    return np.ascontiguousarray(C), single
