"""The certificate file format ``mrverify-certificate/1``: JSON Schema, reading, writing.

This is the only code the generator (:mod:`mrverify.certify`) and the
independent checker (:mod:`mrverify.check`) share, so it imports nothing else
of ``mrverify``: the standard library and :mod:`jsonschema` only. The contract
(every key, and what each claim's evidence must show) is ``SPEC.md`` next to
this file; the schema files are under ``schema/`` and shipped as package data.

Errors
------
:class:`CertificateUnreadable` (a missing or unreadable file, not a regular file,
text that is not JSON, a file beyond the limits of :data:`LIMITS` as a whole: its
size, nesting depth or number of values; another schema version) is bad input:
``mrverify check`` exits 2. :class:`CertificateInvalid` (the schema rejects the
document: an unknown field, a float where a rational must be, a string or array
beyond its ``maxLength``/``maxItems``, a duplicated key, ...) is a rejected
certificate: exit 3. Both name the file and the JSON path of the problem, and
subclass :class:`CertificateFormatError` (a :class:`ValueError`).

Reading is bounded before anything is trusted: :func:`read_regular_file` (of
:mod:`mrverify.io`) refuses devices, FIFOs and directories and reads at most the limit; a
pre-scan of the bytes bounds depth and value count before :func:`json.loads` runs;
validation is the compiled validator of ``fastschema`` (same acceptance as
``jsonschema``, linear time).

Examples
--------
>>> import tempfile, pathlib
>>> path = pathlib.Path(tempfile.mkdtemp()) / "c.json"
>>> _ = path.write_text('{"schema": "mrverify-certificate/0"}')
>>> try:
...     read_certificate(path)
... except CertificateUnreadable as exc:
...     print(exc)                                  # doctest: +ELLIPSIS
/...c.json: $.schema: expected 'mrverify-certificate/1', got 'mrverify-certificate/0'
"""

from __future__ import annotations

import contextlib
import json
import logging
import math
import os
import re
import tempfile
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

from mrverify.format.limits import LIMITS
from mrverify.io import FileRefused, json_structure, read_regular_file

__all__ = [
    "SCHEMA_ID", "LIMITS", "CertificateFormatError", "CertificateUnreadable", "CertificateInvalid",
    "FileRefused", "read_regular_file", "read_design_file", "read_certificate", "parse_certificate_bytes",
    "write_certificate", "validate", "load_schema", "schema_files", "dumps", "claim_label",
]

logger = logging.getLogger(__name__)

#: The value of the top-level ``schema`` key this version reads and writes.
SCHEMA_ID = "mrverify-certificate/1"
_MAIN = "mrverify-certificate-1.json"
_MAX_BYTES = LIMITS["certificate_bytes"]


class CertificateFormatError(ValueError):
    """A certificate file could not be used; ``file`` and ``path`` (JSON path) say where."""

    def __init__(self, file: str, path: str, problem: str) -> None:
        self.file = file
        self.path = path
        self.problem = problem
        super().__init__(f"{file}: {path}: {problem}")


class CertificateUnreadable(CertificateFormatError):
    """Missing or unreadable file, not JSON, or another schema version (bad input)."""


class CertificateInvalid(CertificateFormatError):
    """The document is JSON of this schema version but the schema rejects it."""


def schema_files() -> dict[str, str]:
    """Every schema file shipped with the package, by path relative to ``schema/``."""
    root = resources.files("mrverify.format").joinpath("schema")
    out = {_MAIN: root.joinpath(_MAIN).read_text(encoding="utf-8")}
    for entry in root.joinpath("evidence").iterdir():
        if entry.name.endswith(".json"):
            out[f"evidence/{entry.name}"] = entry.read_text(encoding="utf-8")
    return out


@lru_cache(maxsize=1)
def _fast_validator():
    """The compiled validator of the main schema (:mod:`mrverify.format.fastschema`), or None."""
    from mrverify.format.fastschema import Unsupported, compile_schema

    docs = {doc["$id"]: doc for doc in (json.loads(t) for t in schema_files().values())}
    try:
        return compile_schema(docs, json.loads(schema_files()[_MAIN])["$id"])
    except Unsupported as exc:   # a schema keyword outside the subset: jsonschema validates
        logger.warning("schema: %s; validating with jsonschema (slow)", exc)
        return None


