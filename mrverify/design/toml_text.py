"""Canonical TOML text of a design's tables (the writer behind ``Design.to_toml``).

The loader is the one copy of the validation: a design built in Python becomes
these tables, this text, and then goes through
:func:`mrverify.design.load.load_design_bytes` like a file. Numbers keep their
exact value: a number read from a file (:class:`~mrverify.design.reader.ExactFloat`)
or a :class:`~fractions.Fraction` is written as its exact decimal; a Python float
as its shortest round-trip decimal (``repr``), which is what was typed.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping
from fractions import Fraction
from typing import Any

from mrverify.design.reader import ExactFloat

__all__ = ["NotRepresentable", "dumps", "exact_decimal"]

_BARE = re.compile(r"^[A-Za-z0-9_-]+$")


class NotRepresentable(ValueError):
    """A value that a design file cannot hold (the message says which and why)."""


def exact_decimal(q: Fraction) -> str:
    """The exact decimal text of ``q`` (a TOML float); its denominator must be 2^a 5^b.

    >>> exact_decimal(Fraction(23, 2)), exact_decimal(Fraction(-1, 1000)), exact_decimal(Fraction(3))
    ('11.5', '-0.001', '3.0')
    """
    den, a, b = q.denominator, 0, 0
    while den % 2 == 0:
        den, a = den // 2, a + 1
    while den % 5 == 0:
        den, b = den // 5, b + 1
    if den != 1:
        raise NotRepresentable(f"{q} has no finite decimal expansion")
    k = max(a, b)
    digits = abs(q.numerator) * 10**k // q.denominator
    sign = "-" if q < 0 else ""
    if k > 20:
        d = str(digits)
        return f"{sign}{d[0]}.{d[1:].rstrip('0') or '0'}e{len(d) - 1 - k}"
    text = str(digits).rjust(k + 1, "0")
    whole, frac = text[: len(text) - k], text[len(text) - k:]
    return f"{sign}{whole}.{frac.rstrip('0') or '0'}"


def _number(v: Any) -> str:
    if isinstance(v, ExactFloat) and v.exact is not None:
        return exact_decimal(v.exact)
    if isinstance(v, Fraction):
        return exact_decimal(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        text = repr(v)
        return text if any(c in text for c in ".en") else text + ".0"
    return str(int(v))


def _value(v: Any, key: str) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (int, float, Fraction)):
        try:
            return _number(v)
        except NotRepresentable as exc:
            raise NotRepresentable(f"key {key!r}: {exc}") from None
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x, key) for x in v) + "]"
    if isinstance(v, Mapping):
        return "{ " + ", ".join(f"{_key(k)} = {_value(x, key)}" for k, x in v.items()) + " }"
    raise NotRepresentable(f"key {key!r}: a {type(v).__name__} has no TOML form")


def _key(k: str) -> str:
    return k if _BARE.match(k) else json.dumps(k)


def dumps(tables: Mapping[str, Any]) -> str:
    """TOML text of ``tables``: top-level values first, then one ``[table]`` per mapping.

    Nested mappings become ``[a.b]`` sections; mappings inside lists, inline tables.
    ``load(dumps(t))`` gives ``t`` back (numbers exactly).

    >>> print(dumps({"name": "x", "timing": {"planner_period": Fraction(1, 2)}}), end="")
    name = "x"
    <BLANKLINE>
    [timing]
    planner_period = 0.5
    """
    out: list[str] = []

    def emit(table: Mapping[str, Any], prefix: str) -> None:
        subs = []
        for k, v in table.items():
            if isinstance(v, Mapping):
                subs.append((k, v))
            else:
                out.append(f"{_key(k)} = {_value(v, prefix + k)}")
        for k, v in subs:
            name = f"{prefix}{_key(k)}"
            out.append("")
            out.append(f"[{name}]")
            emit(v, name + ".")

    emit(tables, "")
    return "\n".join(out).lstrip("\n") + "\n"
