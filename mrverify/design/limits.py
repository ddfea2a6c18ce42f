"""Resource limits of a design file, checked on loading (docs/design-files.md).

Every limit keeps the work a design asks for bounded: nothing a design file
says allocates beyond the machine or runs without end. A value beyond a
limit is a :class:`~mrverify.errors.DesignError` naming the key and the limit.
"""

from __future__ import annotations

import json
from fractions import Fraction

from mrverify.io import json_structure

__all__ = ["LIMITS", "JSON_DEPTH", "JsonRefused", "strict_json"]

#: The limits (expression limits are in :data:`mrverify.design.expr.LIMITS`).
LIMITS = {
    "file_bytes": 1_000_000,          # size of the design file
    # number of states: `mrverify sets` on a coupled stable chain (benchmarks/bench_states.py):
    # n = 8: 0.6 s CPU, n = 12: 4 s (122 facets of X_F), n = 16: over 200 s (not finished)
    "states": 12,
    "inputs": 4,                      # number of inputs
    "magnitude": Fraction(10**12),    # |x| of every finite number in the file
    "horizon": 500,                   # planner.horizon
    "facets": 1024,                   # sets.S_e_outer.facets
    "rows": 1000,                     # rows of a set given as {A, b}
    "planner_period": (Fraction(1, 10**4), Fraction(10**4)),    # seconds
    "low_level_period": (Fraction(1, 10**6), Fraction(10)),     # seconds
    "steps_per_period": 100_000,      # planner_period / low_level_period
    "simulation_steps": 10_000_000,   # simulation.duration / low_level_period
    "semi_axes": (Fraction(1, 10**9), Fraction(10**9)),
    "sampled_data_margin": 10**6,     # low_level.sampled_data_margin (a CBF row offset)
    "growth": Fraction(10**8),        # exp(max Re eig(A) * planner_period), see load.py
}


#: Deepest nesting of arrays and objects accepted in a JSON file read from someone else
#: (sets files, counterexamples): what mrverify writes is at most 4 deep.
JSON_DEPTH = 32


class JsonRefused(ValueError):
    """A JSON text that is not read: not UTF-8, nested too deeply, not JSON, a duplicate key,
    a non-finite literal. The message says which; callers name the file and the key."""


def _no_duplicates(pairs: list) -> dict:
    out: dict = {}
    for key, value in pairs:
        if key in out:
            raise JsonRefused(f"the key {key[:60]!r} appears twice in one object")
        out[key] = value
    return out


def _no_constant(name: str):
    raise JsonRefused(f"{name} is not a JSON number (non-finite numbers are written as strings)")


def strict_json(raw: bytes, *, max_depth: int = JSON_DEPTH):
    """Parse ``raw`` as strict JSON: UTF-8, nested at most ``max_depth`` deep (checked
    before parsing), no duplicate keys in an object, no ``NaN``/``Infinity`` literals.

    Raises
    ------
    JsonRefused
        With what was wrong.
    """
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise JsonRefused(f"expected UTF-8 text ({exc.reason} at byte {exc.start})") from None
    depth, _ = json_structure(raw)
    if depth > max_depth:
        raise JsonRefused(f"is nested {depth} deep; the limit is {max_depth}")
    try:
        return json.loads(text, object_pairs_hook=_no_duplicates, parse_constant=_no_constant)
    except json.JSONDecodeError as exc:
        raise JsonRefused(f"is not JSON: {str(exc)[:160]}") from None
    except RecursionError:      # cannot happen below max_depth; kept as bad input anyway
        raise JsonRefused(f"is nested too deeply (the limit is {max_depth})") from None

