"""A compiled validator for the JSON Schema subset of the certificate schema (draft 2020-12).

``mrverify check`` used to spend most of its time in :mod:`jsonschema` (about 20 µs
per JSON value, dominated by ``if``/``oneOf`` over the bisection-tree nodes). The schema
files stay the contract; this module compiles them once into plain Python closures
with the **same acceptance** as ``jsonschema.Draft202012Validator`` (a test runs
malformed documents through both), then validates in one pass with no error objects:

- ``ok(x)`` is the hot path (a bool, nothing allocated);
- ``err(x)`` runs only after ``ok`` said no, and returns ``(message, path)`` for the
  first violation found (``path`` a tuple of keys and indices).

Every keyword costs at most linear time in the instance (``uniqueItems`` hashes a
canonical form instead of comparing pairs), and messages quote at most a short excerpt
of the instance. Supported keywords: ``$ref`` (within and across the schema files),
``type``, ``enum``, ``const``, ``minimum``, ``maximum``, ``exclusiveMinimum``,
``exclusiveMaximum``, ``multipleOf``, ``minLength``, ``maxLength``, ``pattern``,
``items``, ``prefixItems``, ``minItems``, ``maxItems``, ``uniqueItems``, ``contains``,
``properties``, ``patternProperties``, ``additionalProperties``, ``required``,
``propertyNames``, ``minProperties``, ``maxProperties``, ``dependentRequired``,
``dependentSchemas``, ``allOf``, ``anyOf``, ``oneOf``, ``not``, ``if``/``then``/``else``;
annotations (``title``, ``description``, ``format``, ...) are ignored as jsonschema
ignores them by default. Any other keyword raises :class:`Unsupported` when compiling.
"""

from __future__ import annotations

import numbers
import re
import reprlib
from collections.abc import Callable, Mapping, Sequence
from fractions import Fraction
from typing import Any
from urllib.parse import unquote, urljoin

__all__ = ["Unsupported", "compile_schema"]

Ok = Callable[[Any], bool]
Err = Callable[[Any], "tuple[str, tuple] | None"]

_ANNOTATIONS = frozenset({
    "$schema", "$id", "$defs", "definitions", "$comment", "title", "description", "examples",
    "default", "deprecated", "readOnly", "writeOnly", "format", "contentEncoding",
    "contentMediaType", "contentSchema", "then", "else",  # then/else are read with "if"
})

_repr = reprlib.Repr()
_repr.maxstring = 60
_repr.maxother = 60
_repr.maxlist = _repr.maxtuple = 4
_repr.maxdict = 3
_repr.maxlevel = 3


def _r(x: Any) -> str:
    """A bounded excerpt of ``x`` for a message."""
    if isinstance(x, str) and len(x) > 60:
        return f"{x[:57]!r}... ({len(x)} characters)"
    return _repr.repr(x)


class Unsupported(ValueError):
    """The schema uses a keyword this compiler does not implement."""


# -- types and equality, exactly as jsonschema's draft 2020-12 type checker and _utils.equal --

def _is_integer(x) -> bool:
    if isinstance(x, bool):
        return False
    return isinstance(x, int) or (isinstance(x, float) and x.is_integer())


def _is_number(x) -> bool:
    return not isinstance(x, bool) and isinstance(x, numbers.Number)


_TYPES: dict[str, Callable[[Any], bool]] = {
    "array": lambda x: isinstance(x, list),
    "boolean": lambda x: isinstance(x, bool),
    "integer": _is_integer,
    "null": lambda x: x is None,
    "number": _is_number,
    "object": lambda x: isinstance(x, dict),
    "string": lambda x: isinstance(x, str),
}


def _unbool(x):
    if x is True:
        return _TRUE
    if x is False:
        return _FALSE
    return x


_TRUE, _FALSE = object(), object()


