"""The compiled validator (mrverify.format.fastschema) accepts exactly what jsonschema accepts.

``validate`` no longer runs jsonschema (it was 80 % of ``mrverify check``); the schema files
are unchanged as the contract, so the compiled validator must give the same accept/reject
on every document. Compared here on: malformed bisection-tree nodes (the hot spot), random
JSON values against every ``$defs`` entry of every schema file, and random mutations of
shipped certificates.
"""

from __future__ import annotations

import copy
import json
from functools import cache, lru_cache
from pathlib import Path

import jsonschema
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from referencing import Registry, Resource

from mrverify.format import SCHEMA_ID, _fast_validator, schema_files, validate
from mrverify.format.fastschema import Unsupported, compile_schema

ROOT = Path(__file__).resolve().parents[2]
BASE = "https://mrverify.invalid/schema/"


@lru_cache(maxsize=1)
def docs() -> dict:
    return {d["$id"]: d for d in (json.loads(t) for t in schema_files().values())}


@cache
def pair(uri: str, pointer: str):
    """(jsonschema validator, compiled ok) of the subschema at uri#pointer."""
    registry = Registry().with_resources((k, Resource.from_contents(v)) for k, v in docs().items())
    ref = {"$ref": f"{uri}#{pointer}"}
    slow = jsonschema.Draft202012Validator(ref, registry=registry)
    fast_ok, fast_err = compile_schema(docs(), uri, pointer)
    return slow, fast_ok, fast_err


def same(uri: str, pointer: str, value) -> None:
    slow, ok, err = pair(uri, pointer)
    expected = slow.is_valid(value)
    assert ok(value) is expected, (pointer, value)
    if not expected:
        msg, path = err(value)
        assert isinstance(msg, str) and isinstance(path, tuple)
    else:
        assert err(value) is None


# -- values --------------------------------------------------------------------------------------

RATIONALS = ["0", "1", "-3/2", "7/1", "1/0", "01", "-0", "1.5", "", "x", "1/2/3", "2\n", " 3",
             "-", "/2", "9" * 30, "1" * 20_001]
SCALARS = st.one_of(
    st.none(), st.booleans(), st.integers(-3, 3), st.sampled_from([0.0, 1.0, -1.0, 0.5, 1e300]),
    st.sampled_from(RATIONALS), st.text(max_size=6),
    st.sampled_from(["split", "leaf", "open", "sign", "u", "gain", "outside_S_e", "outside_S_x",
                     "point", "segment", "h_x", "h_e", "x_a", "proved", "tube"]))
INTERVALS = st.one_of(st.lists(st.sampled_from(RATIONALS[:6]), min_size=0, max_size=3), SCALARS)
JSON = st.recursive(SCALARS, lambda inner: st.one_of(
    st.lists(inner, max_size=4),
    st.dictionaries(st.sampled_from(["split", "at", "leaf", "box", "sign", "u", "mu", "gain",
                                     "witness", "kind", "z", "a", "x", "value", "multipliers",
                                     "row", "set", "center", "radius", "A", "b"]),
                    inner, max_size=4)), max_leaves=12)

NODE_KEYS = ["split", "at", "leaf", "box", "sign", "u", "mu", "gain", "witness", "extra"]
NODE_VALUES = {
    "split": st.one_of(st.integers(-1, 3), st.sampled_from([0.0, 1.5, True, "0", None])),
    "at": st.one_of(st.sampled_from(RATIONALS), st.integers(0, 2), st.none()),
    "leaf": st.one_of(st.sampled_from(["outside_S_e", "outside_S_x", "open", "sign", "u", "gain",
                                       "other", ""]), st.integers(0, 1), st.none()),
    "box": st.one_of(st.lists(INTERVALS, max_size=3), SCALARS),
    "sign": st.one_of(st.sampled_from([-1, 1, 0, 1.0, -1.0, True, "1"]), st.none()),
    "u": st.one_of(st.lists(st.sampled_from(RATIONALS[:8]), max_size=3), SCALARS),
    "mu": st.one_of(st.sampled_from(RATIONALS), SCALARS),
    "gain": st.one_of(st.sampled_from(RATIONALS), SCALARS),
    "witness": st.one_of(st.booleans(), SCALARS),
    "extra": SCALARS,
}


@st.composite
def nodes(draw):
    keys = draw(st.lists(st.sampled_from(NODE_KEYS), unique=True, max_size=5))
    return {k: draw(NODE_VALUES[k]) for k in keys}


A2 = BASE + "evidence/assumption_2.json"


