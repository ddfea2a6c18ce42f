"""Hypothesis strategies that mutate the example designs as a hostile or careless user would.

A mutation picks a path into the parsed TOML tree and deletes the key, swaps
its value's type, puts an extreme number there, changes a list's shape or
writes a hostile string; several may be stacked. The tree is written back as
TOML by :func:`to_toml` (inline tables, so any value can go anywhere). A few
examples instead damage the raw bytes.
"""

from __future__ import annotations

import copy
import json
import math
import tomllib
from pathlib import Path

from hypothesis import strategies as st

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "examples").rglob("*.toml"))
TREES = [tomllib.loads(p.read_text()) for p in EXAMPLES]

EXTREME_NUMBERS = [0, -0.0, 1, -1, 2, 0.5, 1e-3, 1e308, -1e308, 5e-324, -5e-324, 2.2250738585072014e-308,
                   float("inf"), float("-inf"), float("nan"), 10**30, -(10**30), 2**63 - 1, -(2**63),
                   1e12, 1e13, 1e-12, 100, 10**6, 10**9, 3, 7, 1e-320, 0.1, 0.30000000000000004]

HOSTILE_STRINGS = [
    "0*Symbol.__new__.__globals__['__builtins__']['__import__']('os').system('touch pwned') + v_x",
    "0*sin.eval.__globals__['__builtins__']['__import__']('os').system('touch pwned') + v_x",
    "[c for c in ().__class__.__base__.__subclasses__()]", "(lambda p_x: p_x)(3)", "[v_x, 2][1]",
    "2**10**10", "10**10**10", "sqrt(-1)", "log(-1)", "sin(theta)/theta", "sqrt(theta)", "sign(theta)",
    "exp(1/theta)", "tan(theta + pi/2)", "exp(theta)", "E", "I", "pi", "oo", "nan", "zoo", "None",
    "lambda", "__class__", "sin", "Integer", "", " ", "\x00", "\u202e", "θ", "v_x" * 5000,
    "(" * 500 + ")" * 500, "-" * 3000 + "v_x", "1e400", "1" * 100, "unbounded", "box", "given",
    "polytope", "paper", "published", "plus", "minus", "p_x", "theta", "omega", "w", "0", "1/0",
    "0**-1", "x" * 70, "e_theta", "exp(exp(exp(exp(1000))))", "atan2(0, 0)", "Max(theta, omega)",
    "v_x; import os", "__import__('os')", "v_x.real", "theta**0.5", "theta**(1/3)", "cos(theta)**64**1",
]

_scalars = st.one_of(
    st.sampled_from(EXTREME_NUMBERS),
    st.sampled_from(HOSTILE_STRINGS),
    st.booleans(),
    st.integers(min_value=-(2**64), max_value=2**64),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=30),
)
_values = st.recursive(_scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=6), st.dictionaries(st.sampled_from(["A", "b", "lower", "upper", "x", "u",
                                                                  "semi_axes", "Q", "kind", "set", "h"]),
                                                 inner, max_size=3)), max_leaves=12)


def _paths(tree, prefix=()):
    """Every path (tuple of keys / indices) into the tree."""
    out = []
    items = tree.items() if isinstance(tree, dict) else enumerate(tree) if isinstance(tree, list) else []
    for k, v in items:
        out.append(prefix + (k,))
        out.extend(_paths(v, prefix + (k,)))
    return out


def _get(tree, path):
    for k in path:
        tree = tree[k]
    return tree


@st.composite
def mutation(draw, tree):
    """Apply one mutation to ``tree`` in place."""
    paths = _paths(tree)
    if not paths:
        return
    path = draw(st.sampled_from(paths))
    parent, key = _get(tree, path[:-1]), path[-1]
    old = parent[key]
    kind = draw(st.sampled_from(["delete", "replace", "extreme", "hostile", "shape", "scale", "add"]))
    if kind == "delete":
        del parent[key]
    elif kind == "replace":
        parent[key] = draw(_values)
    elif kind == "extreme":
        parent[key] = draw(st.sampled_from(EXTREME_NUMBERS))
    elif kind == "hostile":
        parent[key] = draw(st.sampled_from(HOSTILE_STRINGS))
    elif kind == "shape":
        if isinstance(old, list) and old and draw(st.booleans()):
            parent[key] = old[:-1] if draw(st.booleans()) else old + [copy.deepcopy(old[-1])]
        elif isinstance(old, list):
            parent[key] = [old] if draw(st.booleans()) else (old[0] if old else [])
        else:
            parent[key] = [old]
    elif kind == "scale" and isinstance(old, (int, float)) and not isinstance(old, bool):
        factor = draw(st.sampled_from([-1, 0, 1e-300, 1e-9, 1e3, 1e9, 1e300, 10**20]))
        try:
            parent[key] = old * factor
        except OverflowError:
            parent[key] = float("inf")
    elif isinstance(parent, dict):
        parent[draw(st.sampled_from(["extra", "horizn", "A", "b", "facets", "gain", "lqr", "h", "h_x",
                                     "linearize_at", "T", "p", "u", "bounds"]))] = draw(_values)


def _key(k) -> str:
    return json.dumps(str(k))


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def to_toml(tree: dict) -> str:
    """The tree as TOML: one ``key = value`` line per top-level key, inline tables below."""
    return "\n".join(f"{_key(k)} = {_value(v)}" for k, v in tree.items()) + "\n"


@st.composite
def mutated_design(draw) -> bytes:
    """Bytes of a mutated example design."""
    tree = copy.deepcopy(draw(st.sampled_from(TREES)))
    for _ in range(draw(st.integers(min_value=1, max_value=4))):
        draw(mutation(tree))
    text = to_toml(tree)
    if draw(st.integers(min_value=0, max_value=19)) == 0:  # raw damage, 1 in 20
        raw = text.encode()
        at = draw(st.integers(min_value=0, max_value=len(raw)))
        return raw[:at] + draw(st.binary(max_size=8)) + raw[at + draw(st.integers(0, 20)):]
    return text.encode()
