"""A constraint set read from a file that ``mrverify sets --export`` wrote.

In a design file, ``X_d = { file = "sets.json", set = "X_F" }`` (or a ``.mat``
file) reads that H-representation, exactly: every entry is the double stored in
the file, and the exact value of the set is that double as a Fraction (no
decimal rounding in between). ``set`` is ``S_e_bar``, ``X_F``, or ``E/k``,
``X_tightened/k``, ``V_tightened/k`` for the k-th entry of a list. A relative
path is relative to the design file's folder.

A sets file comes from someone else, so it is read on the design reader's terms:

* a regular file only (a FIFO, a device, a directory, also through a symlink, is
  refused before a byte is read), at most :data:`SET_FILE_BYTES` bytes, of which
  at most that many plus one are read;
* JSON: strict (UTF-8, no ``NaN``/``Infinity``, no key twice in an object),
  nested at most :data:`~mrverify.design.limits.JSON_DEPTH` deep (checked before
  the parser runs), schema ``mrverify-sets/1``, every top-level key known and of
  the documented type, each set exactly ``{"A", "b"}``;
* ``.mat``: MATLAB 5 files only, a compressed variable inflated to at most
  :data:`SET_FILE_BYTES` bytes, no variable twice; each set a struct with the
  fields ``A`` and ``b``, real numeric (not logical, not text) arrays, ``b`` a
  vector;
* the rows are refused on the same terms as ``{A, b}`` in the design file: numbers
  (not booleans or strings), ``A`` a list of rows of ``n`` numbers and ``b`` one
  number per row, at most ``LIMITS["rows"]`` rows, finite, within the magnitude
  limit, no zero row (and nonempty, checked by the caller).
"""

from __future__ import annotations

import io
import math
import re
import struct
import zlib
from fractions import Fraction
from pathlib import Path

import numpy as np

from mrverify.design.limits import LIMITS, JsonRefused, strict_json
from mrverify.design.reader import Table
from mrverify.errors import excerpt
from mrverify.io import FileRefused, read_regular_file

__all__ = ["SET_FILE_BYTES", "read_set_file"]

_SET = re.compile(r"^(S_e_bar|X_F)$|^(E|X_tightened|V_tightened)/(\d{1,4})$")
#: Largest sets file read (bytes; for .mat also the inflated size of its compressed variables).
SET_FILE_BYTES = 32 * 1024 * 1024
_LISTS = ("E", "X_tightened", "V_tightened")
_SINGLE = ("S_e_bar", "X_F")
_BIG = float(LIMITS["magnitude"])


def _resolve(t: Table) -> Path:
    path = Path(t.string("file"))
    if not path.is_absolute():
        base = Path(t.file).parent if not t.file.startswith("<") else Path.cwd()
        path = base / path
    if path.suffix.lower() not in (".json", ".mat"):
        raise t.error("file", f"expected a .json or .mat file written by mrverify sets --export; "
                              f"got {excerpt(path.name)}")
    return path


def _read(t: Table, path: Path) -> bytes:
    try:
        return read_regular_file(path, limit=SET_FILE_BYTES, what="the sets file")
    except FileRefused as exc:
        raise t.error("file", f"{path}: {exc}") from None
    except OSError as exc:
        raise t.error("file", f"{path} cannot be read: {exc.strerror or exc}") from None


# --- JSON ------------------------------------------------------------------------------------

def _is_number(v) -> bool:
    return not isinstance(v, bool) and isinstance(v, (int, float))


def _finite(v) -> bool:
    """A number (not a boolean) that is finite with |v| <= the magnitude limit."""
    if isinstance(v, int) and not isinstance(v, bool):
        return abs(v) <= _BIG            # before any float(): 10**400 does not convert
    return isinstance(v, float) and math.isfinite(v) and abs(v) <= _BIG