@settings(max_examples=1000, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(nodes())
def test_tree_nodes_same_acceptance(node):
    same(A2, "/$defs/node", node)


@settings(max_examples=300, deadline=None)
@given(st.lists(nodes(), max_size=4))
def test_trees_same_acceptance(tree):
    same(A2, "/properties/tree", tree)


def test_valid_node_forms_are_accepted():
    box = [["0", "1"], ["-1/2", "1/2"]]
    for node in ({"split": 0, "at": "1/2"}, {"leaf": "open", "box": box},
                 {"leaf": "outside_S_e", "box": box, "witness": True},
                 {"leaf": "sign", "box": box, "sign": -1}, {"leaf": "u", "box": box, "u": ["1"]},
                 {"leaf": "u", "box": box, "u": ["1"], "mu": "2"},
                 {"leaf": "gain", "box": box, "gain": "1/3"}):
        slow, ok, _ = pair(A2, "/$defs/node")
        assert slow.is_valid(node) and ok(node), node


def _defs():
    out = []
    for uri, doc in sorted(docs().items()):
        for name in sorted(doc.get("$defs", {})):
            out.append((uri, f"/$defs/{name}"))
        for name in sorted(doc.get("properties", {})):
            out.append((uri, f"/properties/{name}"))
        out.append((uri, ""))
    return out


@pytest.mark.parametrize("uri, pointer", _defs(), ids=lambda v: v.rsplit("/", 1)[-1])
@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(value=JSON)
def test_every_definition_same_acceptance(uri, pointer, value):
    same(uri, pointer, value)


# -- mutated shipped certificates ------------------------------------------------------------------

SMALL = ["scalar", "di-positive", "segway-example1", "pendulum-gain"]


@cache
def shipped(name: str) -> str:
    return (ROOT / "certificates" / f"{name}.json").read_text()


def _paths(doc, limit=4000):
    out, stack = [], [((), doc)]
    while stack and len(out) < limit:
        path, node = stack.pop()
        out.append(path)
        if isinstance(node, dict):
            stack.extend(((*path, k), v) for k, v in node.items())
        elif isinstance(node, list):
            stack.extend(((*path, i), v) for i, v in enumerate(node))
    return out


MUTATIONS = {"name": st.sampled_from(SMALL), "pick": st.integers(0, 10**9),
             "op": st.sampled_from(["replace", "delete", "extra", "wrap", "duplicate"]),
             "value": JSON}


# The property (same accept/reject as jsonschema on every mutated document) does not depend on
# how many documents are drawn; jsonschema takes about 0.7 s on pendulum-gain, so the default run
# draws 50 (about 8 s) and the study below, marked slow, the 150 this test drew before.
@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(**MUTATIONS)
def test_mutated_certificates_same_acceptance(name, pick, op, value):
    _mutated_same_acceptance(name, pick, op, value)


@pytest.mark.slow
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(**MUTATIONS)
def test_mutated_certificates_same_acceptance_study(name, pick, op, value):
    _mutated_same_acceptance(name, pick, op, value)


def _mutated_same_acceptance(name, pick, op, value) -> None:
    cert = json.loads(shipped(name))
    paths = _paths(cert)
    path = paths[pick % len(paths)]
    if not path:
        return
    parent = cert
    for k in path[:-1]:
        parent = parent[k]
    last = path[-1]
    if op == "replace":
        parent[last] = value
    elif op == "delete":
        del parent[last]
    elif op == "extra" and isinstance(parent[last], dict):
        parent[last]["zz_extra"] = value
    elif op == "wrap":
        parent[last] = [parent[last]]
    elif op == "duplicate" and isinstance(parent, list):
        parent.append(copy.deepcopy(parent[last]))
    slow, ok, _ = pair(BASE + "mrverify-certificate-1.json", "")
    assert ok(cert) is slow.is_valid(cert), (name, path, op)


def test_shipped_certificates_valid_under_both():
    slow, ok, _ = pair(BASE + "mrverify-certificate-1.json", "")
    for path in sorted((ROOT / "certificates").glob("*.json")):
        if path.name == "schema.json":
            continue
        cert = json.loads(path.read_text())
        assert ok(cert) and slow.is_valid(cert), path.name


def test_validate_uses_the_compiled_validator():
    assert _fast_validator() is not None     # the shipped schema is inside the supported subset
    with pytest.raises(Unsupported):
        compile_schema({BASE + "x.json": {"$id": BASE + "x.json", "unevaluatedProperties": False}},
                       BASE + "x.json")


def test_not_an_object_and_version_are_still_unreadable():
    from mrverify.format import CertificateUnreadable

    with pytest.raises(CertificateUnreadable):
        validate([], "c.json")
    with pytest.raises(CertificateUnreadable):
        validate({"schema": SCHEMA_ID + "x"}, "c.json")
