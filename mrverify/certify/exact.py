"""The design file's numbers as exact rationals, by dotted key, for the certificate generator.

:func:`design_number` and :func:`design_array` read ``design.exact`` (the file's
decimals parsed exactly by the loader, keyed by dotted key; a design built in
Python goes through the same loader, so it has them too). A key that is not
there raises :class:`ExactValueMissing` naming it: no float is ever turned
back into a decimal guess here. Whoever builds or changes a design (a sweep
that substitutes a rate, a test) records the exact value where the number
enters, in ``design.exact`` (:func:`mrverify.design.make_design` and the sweep
do: they build the design's tables and load them).

One rule for a key the file may leave out: its exact value is the design
format's default (``reset.T`` the identity, ``reset.p`` zero,
``low_level.alpha_e`` and ``alpha_x`` one, as the loader applies them), and
only while the loaded value is that default; a loaded value that differs
with no exact value raises, as the checker refuses it.

Exact arithmetic itself (conversions, the ``"p/q"`` text, outward rounding,
exact linear algebra) is :mod:`mrverify.exact`.
"""

from __future__ import annotations

from collections.abc import Mapping
from fractions import Fraction
from typing import Any

import numpy as np

__all__ = ["FORMAT_DEFAULTS", "ExactValueMissing", "design_array", "design_number"]


class ExactValueMissing(LookupError):
    """``design.exact`` has no exact value at a key the certificate needs."""

    def __init__(self, key: str, design: Any = None) -> None:
        name = getattr(design, "name", None)
        where = f" of design {name!r}" if name else ""
        super().__init__(f"{key}: the exact value{where} is not recorded in design.exact (the "
                         "loader records every number of the file; a design changed in code must "
                         "record the exact value of each number it changes)")
        self.key = key


def _exact_map(design: Any) -> Mapping:
    exact = getattr(design, "exact", None)
    return exact if isinstance(exact, Mapping) else {}


def _identity(shape: tuple) -> list:
    n = shape[0] if shape else 0
    return [[Fraction(int(i == j)) for j in range(n)] for i in range(n)]


#: The design format's value of a key the file does not write (the loader's defaults).
FORMAT_DEFAULTS = {
    "reset.T": _identity,
    "reset.p": lambda shape: [Fraction(0)] * (shape[0] if shape else 0),
    "low_level.alpha_e": lambda shape: Fraction(1),
    "low_level.alpha_x": lambda shape: Fraction(1),
}


def _format_default(design: Any, key: str, values: Any) -> Any:
    """The format's default at ``key`` when the file did not write it and the loaded value is it."""
    make = FORMAT_DEFAULTS.get(key)
    if make is not None and key not in _exact_map(design) and values is not None:
        arr = np.asarray(values, dtype=float)
        default = make(arr.shape)
        if arr.shape == np.shape(default) and np.array_equal(arr, np.asarray(default, dtype=float)):
            return default
    raise ExactValueMissing(key, design)


def design_number(design: Any, key: str, value: float | None = None) -> Fraction:
    """The number the design file wrote at ``key`` (``value`` is the loaded float).

    Raises
    ------
    ExactValueMissing
        ``design.exact`` has no rational at ``key`` (and it is not a format default
        that ``value`` equals).
    """
    got = _exact_map(design).get(key)
    if isinstance(got, Fraction | int) and not isinstance(got, bool):
        return Fraction(got)
    return _format_default(design, key, value)


def design_array(design: Any, key: str, values: Any) -> list:
    """Nested lists of the numbers the design file wrote at ``key`` (same shape as ``values``).

    ``design.exact`` may hold the whole array under ``key`` or its entries under
    ``key.i`` / ``key.i.j``.

    Raises
    ------
    ExactValueMissing
        An entry is in neither place (the error names the entry's dotted key).
    """
    arr = np.asarray(values, dtype=float)
    exact = _exact_map(design)
    if key in FORMAT_DEFAULTS and key not in exact:
        return _format_default(design, key, arr)
    whole = exact.get(key)

    def pick(idx: tuple) -> Fraction:
        node = whole
        for i in idx:
            if isinstance(node, list | tuple) and i < len(node):
                node = node[i]
            else:
                node = None
                break
        if isinstance(node, Fraction | int) and not isinstance(node, bool):
            return Fraction(node)
        return design_number(design, ".".join([key, *map(str, idx)]))

    if arr.ndim == 0:
        return pick(())
    if arr.ndim == 1:
        return [pick((i,)) for i in range(arr.shape[0])]
    return [[pick((i, j)) for j in range(arr.shape[1])] for i in range(arr.shape[0])]