@lru_cache(maxsize=1)
def _validator():
    """The :mod:`jsonschema` validator of the main schema (the reference the fast one matches)."""
    import jsonschema
    from referencing import Registry, Resource

    docs = {name: json.loads(text) for name, text in schema_files().items()}
    registry = Registry().with_resources(
        (doc["$id"], Resource.from_contents(doc)) for doc in docs.values())
    main = docs[_MAIN]
    jsonschema.Draft202012Validator.check_schema(main)
    return jsonschema.Draft202012Validator(main, registry=registry)


def load_schema() -> dict:
    """The main schema document (a fresh copy)."""
    return json.loads(schema_files()[_MAIN])


def _json_path(parts: Any) -> str:
    out = "$"
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else f".{p}"
    return out


def claim_label(cert: Any, parts: Any) -> str:
    """``claim 'tube' ($.claims[1].evidence...)`` for a JSON path inside a claim, else the path."""
    parts = list(parts)
    path = _json_path(parts)
    if len(parts) >= 2 and parts[0] == "claims" and isinstance(parts[1], int):
        try:
            cid = cert["claims"][parts[1]]["id"]
        except (KeyError, IndexError, TypeError):
            cid = None
        if isinstance(cid, str):
            return f"claim {cid[:60]!r} ({path})"
    return path


def _check_version(cert: Any, file: str) -> None:
    if not isinstance(cert, dict):
        raise CertificateUnreadable(file, "$", f"expected a JSON object, got {type(cert).__name__}")
    version = cert.get("schema")
    if version != SCHEMA_ID:
        raise CertificateUnreadable(file, "$.schema",
                                    f"expected {SCHEMA_ID!r}, got {_short(version)}")


def validate(cert: Any, file: str = "<certificate>") -> None:
    """Check ``cert`` against the schema.

    Raises
    ------
    CertificateUnreadable
        If it is not an object or its ``schema`` is not :data:`SCHEMA_ID`.
    CertificateInvalid
        At the first schema violation the compiled validator (:mod:`mrverify.format.fastschema`,
        the same acceptance as jsonschema, linear time) finds, naming the JSON path and,
        inside a claim, the claim's id.
    """
    _check_version(cert, file)
    fast = _fast_validator()
    if fast is not None:
        ok, err = fast
        if ok(cert):
            return
        problem, parts = err(cert)
        raise CertificateInvalid(file, claim_label(cert, parts), _short_msg(problem))
    import jsonschema

    errors = sorted(_validator().iter_errors(cert), key=lambda e: list(e.absolute_path))
    if errors:
        err = jsonschema.exceptions.best_match(errors)
        while err.context:  # descend into oneOf/anyOf to the most specific reason
            err = jsonschema.exceptions.best_match(err.context)
        raise CertificateInvalid(file, claim_label(cert, err.absolute_path), _short_msg(err.message))


