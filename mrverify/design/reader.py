"""Strict, key-path aware access to a parsed TOML table.

Every accessor raises :class:`~mrverify.design.errors.DesignError` naming the
file, the dotted key and what was expected; :meth:`Table.finish` rejects keys
that were never read, so a typo ("horizn") is an error rather than ignored.
"""

from __future__ import annotations

import difflib
import math
from typing import Any

import numpy as np

from mrverify.design.errors import DesignError

_MISSING = object()


def _kind(value: Any) -> str:
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return f"a list of length {len(value)}"
    return f"{type(value).__name__} {value!r}"


class Table:
    """A TOML table with its file name and key prefix."""

    def __init__(self, data: dict, file: str, prefix: str = "") -> None:
        self.data = data
        self.file = file
        self.prefix = prefix
        self._used: set[str] = set()

    def key(self, name: str) -> str:
        return f"{self.prefix}.{name}" if self.prefix else name

    def error(self, name: str, expected: str) -> DesignError:
        return DesignError(self.file, self.key(name), expected)

    def has(self, name: str) -> bool:
        return name in self.data

    def raw(self, name: str, default: Any = _MISSING) -> Any:
        self._used.add(name)
        if name not in self.data:
            if default is _MISSING:
                close = difflib.get_close_matches(name, [k for k in self.data if k not in self._used], n=1)
                hint = f" (found unknown key {close[0]!r}: a typo?)" if close else ""
                raise self.error(name, f"is required but missing{hint}")
            return default
        return self.data[name]

    def table(self, name: str, *, optional: bool = False) -> Table | None:
        value = self.raw(name, None if optional else _MISSING)
        if value is None:
            return None
        if not isinstance(value, dict):
            raise self.error(name, f"expected a table, got {_kind(value)}")
        return Table(value, self.file, self.key(name))

    def string(self, name: str, default: Any = _MISSING, choices: tuple[str, ...] | None = None) -> str:
        value = self.raw(name, default)
        if not isinstance(value, str):
            raise self.error(name, f"expected a string, got {_kind(value)}")
        if choices is not None and value not in choices:
            raise self.error(name, f"expected one of {', '.join(map(repr, choices))}, got {value!r}")
        return value

    def number(self, name: str, default: Any = _MISSING, *, positive: bool = False,
               nonnegative: bool = False) -> float:
        value = self.raw(name, default)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise self.error(name, f"expected a finite number, got {_kind(value)}")
        if positive and value <= 0:
            raise self.error(name, f"expected a positive number, got {value!r}")
        if nonnegative and value < 0:
            raise self.error(name, f"expected a nonnegative number, got {value!r}")
        return float(value)

    def integer(self, name: str, default: Any = _MISSING, *, minimum: int | None = None) -> int:
        value = self.raw(name, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(name, f"expected an integer, got {_kind(value)}")
        if minimum is not None and value < minimum:
            raise self.error(name, f"expected an integer >= {minimum}, got {value}")
        return value

    def names(self, name: str) -> tuple[str, ...]:
        value = self.raw(name)
        if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
            raise self.error(name, f"expected a non-empty list of names, got {_kind(value)}")
        for v in value:
            if not v.isidentifier():
                raise self.error(name, f"name {v!r} is not an identifier")
        if len(set(value)) != len(value):
            raise self.error(name, f"names must be distinct, got {value}")
        return tuple(value)

    def vector(self, name: str, length: int, default: Any = _MISSING, *,
               allow_inf: bool = False) -> np.ndarray:
        return as_vector(self.raw(name, default), length, self.error_for(name), allow_inf=allow_inf)

    def matrix(self, name: str, shape: tuple[int, int], default: Any = _MISSING) -> np.ndarray:
        return as_matrix(self.raw(name, default), shape, self.error_for(name))

    def error_for(self, name: str):
        return lambda expected: self.error(name, expected)

    def finish(self) -> None:
        """Reject keys that were not read."""
        unknown = sorted(set(self.data) - self._used)
        if unknown:
            allowed = ", ".join(sorted(self._used)) or "none"
            raise self.error(unknown[0], f"unknown key; allowed keys here: {allowed}")


def _is_number(v: Any, allow_inf: bool) -> bool:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return False
    return allow_inf or math.isfinite(v)


def as_vector(value: Any, length: int, error, *, allow_inf: bool = False) -> np.ndarray:
    """Validate a list of ``length`` numbers."""
    what = "numbers" if allow_inf else "finite numbers"
    if not isinstance(value, list) or len(value) != length:
        raise error(f"expected a list of {length} {what}, got {_kind(value)}")
    bad = [v for v in value if not _is_number(v, allow_inf) or (isinstance(v, float) and math.isnan(v))]
    if bad:
        raise error(f"expected a list of {length} {what}, got non-numeric or non-finite entry {bad[0]!r}")
    return np.array(value, dtype=float)


def as_matrix(value: Any, shape: tuple[int, int], error) -> np.ndarray:
    """Validate a list of lists with the given shape (rows may be 0)."""
    m, n = shape
    if not isinstance(value, list) or (m >= 0 and len(value) != m):
        rows = "any number of" if m < 0 else str(m)
        raise error(f"expected a {rows} x {n} matrix (list of rows), got {_kind(value)}")
    rows = []
    for i, row in enumerate(value):
        if not isinstance(row, list) or len(row) != n:
            raise error(f"expected row {i} to be a list of {n} numbers, got {_kind(row)}")
        if not all(_is_number(v, False) for v in row):
            raise error(f"row {i} has a non-numeric or non-finite entry: {row}")
        rows.append(row)
    return np.array(rows, dtype=float).reshape(len(rows), n)