def _json_hs(value, where: str, fail) -> dict | None:
    """An ``{"A", "b"}`` object of a JSON sets file, checked structurally (shapes later)."""
    if value is None:
        return None
    if not isinstance(value, dict) or set(value) != {"A", "b"}:
        got = sorted(value) if isinstance(value, dict) else type(value).__name__
        raise fail(f"{where}: expected an object with exactly the keys A and b, got {excerpt(got)}")
    A, b = value["A"], value["b"]
    if not isinstance(A, list) or len(A) > LIMITS["rows"]:
        raise fail(f"{where}.A: expected a list of at most {LIMITS['rows']} rows")
    for i, row in enumerate(A):
        if not isinstance(row, list) or not all(_finite(x) for x in row):
            raise fail(f"{where}.A row {i}: expected a list of finite numbers with |x| <= "
                       f"{_BIG:.0e} (not booleans or strings), got {excerpt(row)}")
    if not isinstance(b, list) or not all(_finite(x) for x in b):
        raise fail(f"{where}.b: expected a list of finite numbers with |x| <= {_BIG:.0e}, one per "
                   f"row of A (not booleans, strings or lists), got {excerpt(b)}")
    return value


def _json_sets(raw: bytes, path: Path, t: Table) -> dict:
    """The sets of an exported .json file, every top-level key checked."""
    def fail(what: str):
        return t.error("file", f"{path}: {what}")

    try:
        data = strict_json(raw)
    except JsonRefused as exc:
        raise fail(str(exc)) from None
    if not isinstance(data, dict) or data.get("schema") != "mrverify-sets/1":
        raise fail("expected schema 'mrverify-sets/1' (a file of mrverify sets --export)")
    known = {"schema", "design", "sha256", "states", "inputs", "planner_period", "horizon",
             "X_F_status", *_SINGLE, *_LISTS}
    unknown = sorted(set(data) - known)
    if unknown:
        raise fail(f"unknown key {excerpt(unknown[0])}; allowed keys: {', '.join(sorted(known))}")
    for key in ("design", "sha256", "X_F_status"):
        if key in data and not isinstance(data[key], str):
            raise fail(f"key {key!r}: expected a string, got {excerpt(data[key])}")
    for key in ("states", "inputs"):
        if key in data and not (isinstance(data[key], list) and len(data[key]) <= 64
                                and all(isinstance(s, str) for s in data[key])):
            raise fail(f"key {key!r}: expected a list of names, got {excerpt(data[key])}")
    if "planner_period" in data and not (_is_number(data["planner_period"])
                                         and 0 < data["planner_period"] <= _BIG):
        raise fail(f"key 'planner_period': expected a positive number, got "
                   f"{excerpt(data['planner_period'])}")
    if "horizon" in data and not (isinstance(data["horizon"], int) and not isinstance(data["horizon"], bool)
                                  and 1 <= data["horizon"] <= LIMITS["horizon"]):
        raise fail(f"key 'horizon': expected an integer in [1, {LIMITS['horizon']}], got "
                   f"{excerpt(data['horizon'])}")
    out: dict = {}
    for key in _SINGLE:
        if key in data:
            out[key] = _json_hs(data[key], key, fail)
    for key in _LISTS:
        if key in data:
            value = data[key]
            if not isinstance(value, list) or len(value) > LIMITS["horizon"] + 1:
                raise fail(f"key {key!r}: expected a list of at most {LIMITS['horizon'] + 1} "
                           f"sets {{A, b}}, got {excerpt(value)}")
            out[key] = [_json_hs(v, f"{key}/{k}", fail) for k, v in enumerate(value)]
            if any(v is None for v in out[key]):
                raise fail(f"key {key!r}: expected sets {{A, b}}, got null")
    return out


# --- MATLAB ----------------------------------------------------------------------------------

_MI_INT8, _MI_MATRIX, _MI_COMPRESSED = 1, 14, 15


def _mat_name(body: bytes, order: str) -> str | None:
    """The variable name of an miMATRIX element's body (its third subelement), or None."""
    pos = 0
    for i in range(3):
        if pos + 8 > len(body):
            return None
        kind, size = struct.unpack_from(order + "II", body, pos)
        if kind >> 16:                      # small data element: data in the tag's last 4 bytes
            size, kind = kind >> 16, kind & 0xFFFF
            data, pos = body[pos + 4:pos + 4 + size], pos + 8
        else:
            data, pos = body[pos + 8:pos + 8 + size], pos + 8 + size + (-size % 8)
        if i == 2:
            return data.decode("latin-1") if kind == _MI_INT8 else None
    return None