def _short(value: Any, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else f"{text[:limit - 1]}... ({len(text)} characters)"


def _short_msg(text: str, limit: int = 200) -> str:
    return text if len(text) <= limit else f"{text[:limit - 1]}..."


def read_certificate(path: str | Path) -> dict:
    """Read and validate a certificate file (a regular file of at most ``LIMITS["certificate_bytes"]``).

    Raises
    ------
    CertificateUnreadable, CertificateInvalid
    """
    file = str(path)
    try:
        raw = read_regular_file(path, limit=_MAX_BYTES, what="the certificate")
    except FileRefused as exc:
        raise CertificateUnreadable(file, "<file>", f"cannot be read: {exc}") from None
    except OSError as exc:
        raise CertificateUnreadable(file, "<file>", f"cannot be read: {exc.strerror or exc}") from None
    return parse_certificate_bytes(raw, file)


def read_design_file(path: str | os.PathLike) -> bytes:
    """The bytes of the design file a certificate names: a regular file of at most
    ``LIMITS["design_bytes"]`` (the design loader's own limit), read with
    :func:`read_regular_file`.

    Raises
    ------
    OSError
        :class:`FileRefused` (a device, FIFO, directory, too large, an unusable path)
        or the OS's error (missing, permission).
    """
    return read_regular_file(path, limit=LIMITS["design_bytes"], what="the design file")


_SURROGATE_ESCAPE = re.compile(r"\\u[dD][89a-fA-F]")


class _DuplicateKeys(dict):
    """An object that had a key twice (``key`` the first); the reader rejects the certificate."""

    key: str = ""


def _path_to(doc: Any, target: Any) -> list:
    stack: list = [(doc, [])]
    while stack:
        node, path = stack.pop()
        if node is target:
            return path
        if isinstance(node, dict):
            stack.extend((v, path + [k]) for k, v in node.items() if isinstance(v, (dict, list)))
        elif isinstance(node, list):
            stack.extend((v, path + [i]) for i, v in enumerate(node) if isinstance(v, (dict, list)))
    return []


def parse_certificate_bytes(raw: bytes, file: str = "<certificate>", *,
                            validate_schema: bool = True) -> dict:
    """Parse the bytes of a certificate within :data:`LIMITS`, then (by default) :func:`validate` it.

    Raises
    ------
    CertificateUnreadable
        Larger than ``LIMITS["certificate_bytes"]``, nested deeper than ``LIMITS["depth"]``,
        more than ``LIMITS["values"]`` JSON values, not UTF-8, not JSON (``NaN``,
        ``Infinity`` and numbers beyond a double are not JSON numbers here), a string
        holding a lone UTF-16 surrogate, not an object, another schema version.
    CertificateInvalid
        A key twice in one object (naming the object and the key), or the schema rejects it.
    """
    if len(raw) > _MAX_BYTES:
        raise CertificateUnreadable(file, "<file>", f"is larger than {_MAX_BYTES} bytes")
    depth, values = json_structure(raw)
    if values > LIMITS["values"]:
        raise CertificateUnreadable(file, "<file>", f"has more than {LIMITS['values']} JSON values "
                                    f"(about {values})")
    if depth > LIMITS["depth"]:
        raise CertificateUnreadable(file, "<file>", f"is nested {depth} deep, deeper than the "
                                    f"{LIMITS['depth']} levels a certificate may have")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise CertificateUnreadable(file, "<file>", "expected UTF-8 text") from None
    duplicates: list[_DuplicateKeys] = []

    def pairs_hook(pairs: list) -> dict:
        obj = dict(pairs)
        if len(obj) != len(pairs):
            obj = _DuplicateKeys(obj)
            seen: set = set()
            obj.key = next(k for k, _ in pairs if k in seen or seen.add(k))
            duplicates.append(obj)
        return obj

    try:
        cert = json.loads(text, object_pairs_hook=pairs_hook, parse_constant=_reject_constant,
                          parse_float=_finite_float)
    except json.JSONDecodeError as exc:
        raise CertificateUnreadable(file, "<file>", f"is not valid JSON: {exc.msg} at line "
                                                    f"{exc.lineno} column {exc.colno}") from None
    except RecursionError:
        raise CertificateUnreadable(file, "<file>", "is nested too deeply") from None
    except ValueError as exc:       # NaN, Infinity, 1e999, an integer of more than 4300 digits
        text_ = str(exc)
        raise CertificateUnreadable(file, "<file>", text_ if text_.startswith("is not valid JSON")
                                    else f"is not valid JSON: {_short_msg(text_)}") from None
    if _SURROGATE_ESCAPE.search(text):
        try:
            json.dumps(cert, ensure_ascii=False).encode("utf-8")
        except UnicodeEncodeError:
            raise CertificateUnreadable(file, "<file>", "a string holds a lone UTF-16 surrogate "
                                        "(\\ud800-\\udfff), which is not Unicode text") from None
    _check_version(cert, file)
    if duplicates:
        first = duplicates[0]
        raise CertificateInvalid(file, claim_label(cert, _path_to(cert, first)),
                                 f"key {_short(first.key, 60)} appears more than once in the object")
    if validate_schema:
        validate(cert, file)
    return cert


def _reject_constant(name: str) -> Any:
    raise ValueError(f"is not valid JSON: {name} is not a JSON number")


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"is not valid JSON: the number {_short(text, 40)} is beyond the range "
                         "of a double")
    return value


def dumps(cert: dict) -> str:
    """The canonical text of a certificate (sorted keys, two-space indent, final newline)."""
    return json.dumps(cert, indent=2, sort_keys=True, ensure_ascii=False, allow_nan=False) + "\n"


def write_certificate(path: str | Path, cert: dict) -> None:
    """Validate ``cert`` and write it atomically (a temporary file, then a rename).

    Raises
    ------
    CertificateUnreadable, CertificateInvalid
        Nothing is written.
    """
    validate(cert, str(path))
    text = dumps(cert)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        try:
            mode = path.stat().st_mode & 0o777
        except FileNotFoundError:
            mask = os.umask(0)
            os.umask(mask)
            mode = 0o666 & ~mask
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