def _equal(a, b) -> bool:
    """jsonschema's ``equal``: True is not 1, sequences and mappings compared item by item."""
    if a is b:
        return True
    if isinstance(a, str) or isinstance(b, str):
        return a == b
    if isinstance(a, Sequence) and isinstance(b, Sequence):
        return len(a) == len(b) and all(_equal(i, j) for i, j in zip(a, b, strict=True))
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        return a.keys() == b.keys() and all(_equal(a[k], b[k]) for k in a)
    return _unbool(a) == _unbool(b)


def _canon(x):
    """A hashable form with _canon(a) == _canon(b) iff _equal(a, b) (for JSON values)."""
    if isinstance(x, bool):
        return ("b", x)
    if isinstance(x, str):
        return ("s", x)
    if isinstance(x, Sequence):
        return ("l", tuple(_canon(i) for i in x))
    if isinstance(x, Mapping):
        return ("d", frozenset((k, _canon(v)) for k, v in x.items()))
    if x is None:
        return ("z",)
    return ("n", x)


def _unique(x: list) -> bool:
    try:
        return len({_canon(i) for i in x}) == len(x)
    except TypeError:                        # unhashable non-JSON values: jsonschema's own test
        from jsonschema._utils import uniq
        return uniq(x)


# -- the compiler ------------------------------------------------------------------------------

def _accept(x) -> bool:
    return True


def _no_error(x):
    return None


def _pointer(doc: Any, fragment: str) -> Any:
    node = doc
    if not fragment:
        return node
    if not fragment.startswith("/"):
        raise Unsupported(f"$ref fragment {fragment!r} (anchors are not supported)")
    for part in fragment[1:].split("/"):
        part = unquote(part).replace("~1", "/").replace("~0", "~")
        node = node[int(part)] if isinstance(node, list) else node[part]
    return node


_STRING_KEYS = frozenset({"type", "pattern", "minLength", "maxLength"}) | _ANNOTATIONS


def _string_schema(schema: dict) -> tuple[Ok, Err] | None:
    """{"type": "string", "pattern", "minLength", "maxLength"} as one test (rationals, names)."""
    if schema.get("type") != "string" or not set(schema) <= _STRING_KEYS or "$id" in schema:
        return None
    lo, hi = schema.get("minLength", 0), schema.get("maxLength")
    pattern = schema.get("pattern")
    search = re.compile(pattern).search if pattern is not None else None

    def ok(x) -> bool:
        return (isinstance(x, str) and lo <= len(x) and (hi is None or len(x) <= hi)
                and (search is None or search(x) is not None))

    def err(x):
        if ok(x):
            return None
        if not isinstance(x, str):
            return f"{_r(x)} is not of type 'string'", ()
        if len(x) < lo:
            return f"{_r(x)} is too short ({len(x)}, the limit is {lo})", ()
        if hi is not None and len(x) > hi:
            return f"{_r(x)} is too long ({len(x)}, the limit is {hi})", ()
        return f"{_r(x)} does not match {pattern!r}", ()
    return ok, err