def _mat_check(raw: bytes, fail) -> None:
    """Walk the top-level elements of a MATLAB 5 file before scipy reads it: a compressed
    variable inflates to at most :data:`SET_FILE_BYTES` bytes in all, no name twice."""
    if len(raw) < 128 or raw[126:128] not in (b"IM", b"MI"):
        raise fail("expected a MATLAB 5 file (as mrverify sets --export writes; MATLAB 7.3/HDF5 "
                   "files are not read)")
    order = "<" if raw[126:128] == b"IM" else ">"
    pos, inflated, names = 128, 0, set()
    while pos + 8 <= len(raw):
        kind, size = struct.unpack_from(order + "II", raw, pos)
        body = raw[pos + 8:pos + 8 + size]
        if len(body) < size:
            raise fail(f"truncated: a variable at byte {pos} declares {size} bytes, {len(body)} remain")
        pos += 8 + size + (0 if kind == _MI_COMPRESSED else -size % 8)
        if kind == _MI_COMPRESSED:
            inflate = zlib.decompressobj()
            try:
                head = inflate.decompress(body, SET_FILE_BYTES - inflated + 1)
            except zlib.error as exc:
                raise fail(f"a compressed variable does not inflate: {exc}") from None
            inflated += len(head)
            while inflate.unconsumed_tail and inflated <= SET_FILE_BYTES:
                try:
                    more = inflate.decompress(inflate.unconsumed_tail, SET_FILE_BYTES - inflated + 1)
                except zlib.error as exc:
                    raise fail(f"a compressed variable does not inflate: {exc}") from None
                if not more:
                    break
                inflated += len(more)
            if inflated > SET_FILE_BYTES:
                raise fail(f"its compressed variables inflate beyond {SET_FILE_BYTES} bytes (the limit)")
            if len(head) < 8:
                continue
            kind, _ = struct.unpack_from(order + "II", head, 0)
            body = head[8:]
        if kind == _MI_MATRIX:
            name = _mat_name(body, order)
            if name is not None:
                if name in names:
                    raise fail(f"the variable {excerpt(name)} appears twice")
                names.add(name)


def _mat_array(value, where: str, fail) -> np.ndarray:
    """A real floating-point (double or single) array: scipy reads a logical array as uint8,
    so integer classes are refused with it (the exporter and MATLAB write doubles)."""
    arr = np.asarray(value)
    if arr.dtype.kind != "f":
        what = {"b": "logical", "c": "complex", "U": "text", "S": "text", "O": "a cell or struct",
                "u": f"{arr.dtype} (a logical or unsigned integer array)",
                "i": f"{arr.dtype} (an integer array)"}.get(arr.dtype.kind, str(arr.dtype))
        raise fail(f"{where}: expected a real floating-point (double) array, got {what}")
    return arr.astype(float)


def _mat_hs(value, where: str, fail) -> dict:
    names = getattr(getattr(value, "dtype", None), "names", None)
    if names is None or set(names) != {"A", "b"} or value.size != 1:
        raise fail(f"{where}: expected a struct with exactly the fields A and b, got "
                   f"{excerpt(getattr(value, 'dtype', type(value).__name__))}")
    s = value.reshape(-1)[0]
    A = _mat_array(s["A"], f"{where}.A", fail)
    b = _mat_array(s["b"], f"{where}.b", fail)
    if A.ndim != 2:
        raise fail(f"{where}.A: expected a matrix, got an array of shape {A.shape}")
    if b.ndim != 2 or (b.size and min(b.shape) != 1) or b.size != A.shape[0] and not (
            b.size == 0 and A.size == 0):
        raise fail(f"{where}.b: expected a vector with one entry per row of A ({A.shape[0]}), "
                   f"got an array of shape {b.shape}")
    return {"A": A, "b": b.reshape(-1)}


