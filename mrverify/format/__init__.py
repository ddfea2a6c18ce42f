"""The certificate file format ``mrverify-certificate/1``: JSON Schema, reading, writing.

This is the only code the generator (:mod:`mrverify.certify`) and the
independent checker (:mod:`mrverify.check`) share, so it imports nothing else
of ``mrverify``: the standard library and :mod:`jsonschema` only. The contract
(every key, and what each claim's evidence must show) is ``SPEC.md`` next to
this file; the schema files are under ``schema/`` and shipped as package data.

Errors
------
:class:`CertificateUnreadable` (a missing or unreadable file, text that is not
JSON, another schema version) is bad input: ``mrverify check`` exits 2.
:class:`CertificateInvalid` (the schema rejects the document: an unknown field,
a float where a rational must be, ...) is a rejected certificate: exit 3. Both
name the file and the JSON path of the problem, and subclass
:class:`CertificateFormatError` (a :class:`ValueError`).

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
import os
import tempfile
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

__all__ = [
    "SCHEMA_ID", "CertificateFormatError", "CertificateUnreadable", "CertificateInvalid",
    "read_certificate", "write_certificate", "validate", "load_schema", "schema_files",
    "dumps", "claim_label",
]

#: The value of the top-level ``schema`` key this version reads and writes.
SCHEMA_ID = "mrverify-certificate/1"
_MAIN = "mrverify-certificate-1.json"
_MAX_BYTES = 64 * 1024 * 1024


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
def _validator():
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


def validate(cert: Any, file: str = "<certificate>") -> None:
    """Check ``cert`` against the schema.

    Raises
    ------
    CertificateUnreadable
        If it is not an object or its ``schema`` is not :data:`SCHEMA_ID`.
    CertificateInvalid
        At the first schema violation (the deepest, most specific one), naming
        the JSON path and, inside a claim, the claim's id.
    """
    if not isinstance(cert, dict):
        raise CertificateUnreadable(file, "$", f"expected a JSON object, got {type(cert).__name__}")
    version = cert.get("schema")
    if version != SCHEMA_ID:
        raise CertificateUnreadable(file, "$.schema",
                                    f"expected {SCHEMA_ID!r}, got {_short(version)}")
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
    """Read and validate a certificate file.

    Raises
    ------
    CertificateUnreadable, CertificateInvalid
    """
    file = str(path)
    try:
        with open(path, "rb") as fh:
            raw = fh.read(_MAX_BYTES + 1)
    except OSError as exc:
        raise CertificateUnreadable(file, "<file>", f"cannot be read: {exc.strerror or exc}") from None
    if len(raw) > _MAX_BYTES:
        raise CertificateUnreadable(file, "<file>", f"larger than {_MAX_BYTES} bytes")
    try:
        cert = json.loads(raw.decode("utf-8"), parse_constant=_reject_constant)
    except UnicodeDecodeError:
        raise CertificateUnreadable(file, "<file>", "expected UTF-8 text") from None
    except json.JSONDecodeError as exc:
        raise CertificateUnreadable(file, "<file>", f"is not valid JSON: {exc.msg} at line "
                                                    f"{exc.lineno} column {exc.colno}") from None
    except ValueError as exc:
        raise CertificateUnreadable(file, "<file>", str(exc)) from None
    validate(cert, file)
    return cert


def _reject_constant(name: str) -> Any:
    raise ValueError(f"is not valid JSON: {name} is not a JSON number")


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
