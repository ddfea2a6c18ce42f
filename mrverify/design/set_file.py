"""A constraint set read from a file that ``mrverify sets --export`` wrote.

In a design file, ``X_d = { file = "sets.json", set = "X_F" }`` (or a ``.mat``
file) reads that H-representation, exactly: every entry is the double stored in
the file, and the exact value of the set is that double as a Fraction (no
decimal rounding in between). ``set`` is ``S_e_bar``, ``X_F``, or ``E/k``,
``X_tightened/k``, ``V_tightened/k`` for the k-th entry of a list. A relative
path is relative to the design file's folder. The rows are refused on the same
terms as ``{A, b}`` in the file (shape, at most ``LIMITS["rows"]`` rows, finite,
within the magnitude limit, no zero row, nonempty).
"""

from __future__ import annotations

import json
import re
from fractions import Fraction
from pathlib import Path

import numpy as np

from mrverify.design.limits import LIMITS
from mrverify.design.reader import Table

__all__ = ["read_set_file"]

_SET = re.compile(r"^(S_e_bar|X_F)$|^(E|X_tightened|V_tightened)/(\d{1,4})$")
SET_FILE_BYTES = 64 * 1024 * 1024


def _resolve(t: Table, name: str) -> Path:
    path = Path(t.string("file"))
    if not path.is_absolute():
        base = Path(t.file).parent if not t.file.startswith("<") else Path.cwd()
        path = base / path
    if path.suffix.lower() not in (".json", ".mat"):
        raise t.error("file", f"expected a .json or .mat file written by mrverify sets --export; got {path.name!r}")
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise t.error("file", f"cannot be read: {exc.strerror or exc}") from None
    if size > SET_FILE_BYTES:
        raise t.error("file", f"is {size} bytes; the limit is {SET_FILE_BYTES}")
    return path


def _entry(data: dict, which: str, t: Table):
    m = _SET.match(which)
    if m is None:
        raise t.error("set", "expected S_e_bar, X_F, E/k, X_tightened/k or V_tightened/k; got "
                             f"{which[:40]!r}")
    key = m.group(1) or m.group(2)
    value = data.get(key)
    if m.group(3) is not None:
        k = int(m.group(3))
        if not isinstance(value, list) or k >= len(value):
            raise t.error("set", f"{key} has {len(value) if isinstance(value, list) else 0} entries; "
                                 f"no entry {k}")
        value = value[k]
    if not isinstance(value, dict) or "A" not in value or "b" not in value:
        raise t.error("set", f"the file holds no set {which!r} (X_F is absent when it was not proved)")
    return value["A"], value["b"]


def _mat(path: Path, t: Table) -> dict:
    """The sets of an exported .mat file; structs read without squeezing (shapes kept)."""
    from scipy.io import loadmat

    try:
        raw = loadmat(path)
    except Exception as exc:  # scipy raises several kinds on a malformed file
        raise t.error("file", f"is not a MATLAB file scipy can read: {str(exc)[:120]}") from None

    def hs(struct) -> dict | None:
        try:
            s = struct[0, 0]
            return {"A": np.asarray(s["A"], dtype=float), "b": np.asarray(s["b"], dtype=float)}
        except (IndexError, KeyError, TypeError, ValueError):
            return None

    out: dict = {}
    for key in ("S_e_bar", "X_F"):
        if key in raw:
            out[key] = hs(raw[key])
    for key in ("E", "X_tightened", "V_tightened"):
        if key in raw and getattr(raw[key], "dtype", None) is np.dtype(object):
            out[key] = [hs(c) for c in raw[key].ravel()]
    return out


def read_set_file(t: Table, n: int):
    """``(A, b)`` as float arrays and their exact Fractions, from ``{file, set}``."""
    path = _resolve(t, "file")
    which = t.string("set")
    if path.suffix.lower() == ".json":
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, ValueError) as exc:
            raise t.error("file", f"is not JSON written by mrverify sets --export: {str(exc)[:120]}") from None
        if not isinstance(data, dict) or data.get("schema") != "mrverify-sets/1":
            raise t.error("file", "expected schema 'mrverify-sets/1' (a file of mrverify sets --export)")
    else:
        data = _mat(path, t)
    A_raw, b_raw = _entry(data, which, t)
    try:
        A = np.array(A_raw, dtype=float)
        b = np.array(b_raw, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        A = b = None
    if A is not None and A.size == 0:
        A = A.reshape(0, n)
    if A is None or A.ndim != 2 or A.shape[1] != n:
        raise t.error("set", f"{which}: expected A with {n} columns and b with one entry per row")
    if A.shape[0] != b.shape[0]:
        raise t.error("set", f"{which}: A is {A.shape[0]} x {n} but b has {b.shape[0]} entries")
    if A.shape[0] > LIMITS["rows"]:
        raise t.error("set", f"{which} has {A.shape[0]} rows; the limit is {LIMITS['rows']}")
    big = float(LIMITS["magnitude"])
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(b))) or max(
            np.abs(A).max(initial=0), np.abs(b).max(initial=0)) > big:
        raise t.error("set", f"{which}: expected finite entries with |x| <= {big:.0e}")
    if A.shape[0] and np.any(np.all(A == 0, axis=1)):
        raise t.error("set", f"{which} has an all-zero row")
    exact_A = tuple(tuple(Fraction(float(x)) for x in row) for row in A)
    exact_b = tuple(Fraction(float(x)) for x in b)
    return A, b, exact_A, exact_b
