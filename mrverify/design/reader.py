"""Strict, key-path aware access to a parsed TOML table.

Every accessor raises :class:`~mrverify.design.errors.DesignError` naming the
file, the dotted key and what was expected; :meth:`Table.finish` rejects keys
that were never read, so a typo ("horizn") is an error rather than ignored.
"""

from __future__ import annotations

import difflib
import math
import tomllib
from collections.abc import Mapping
from fractions import Fraction
from types import MappingProxyType
from typing import Any

import numpy as np

from mrverify.design.errors import DesignError
from mrverify.design.limits import LIMITS
from mrverify.errors import excerpt

_MISSING = object()
_BIG = float(LIMITS["magnitude"])


class ExactFloat(float):
    """A TOML float that remembers its exact decimal value (``.exact``, a Fraction; None if not finite)."""

    __slots__ = ("exact",)

    def __new__(cls, text: str) -> ExactFloat:
        self = super().__new__(cls, text)
        self.exact = Fraction(text.replace("_", "")) if math.isfinite(self) else None
        return self


def parse_toml(text: str) -> dict:
    """``tomllib.loads`` with floats as :class:`ExactFloat` (their decimal text kept exactly)."""
    return tomllib.loads(text, parse_float=ExactFloat)


def exact_of(value: Any) -> Any:
    """The exact value of a number read from the file: a Fraction (±inf and NaN stay floats)."""
    if isinstance(value, ExactFloat):
        return value.exact if value.exact is not None else float(value)
    if isinstance(value, bool):
        raise TypeError("a boolean is not a number")
    if isinstance(value, int):
        return Fraction(value)
    if isinstance(value, float):
        return Fraction(value) if math.isfinite(value) else value
    raise TypeError(f"not a number: {type(value).__name__}")


def _exact_leaf(value: Any) -> Any:
    if isinstance(value, list):
        items = [_exact_leaf(v) for v in value]
        return None if any(i is None for i in items) else tuple(items)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    return exact_of(value)


def exact_values(data: dict) -> Mapping[str, Any]:
    """Read-only mapping dotted key -> exact number (Fraction) or nested tuple of them.

    Only values that are numbers or (nested) lists of numbers are included.
    Infinite bounds stay ``float('inf')`` / ``float('-inf')``.
    """
    out: dict[str, Any] = {}

    def walk(table: dict, prefix: str) -> None:
        for k, v in table.items():
            key = f"{prefix}.{k}" if prefix else k
            if isinstance(v, dict):
                walk(v, key)
                continue
            leaf = _exact_leaf(v)
            if leaf is not None and not (isinstance(v, list) and not v):
                out[key] = leaf

    walk(data, "")
    return MappingProxyType(out)


def _kind(value: Any) -> str:
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return f"a list of length {len(value)}"
    kind = "float" if isinstance(value, float) else type(value).__name__
    return f"{kind} {excerpt(value)}"