def _mat_sets(raw: bytes, path: Path, t: Table) -> dict:
    """The sets of an exported .mat file; structs read without squeezing (shapes kept)."""
    from scipy.io import loadmat

    def fail(what: str):
        return t.error("file", f"{path}: {what}")

    _mat_check(raw, fail)
    try:
        data = loadmat(io.BytesIO(raw), variable_names=[*_SINGLE, *_LISTS])
    except Exception as exc:  # noqa: BLE001 -- scipy raises several kinds on a malformed file
        raise fail(f"is not a MATLAB file scipy can read: {excerpt(str(exc), 120)}") from None
    out: dict = {}
    for key in _SINGLE:
        if key in data:
            out[key] = _mat_hs(data[key], key, fail)
    for key in _LISTS:
        if key in data:
            cell = data[key]
            if getattr(cell, "dtype", None) != np.dtype(object) or cell.ndim != 2 or (
                    cell.size and min(cell.shape) != 1) or cell.size > LIMITS["horizon"] + 1:
                raise fail(f"{key}: expected a cell vector of at most {LIMITS['horizon'] + 1} structs")
            out[key] = [_mat_hs(c, f"{key}/{k}", fail) for k, c in enumerate(cell.reshape(-1))]
    return out


# --- the set ---------------------------------------------------------------------------------

def _entry(data: dict, which: str, t: Table):
    m = _SET.match(which)
    if m is None:
        raise t.error("set", "expected S_e_bar, X_F, E/k, X_tightened/k or V_tightened/k; got "
                             f"{excerpt(which, 40)}")
    key = m.group(1) or m.group(2)
    value = data.get(key)
    if m.group(3) is not None:
        k = int(m.group(3))
        if not isinstance(value, list) or k >= len(value):
            raise t.error("set", f"{key} has {len(value) if isinstance(value, list) else 0} entries; "
                                 f"no entry {k}")
        value = value[k]
    if value is None:
        raise t.error("set", f"the file holds no set {which!r} (X_F is absent when it was not proved)")
    return value["A"], value["b"]


def _rows(A_raw, b_raw, n: int, which: str, t: Table) -> tuple[np.ndarray, np.ndarray]:
    """``A`` (m x n) and ``b`` (m) as floats, on the terms of ``{A, b}`` in a design file."""
    if isinstance(A_raw, np.ndarray):
        A = A_raw.reshape(0, n) if A_raw.size == 0 else A_raw
        if A.shape[1] != n:
            raise t.error("set", f"{which}: expected A with {n} columns, got {A.shape[1]}")
    else:
        for i, row in enumerate(A_raw):
            if len(row) != n:
                raise t.error("set", f"{which}: expected A with {n} columns; row {i} has {len(row)} entries")
        A = np.array(A_raw, dtype=float).reshape(len(A_raw), n)
    b = np.array(b_raw, dtype=float).reshape(-1)
    if A.shape[0] != b.shape[0]:
        raise t.error("set", f"{which}: A is {A.shape[0]} x {n} but b has {b.shape[0]} entries")
    if A.shape[0] > LIMITS["rows"]:
        raise t.error("set", f"{which} has {A.shape[0]} rows; the limit is {LIMITS['rows']}")
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(b))) or max(
            np.abs(A).max(initial=0), np.abs(b).max(initial=0)) > _BIG:
        raise t.error("set", f"{which}: expected finite entries with |x| <= {_BIG:.0e}")
    if A.shape[0] and np.any(np.all(A == 0, axis=1)):
        raise t.error("set", f"{which} has an all-zero row")
    return A, b


def read_set_file(t: Table, n: int):
    """``(A, b)`` as float arrays and their exact Fractions, from ``{file, set}``."""
    path = _resolve(t)
    which = t.string("set")
    if _SET.match(which) is None:
        _entry({}, which, t)                 # the message naming the accepted sets
    raw = _read(t, path)
    data = _json_sets(raw, path, t) if path.suffix.lower() == ".json" else _mat_sets(raw, path, t)
    A, b = _rows(*_entry(data, which, t), n, which, t)
    exact_A = tuple(tuple(Fraction(float(x)) for x in row) for row in A)
    exact_b = tuple(Fraction(float(x)) for x in b)
    return A, b, exact_A, exact_b