class _Compiler:
    def __init__(self, docs: dict[str, Any]) -> None:
        self.docs = docs                                   # $id (no fragment) -> document
        self.refs: dict[tuple[str, str], tuple[Ok, Err]] = {}

    def ref(self, base: str, ref: str) -> tuple[Ok, Err]:
        uri = urljoin(base, ref)
        doc_uri, _, fragment = uri.partition("#")
        key = (doc_uri, unquote(fragment))
        if key in self.refs:
            return self.refs[key]
        if doc_uri not in self.docs:
            raise Unsupported(f"$ref to an unknown document {doc_uri!r}")
        cell: list = []
        self.refs[key] = (lambda x: cell[0](x), lambda x: cell[1](x))   # for recursive refs
        compiled = self.compile(_pointer(self.docs[doc_uri], key[1]), doc_uri)
        cell.extend(compiled)
        self.refs[key] = compiled
        return compiled

    def compile(self, schema: Any, base: str) -> tuple[Ok, Err]:
        if schema is True or schema == {}:
            return _accept, _no_error
        if schema is False:
            return (lambda x: False), (lambda x: (f"False schema does not allow {_r(x)}", ()))
        if not isinstance(schema, dict):
            raise Unsupported(f"a schema must be an object or a boolean, got {schema!r}")
        if "$id" in schema:
            base = urljoin(base, schema["$id"])
        fast = _string_schema(schema)
        if fast is None:
            fast = self._array_schema(schema, base)
        if fast is None:
            fast = self._object_schema(schema, base)
        if fast is not None:
            return fast
        return self._generic(schema, base)

    def _generic(self, schema: dict, base: str) -> tuple[Ok, Err]:
        parts: list[tuple[Ok, Err]] = []
        done = set(_ANNOTATIONS)
        for key, method in self._KEYWORDS:
            if key in schema:
                done.add(key)
                out = method(self, schema[key], schema, base)
                if out is not None:
                    parts.append(out)
        extra = set(schema) - done - {"additionalProperties", "items", "minContains",
                                      "maxContains"}
        if extra:
            raise Unsupported(f"keyword(s) {sorted(extra)} are not supported")
        if not parts:
            return _accept, _no_error
        if len(parts) == 1:
            return parts[0]
        oks = tuple(p[0] for p in parts)
        errs = tuple(p[1] for p in parts)

        def ok(x, oks=oks) -> bool:
            for f in oks:
                if not f(x):
                    return False
            return True

        def err(x, errs=errs):
            for f in errs:
                e = f(x)
                if e is not None:
                    return e
            return None

        return ok, err

    _ARRAY_KEYS = frozenset({"type", "items", "prefixItems", "minItems", "maxItems"}) | _ANNOTATIONS

    def _array_schema(self, schema: dict, base: str) -> tuple[Ok, Err] | None:
        """An array schema of type, items, prefixItems, minItems, maxItems as one test."""
        if schema.get("type") != "array" or not set(schema) <= self._ARRAY_KEYS:
            return None
        lo, hi = schema.get("minItems", 0), schema.get("maxItems")
        heads = tuple(self.compile(h, base)[0] for h in schema.get("prefixItems", ()))
        n = len(heads)
        items = schema.get("items", True)
        rest = None if items is True else (False if items is False else self.compile(items, base)[0])
        if rest is _accept:
            rest = None
        slow = self._generic(schema, base)

        if n == 0 and rest is not None and rest is not False:
            def ok(x) -> bool:
                if not isinstance(x, list) or len(x) < lo or (hi is not None and len(x) > hi):
                    return False
                for v in x:
                    if not rest(v):
                        return False
                return True
        elif rest is False and n == 2 and lo <= 2 and (hi is None or hi >= 2):
            h0, h1 = heads

            def ok(x) -> bool:          # an interval [lo, hi]
                return (isinstance(x, list) and lo <= len(x) <= 2 and (len(x) < 1 or h0(x[0]))
                        and (len(x) < 2 or h1(x[1])))
        else:
            ok = slow[0]
        return ok, (lambda x: None if ok(x) else slow[1](x))

    _OBJECT_KEYS = frozenset({"type", "properties", "additionalProperties", "required"}) | _ANNOTATIONS

    def _object_schema(self, schema: dict, base: str) -> tuple[Ok, Err] | None:
        """A closed object schema (type, properties, additionalProperties false, required)."""
        if (schema.get("type") != "object" or not set(schema) <= self._OBJECT_KEYS
                or schema.get("additionalProperties", True) is not False):
            return None
        named = {k: self.compile(v, base)[0] for k, v in schema.get("properties", {}).items()}
        required = tuple(schema.get("required", ()))
        slow = self._generic(schema, base)

        def ok(x) -> bool:
            if not isinstance(x, dict):
                return False
            for k in required:
                if k not in x:
                    return False
            for k, v in x.items():
                f = named.get(k)
                if f is None or not f(v):
                    return False
            return True
        return ok, (lambda x: None if ok(x) else slow[1](x))

    # Each keyword method returns (ok, err) or None (nothing to check). Order: type first,
    # then the cheap size checks (so an over-long array is refused before its items are
    # looked at), then values, then structure.

    def k_type(self, types, schema, base):
        names = [types] if isinstance(types, str) else list(types)
        tests = tuple(_TYPES[t] for t in names)
        if len(tests) == 1:
            test = tests[0]
        else:
            def test(x, tests=tests):
                return any(t(x) for t in tests)
        shown = ", ".join(repr(t) for t in names)
        return test, lambda x: None if test(x) else (f"{_r(x)} is not of type {shown}", ())

    def k_enum(self, values, schema, base):
        values = list(values)
        if all(isinstance(v, str) for v in values):
            allowed = frozenset(values)

            def ok(x):
                return isinstance(x, str) and x in allowed
        else:
            def ok(x):
                return any(_equal(x, v) for v in values)
        return ok, lambda x: None if ok(x) else (f"{_r(x)} is not one of {_r(values)}", ())

    def k_const(self, value, schema, base):
        if isinstance(value, str):
            def ok(x):
                return isinstance(x, str) and x == value
        else:
            def ok(x):
                return _equal(x, value)
        return ok, lambda x: None if ok(x) else (f"{_r(value)} was expected", ())

    def _numeric(self, bound, fails, text):
        def ok(x):
            return not _is_number(x) or not fails(x, bound)
        return ok, lambda x: None if ok(x) else (f"{_r(x)} is {text} {bound!r}", ())

    def k_minimum(self, m, schema, base):
        return self._numeric(m, lambda x, m: x < m, "less than the minimum of")

    def k_maximum(self, m, schema, base):
        return self._numeric(m, lambda x, m: x > m, "greater than the maximum of")

    def k_exclusiveMinimum(self, m, schema, base):
        return self._numeric(m, lambda x, m: x <= m, "less than or equal to the minimum of")

    def k_exclusiveMaximum(self, m, schema, base):
        return self._numeric(m, lambda x, m: x >= m, "greater than or equal to the maximum of")

    def k_multipleOf(self, d, schema, base):
        def fails(x, d):
            if isinstance(d, float):
                q = x / d
                try:
                    return int(q) != q
                except OverflowError:
                    return (Fraction(x) / Fraction(d)).denominator != 1
            return bool(x % d)
        return self._numeric(d, fails, "not a multiple of")

    def _size(self, kind, n, fails, text):
        def ok(x):
            return not isinstance(x, kind) or not fails(len(x), n)
        return ok, lambda x: None if ok(x) else (f"{_r(x)} {text} ({len(x)}, the limit is {n})", ())

    def k_maxItems(self, n, schema, base):
        return self._size(list, n, lambda k, n: k > n, "is too long")

    def k_minItems(self, n, schema, base):
        return self._size(list, n, lambda k, n: k < n, "is too short")

    def k_maxLength(self, n, schema, base):
        return self._size(str, n, lambda k, n: k > n, "is too long")

    def k_minLength(self, n, schema, base):
        return self._size(str, n, lambda k, n: k < n, "is too short")

    def k_maxProperties(self, n, schema, base):
        return self._size(dict, n, lambda k, n: k > n, "has too many properties")

    def k_minProperties(self, n, schema, base):
        return self._size(dict, n, lambda k, n: k < n, "does not have enough properties")

    def k_pattern(self, pattern, schema, base):
        search = re.compile(pattern).search

        def ok(x):
            return not isinstance(x, str) or search(x) is not None
        return ok, lambda x: None if ok(x) else (f"{_r(x)} does not match {pattern!r}", ())

    def k_required(self, names, schema, base):
        names = tuple(names)
        if not names:
            return None

        def ok(x):
            if not isinstance(x, dict):
                return True
            for n in names:
                if n not in x:
                    return False
            return True

        def err(x):
            if isinstance(x, dict):
                for n in names:
                    if n not in x:
                        return f"{n!r} is a required property", ()
            return None
        return ok, err

    def k_dependentRequired(self, deps, schema, base):
        deps = {k: tuple(v) for k, v in deps.items()}

        def err(x):
            if isinstance(x, dict):
                for p, need in deps.items():
                    if p in x:
                        for n in need:
                            if n not in x:
                                return f"{n!r} is a dependency of {p!r}", ()
            return None
        return (lambda x: err(x) is None), err

    def k_dependentSchemas(self, deps, schema, base):
        subs = {k: self.compile(v, base) for k, v in deps.items()}

        def ok(x):
            return not isinstance(x, dict) or all(s[0](x) for p, s in subs.items() if p in x)

        def err(x):
            if isinstance(x, dict):
                for p, s in subs.items():
                    if p in x and not s[0](x):
                        return s[1](x)
            return None
        return ok, err

    def k_properties(self, props, schema, base):
        """properties, patternProperties and additionalProperties together."""
        named = {k: self.compile(v, base) for k, v in props.items()}
        patterns = [(re.compile(p).search, self.compile(s, base))
                    for p, s in schema.get("patternProperties", {}).items()]
        additional = schema.get("additionalProperties", True)
        closed = additional is False
        extra = None if additional is True or closed else self.compile(additional, base)
        named_ok = {k: v[0] for k, v in named.items()}

        def schemas_for(key):
            out = []
            if key in named:
                out.append(named[key])
            for search, sub in patterns:
                if search(key):
                    out.append(sub)
            if not out and extra is not None:
                out.append(extra)
            return out

        if not patterns and extra is None and not closed:
            named_items = tuple(named_ok.items())

            def ok(x):
                if not isinstance(x, dict):
                    return True
                for k, f in named_items:
                    if k in x and not f(x[k]):
                        return False
                return True
        elif not patterns and extra is None:
            def ok(x):
                if not isinstance(x, dict):
                    return True
                for k, v in x.items():
                    f = named_ok.get(k)
                    if f is None:
                        if closed:
                            return False
                    elif not f(v):
                        return False
                return True
        else:
            def ok(x):
                if not isinstance(x, dict):
                    return True
                for k, v in x.items():
                    subs = schemas_for(k)
                    if not subs and closed:
                        return False
                    for s in subs:
                        if not s[0](v):
                            return False
                return True

        def err(x):
            if not isinstance(x, dict):
                return None
            unexpected = [k for k in x if not schemas_for(k)] if closed else []
            if unexpected:
                shown = ", ".join(_r(k) for k in sorted(unexpected, key=str)[:5])
                if len(unexpected) > 5:
                    shown += f", ... ({len(unexpected)} in all)"
                verb = "was" if len(unexpected) == 1 else "were"
                if patterns:
                    return (f"{shown} {'does' if len(unexpected) == 1 else 'do'} not match any "
                            f"of the regexes: {', '.join(repr(p) for p in schema['patternProperties'])}",
                            ())
                return f"Additional properties are not allowed ({shown} {verb} unexpected)", ()
            for k, v in x.items():
                for s in schemas_for(k):
                    if not s[0](v):
                        msg, path = s[1](v)
                        return msg, (k, *path)
            return None
        return ok, err

    def k_patternProperties(self, pats, schema, base):
        if "properties" in schema:
            return None                                     # done by k_properties
        return self.k_properties({}, schema, base)

    def k_additionalProperties(self, add, schema, base):
        if "properties" in schema or "patternProperties" in schema:
            return None
        return self.k_properties({}, schema, base)

    def k_propertyNames(self, sub, schema, base):
        ok1, err1 = self.compile(sub, base)

        def ok(x):
            return not isinstance(x, dict) or all(ok1(k) for k in x)

        def err(x):
            if isinstance(x, dict):
                for k in x:
                    if not ok1(k):
                        msg, _ = err1(k)
                        return f"property name {msg}", ()
            return None
        return ok, err

    def k_prefixItems(self, prefix, schema, base):
        """prefixItems and items together."""
        heads = [self.compile(s, base) for s in prefix]
        items = schema.get("items", True)
        n = len(heads)
        rest = None if items is True else (False if items is False else self.compile(items, base))
        head_oks = tuple(h[0] for h in heads)

        def ok(x):
            if not isinstance(x, list):
                return True
            for f, v in zip(head_oks, x, strict=False):
                if not f(v):
                    return False
            if rest is None or len(x) <= n:
                return True
            if rest is False:
                return False
            f = rest[0]
            for i in range(n, len(x)):
                if not f(x[i]):
                    return False
            return True

        def err(x):
            if not isinstance(x, list):
                return None
            for i, (h, v) in enumerate(zip(heads, x, strict=False)):
                if not h[0](v):
                    msg, path = h[1](v)
                    return msg, (i, *path)
            if rest is None or len(x) <= n:
                return None
            if rest is False:
                return (f"Expected at most {n} item{'s' if n != 1 else ''} but found "
                        f"{len(x) - n} extra", ())
            for i in range(n, len(x)):
                if not rest[0](x[i]):
                    msg, path = rest[1](x[i])
                    return msg, (i, *path)
            return None
        return ok, err

    def k_items(self, items, schema, base):
        if "prefixItems" in schema:
            return None
        if items is False:
            return self.k_prefixItems([], schema, base)
        f, e = self.compile(items, base)
        if f is _accept:
            return None

        def ok(x):
            if not isinstance(x, list):
                return True
            for v in x:
                if not f(v):
                    return False
            return True

        def err(x):
            if isinstance(x, list):
                for i, v in enumerate(x):
                    if not f(v):
                        msg, path = e(v)
                        return msg, (i, *path)
            return None
        return ok, err

    def k_uniqueItems(self, flag, schema, base):
        if not flag:
            return None

        def ok(x):
            return not isinstance(x, list) or _unique(x)
        return ok, lambda x: None if ok(x) else (f"{_r(x)} has non-unique elements", ())

    def k_contains(self, sub, schema, base):
        if "minContains" in schema or "maxContains" in schema:
            raise Unsupported("minContains/maxContains")
        f, _ = self.compile(sub, base)

        def ok(x):
            return not isinstance(x, list) or any(f(v) for v in x)
        return ok, lambda x: None if ok(x) else (f"{_r(x)} does not contain items matching "
                                                 "the given schema", ())

    def _discriminated(self, subs, base) -> tuple[Ok, Err] | None:
        """allOf of ``{"if": {"properties": {k: {"const"|"enum": strings}}}, "then": ...}`` on one k.

        Such an ``if`` holds when x is not an object, lacks k, or has a string x[k] among
        the values, so a dict from value to the ``then`` schemas gives the same result as
        trying every ``if`` (the tree nodes' leaf kinds).
        """
        key, table, thens = None, {}, []
        for sub in subs:
            if not isinstance(sub, dict) or set(sub) - {"if", "then", "description"} or "if" not in sub:
                return None
            cond = sub["if"]
            if not isinstance(cond, dict) or set(cond) != {"properties"} or len(cond["properties"]) != 1:
                return None
            (k, test), = cond["properties"].items()
            if key not in (None, k) or not isinstance(test, dict) or len(test) != 1:
                return None
            key = k
            values = [test["const"]] if "const" in test else test.get("enum")
            if not isinstance(values, list) or not all(isinstance(v, str) for v in values):
                return None
            then = self.compile(sub.get("then", True), base)
            thens.append(then)
            for v in values:
                table.setdefault(v, []).append(then)
        if key is None:
            return None
        table = {v: tuple(ts) for v, ts in table.items()}
        every = tuple(thens)

        def applicable(x):
            if not isinstance(x, dict) or key not in x:
                return every
            v = x[key]
            return table.get(v, ()) if isinstance(v, str) else ()

        def ok(x) -> bool:
            for f, _ in applicable(x):
                if not f(x):
                    return False
            return True

        def err(x):
            for f, e in applicable(x):
                if not f(x):
                    return e(x)
            return None
        return ok, err

    def k_allOf(self, subs, schema, base):
        fast = self._discriminated(subs, base)
        if fast is not None:
            return fast
        parts = [self.compile(s, base) for s in subs]

        def ok(x):
            for f, _ in parts:
                if not f(x):
                    return False
            return True

        def err(x):
            for f, e in parts:
                if not f(x):
                    return e(x)
            return None
        return ok, err

    def _best(self, x, parts):
        """The most specific reason among failing alternatives: the deepest, then not a type error."""
        best = None
        for _f, e in parts:
            msg, path = e(x)
            rank = (len(path), "is not of type" not in msg)
            if best is None or rank > best[0]:
                best = (rank, msg, path)
        if best[0][0] == 0 and not best[0][1]:
            return f"{_r(x)} is not valid under any of the given schemas", ()
        return best[1], best[2]

    def k_anyOf(self, subs, schema, base):
        parts = [self.compile(s, base) for s in subs]

        def ok(x):
            return any(f(x) for f, _ in parts)
        return ok, lambda x: None if ok(x) else self._best(x, parts)

    def k_oneOf(self, subs, schema, base):
        parts = [self.compile(s, base) for s in subs]

        def ok(x):
            n = 0
            for f, _ in parts:
                if f(x):
                    n += 1
                    if n > 1:
                        return False
            return n == 1

        def err(x):
            n = sum(1 for f, _ in parts if f(x))
            if n == 1:
                return None
            if n > 1:
                return f"{_r(x)} is valid under more than one of the given schemas", ()
            return self._best(x, parts)
        return ok, err

    def k_not(self, sub, schema, base):
        f, _ = self.compile(sub, base)
        return (lambda x: not f(x)), (lambda x: None if not f(x) else
                                      (f"{_r(x)} should not be valid under {_r(sub)}", ()))

    def k_if(self, cond, schema, base):
        c, _ = self.compile(cond, base)
        then = self.compile(schema["then"], base) if "then" in schema else (_accept, _no_error)
        other = self.compile(schema["else"], base) if "else" in schema else (_accept, _no_error)
        t_ok, t_err = then
        e_ok, e_err = other

        def ok(x):
            return t_ok(x) if c(x) else e_ok(x)

        def err(x):
            return t_err(x) if c(x) else e_err(x)
        return ok, err

    def k_ref(self, ref, schema, base):
        return self.ref(base, ref)

    _KEYWORDS = [
        ("type", k_type), ("maxItems", k_maxItems), ("minItems", k_minItems),
        ("maxLength", k_maxLength), ("minLength", k_minLength),
        ("maxProperties", k_maxProperties), ("minProperties", k_minProperties),
        ("const", k_const), ("enum", k_enum), ("pattern", k_pattern),
        ("minimum", k_minimum), ("maximum", k_maximum), ("exclusiveMinimum", k_exclusiveMinimum),
        ("exclusiveMaximum", k_exclusiveMaximum), ("multipleOf", k_multipleOf),
        ("required", k_required), ("dependentRequired", k_dependentRequired),
        ("properties", k_properties), ("patternProperties", k_patternProperties),
        ("additionalProperties", k_additionalProperties), ("propertyNames", k_propertyNames),
        ("dependentSchemas", k_dependentSchemas),
        ("prefixItems", k_prefixItems), ("items", k_items), ("uniqueItems", k_uniqueItems),
        ("contains", k_contains),
        ("allOf", k_allOf), ("anyOf", k_anyOf), ("oneOf", k_oneOf), ("not", k_not),
        ("if", k_if), ("$ref", k_ref),
    ]


def compile_schema(docs: dict[str, Any], main: str, pointer: str = "") -> tuple[Ok, Err]:
    """Compile ``main`` (an ``$id`` of one of ``docs``) at JSON pointer ``pointer``.

    ``docs`` maps each document's ``$id`` to the document. Returns ``(ok, err)``:
    ``ok(x)`` is True when ``x`` is valid, ``err(x)`` (call it when ``ok`` is False)
    gives ``(message, path)`` of the first violation.

    Raises
    ------
    Unsupported
        A keyword outside the subset (see the module docstring), or an unresolvable ``$ref``.
    """
    comp = _Compiler({k.partition("#")[0]: v for k, v in docs.items()})
    return comp.ref(main, "#" + pointer)