class Table:
    """A TOML table with its file name and key prefix."""

    def __init__(self, data: dict, file: str, prefix: str = "") -> None:
        self.data = data
        self.file = file
        self.prefix = prefix
        self._used: set[str] = set()

    def key(self, name: str) -> str:
        name = name if len(name) <= 60 else f"{name[:50]}... ({len(name)} characters)"
        return f"{self.prefix}.{name}" if self.prefix else name

    def error(self, name: str, expected: str) -> DesignError:
        return DesignError(self.file, self.key(name), expected)

    def has(self, name: str) -> bool:
        return name in self.data

    def raw(self, name: str, default: Any = _MISSING) -> Any:
        self._used.add(name)
        if name not in self.data:
            if default is _MISSING:
                candidates = [k for k in self.data if k not in self._used and len(k) <= 60]
                close = difflib.get_close_matches(name, candidates, n=1)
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
            raise self.error(name, f"expected one of {', '.join(map(repr, choices))}, got {excerpt(value)}")
        return value

    def number(self, name: str, default: Any = _MISSING, *, positive: bool = False,
               nonnegative: bool = False) -> float:
        value = self.raw(name, default)
        if not _is_number(value, False):
            raise self.error(name, f"expected a finite number with |x| <= {_BIG:.0e}, got {_kind(value)}")
        if positive and value <= 0:
            raise self.error(name, f"expected a positive number, got {excerpt(value)}")
        if nonnegative and value < 0:
            raise self.error(name, f"expected a nonnegative number, got {excerpt(value)}")
        return float(value)

    def integer(self, name: str, default: Any = _MISSING, *, minimum: int | None = None,
                maximum: int | None = None) -> int:
        value = self.raw(name, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(name, f"expected an integer, got {_kind(value)}")
        if minimum is not None and value < minimum:
            raise self.error(name, f"expected an integer >= {minimum}, got {excerpt(value)}")
        if maximum is not None and value > maximum:
            raise self.error(name, f"expected an integer <= {maximum} (the limit), got {excerpt(value)}")
        return value

    def names(self, name: str, maximum: int) -> tuple[str, ...]:
        from mrverify.design.expr import RESERVED_NAMES, check_name

        value = self.raw(name)
        if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
            raise self.error(name, f"expected a non-empty list of names, got {_kind(value)}")
        if len(value) > maximum:
            raise self.error(name, f"expected at most {maximum} names (the limit), got {len(value)}")
        for v in value:
            why = check_name(v)
            if why is not None:
                raise self.error(name, f"{why}; reserved names: {', '.join(sorted(RESERVED_NAMES))} "
                                       "and names starting with '_'")
        if len(set(value)) != len(value):
            raise self.error(name, f"names must be distinct, got {excerpt(value)}")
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
            allowed = ", ".join(sorted(k for k in self._used if len(k) <= 60)) or "none"
            raise self.error(unknown[0], f"unknown key; allowed keys here: {allowed}")


def _is_number(v: Any, allow_inf: bool) -> bool:
    """A number (not NaN) with |v| <= the magnitude limit, or ±inf when ``allow_inf``."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return False
    if isinstance(v, float) and math.isnan(v):
        return False
    if isinstance(v, float) and math.isinf(v):
        return allow_inf
    return abs(v) <= LIMITS["magnitude"]


def as_vector(value: Any, length: int, error, *, allow_inf: bool = False) -> np.ndarray:
    """Validate a list of ``length`` numbers."""
    what = f"numbers with |x| <= {_BIG:.0e} or ±inf" if allow_inf else f"finite numbers with |x| <= {_BIG:.0e}"
    if not isinstance(value, list) or len(value) != length:
        raise error(f"expected a list of {length} {what}, got {_kind(value)}")
    bad = [v for v in value if not _is_number(v, allow_inf)]
    if bad:
        raise error(f"expected a list of {length} {what}, got non-numeric or non-finite entry "
                    f"{excerpt(bad[0])}")
    return np.array(value, dtype=float)


def as_matrix(value: Any, shape: tuple[int, int], error) -> np.ndarray:
    """Validate a list of lists with the given shape (rows may be 0)."""
    m, n = shape
    if not isinstance(value, list) or (m >= 0 and len(value) != m) or len(value) > LIMITS["rows"]:
        rows = f"up to {LIMITS['rows']}" if m < 0 else str(m)
        raise error(f"expected a {rows} x {n} matrix (list of rows), got {_kind(value)}")
    rows = []
    for i, row in enumerate(value):
        if not isinstance(row, list) or len(row) != n:
            raise error(f"expected row {i} to be a list of {n} numbers, got {_kind(row)}")
        if not all(_is_number(v, False) for v in row):
            raise error(f"row {i} has a non-numeric or non-finite entry (finite numbers with "
                        f"|x| <= {_BIG:.0e}): {excerpt(row)}")
        rows.append(row)
    return np.array(rows, dtype=float).reshape(len(rows), n)
