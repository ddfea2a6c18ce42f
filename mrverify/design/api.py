"""Build a design in Python: the same tables, rules and messages as a design file.

A design built here becomes the tables of a design file (Python objects turned into
TOML values), their canonical text (:func:`mrverify.design.toml_text.dumps`), and is
then loaded by :func:`mrverify.design.load.load_design_bytes`: there is one copy of the
validation, so the same bad input gives the same message, and ``design.to_toml()``
writes a file that loads back to an equal design (:func:`designs_equal`).

Exact values are recorded where a number enters, by one rule: each number given here
becomes the decimal text of the design file (an int or a finite-decimal Fraction or
Decimal as its own digits, a float as its ``repr``, the shortest decimal that reads back
to it), and the loader records that decimal exactly in ``Design.exact`` (and the
linearisation point in ``Design.linearize_at``), as it does for a file. So the
generator's exact accessors (:mod:`mrverify.certify.exact`) never need to guess a
decimal from a float.

Accepted values, besides what a file may hold:

- expressions as strings or sympy expressions (``sympy.Matrix`` for f and g);
- matrices and vectors as numpy arrays; numbers as ints, floats (their ``repr``, the
  decimal typed), :class:`decimal.Decimal` or :class:`fractions.Fraction` with a finite
  decimal expansion (``tomllib.loads(text, parse_float=Decimal)`` keeps a file's digits);
- the planning model as ``(A, B)``, a continuous-time python-control ``StateSpace``
  (anything with ``A``, ``B`` and ``dt`` of 0), or a table (``{"linearize_at": ...}``);
- sets as a :class:`~mrverify.sets.Polytope` or :class:`~mrverify.design.schema.HalfSpaces`
  (anything with ``A`` and ``b``), ``"unbounded"`` or a table; S_e as an
  :class:`~mrverify.sets.Ellipsoid` centred at the origin (anything with ``Q`` and
  ``center``).

>>> d = make_design(name="scalar", states=["x"], inputs=["w"], f=["-x"], g=[["1"]],
...     planning_model=([[-1.0]], [[1.0]]),
...     timing={"planner_period": 0.5, "low_level_period": 0.001},
...     sets={"X_c": "unbounded", "X_d": {"lower": [-1.0], "upper": [1.0]}, "U": "unbounded",
...           "V": {"lower": [-1.0], "upper": [1.0]}, "S_e": {"ellipsoid": {"semi_axes": [0.1]}},
...           "S_e_outer": {"kind": "box"}},
...     planner={"horizon": 5, "Q": [1.0], "R": [1.0], "Q_F": [1.0], "goal": [0.0],
...              "K": {"gain": [[0.0]], "convention": "plus"}},
...     low_level={"c1": 0.01, "c2": 10.0, "Q_v": [1.0]},
...     simulation={"initial_state": [0.5], "duration": 1.0},
...     verification={"domain": {"lower": [-2.0], "upper": [2.0]}})
>>> d.exact["timing.planner_period"], designs_equal(d, design_from_toml(d.to_toml()))
(Fraction(1, 2), True)
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from decimal import Decimal
from fractions import Fraction
from typing import Any

import numpy as np
import sympy

from mrverify.design.errors import DesignError
from mrverify.design.load import load_design_bytes
from mrverify.design.schema import Design
from mrverify.design.toml_text import NotRepresentable, dumps

__all__ = ["design_from_tables", "design_from_toml", "designs_equal", "make_design", "to_tables"]

LABEL = "<python design>"


def _plain(v: Any, key: str) -> Any:
    """A Python object as a TOML-able value (str, number, list, dict)."""
    if isinstance(v, (str, bool, int, float, Fraction)):
        return v
    if isinstance(v, Decimal):
        return Fraction(v) if v.is_finite() else float(v)
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, sympy.MatrixBase):
        return [[_plain(x, key) for x in row] for row in v.tolist()]
    if isinstance(v, sympy.Basic):
        return str(v)
    if isinstance(v, np.ndarray):
        return _plain(v.tolist(), key)
    if isinstance(v, Mapping):
        return {str(k): _plain(x, f"{key}.{k}" if key else str(k)) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x, key) for x in v]
    if hasattr(v, "Q") and hasattr(v, "center"):
        center = np.asarray(v.center, dtype=float)
        if np.any(center != 0):
            raise DesignError(LABEL, key, f"expected an ellipsoid centred at the origin; its centre is "
                                          f"{center.tolist()}")
        return {"ellipsoid": {"Q": _plain(np.asarray(v.Q, dtype=float), key)}}
    if hasattr(v, "A") and hasattr(v, "b"):
        A = np.asarray(v.A, dtype=float)
        return "unbounded" if A.shape[0] == 0 else {"A": _plain(A, key), "b": _plain(np.asarray(v.b), key)}
    raise DesignError(LABEL, key, f"expected a number, string, expression, matrix or set; got a "
                                  f"{type(v).__name__}")


def _planning_model(pm: Any) -> Any:
    if isinstance(pm, Mapping):
        return pm
    if isinstance(pm, tuple) and len(pm) == 2:
        return {"A": pm[0], "B": pm[1]}
    if hasattr(pm, "A") and hasattr(pm, "B"):
        dt = getattr(pm, "dt", 0)
        if dt not in (0, None):
            raise DesignError(LABEL, "planning_model", f"expected a continuous-time model (dt = 0); got "
                                                       f"dt = {dt}: mrverify discretises A and B itself")
        return {"A": np.asarray(pm.A, dtype=float), "B": np.asarray(pm.B, dtype=float)}
    raise DesignError(LABEL, "planning_model", "expected (A, B), a continuous-time StateSpace or a "
                                               f"table; got a {type(pm).__name__}")


def to_tables(*, name: str, states: Sequence[str], inputs: Sequence[str], f: Any, g: Any,
              planning_model: Any, timing: Mapping, sets: Mapping, planner: Mapping,
              low_level: Mapping, simulation: Mapping, verification: Mapping,
              description: str | None = None, reset: Mapping | None = None,
              uncertainty: Mapping | None = None) -> dict:
    """The design-file tables (plain TOML values) of a design described in Python."""
    if isinstance(f, sympy.MatrixBase):
        f = list(f)
    tables: dict[str, Any] = {"name": name}
    if description is not None:
        tables["description"] = description
    tables["system"] = {"states": list(states), "inputs": list(inputs), "f": f, "g": g}
    tables["planning_model"] = _planning_model(planning_model)
    tables["timing"] = timing
    if reset is not None:
        tables["reset"] = reset
    tables.update(sets=sets, planner=planner, low_level=low_level, simulation=simulation,
                  verification=verification)
    if uncertainty is not None:
        tables["uncertainty"] = uncertainty
    return _plain(tables, "")


def design_from_tables(tables: Mapping, *, label: str = LABEL) -> Design:
    """Validate design tables (as a file holds them, Python values allowed) by the loader.

    Raises
    ------
    DesignError
        As :func:`~mrverify.design.load_design` does for the same content; ``label``
        stands for the file name in messages.
    """
    plain = _plain(tables, "")
    try:
        text = dumps(plain)
    except NotRepresentable as exc:
        key, _, why = str(exc).partition(": ")
        raise DesignError(label, key.removeprefix("key ").strip("'") or "<design>", why or str(exc)) from None
    return load_design_bytes(text.encode("utf-8"), label)


def make_design(*, label: str = LABEL, **parts: Any) -> Design:
    """A validated design from keyword arguments (see :func:`to_tables` for their names)."""
    return design_from_tables(to_tables(**parts), label=label)


def design_from_toml(text: str, *, label: str = "<toml text>") -> Design:
    """Load design-file text (for example ``design.to_toml()``)."""
    return load_design_bytes(text.encode("utf-8"), label)


def _equal(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return (isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and a.shape == b.shape
                and bool(np.array_equal(a, b)))
    if dataclasses.is_dataclass(a) and type(a) is type(b):
        return all(_equal(getattr(a, fl.name), getattr(b, fl.name)) for fl in dataclasses.fields(a)
                   if fl.compare)
    if isinstance(a, (tuple, list)) and isinstance(b, (tuple, list)):
        return len(a) == len(b) and all(_equal(x, y) for x, y in zip(a, b, strict=True))
    return bool(a == b)


def designs_equal(a: Design, b: Design) -> bool:
    """Every field of the two designs equal (arrays exactly), the exact numbers too.

    Where they came from (``path``, ``sha256``) is not compared.
    """
    skip = {"path", "sha256"}
    return all(_equal(getattr(a, fl.name), getattr(b, fl.name)) for fl in dataclasses.fields(Design)
               if fl.compare and fl.name not in skip) and \
        dict(a.exact) == dict(b.exact) and _equal(a.h_x_affine, b.h_x_affine)
