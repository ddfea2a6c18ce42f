"""The published-code reference data copied into ``tests/data/published-code``.

Every file is listed, with its origin and what it holds, in ``MANIFEST.json``;
the suite needs nothing outside the repository.
"""

from __future__ import annotations

import functools
import json
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
PUBLISHED = HERE / "published-code"
MANIFEST = HERE / "MANIFEST.json"


@functools.cache
def manifest() -> dict:
    """``MANIFEST.json``: ``{"files": {relative path: {"origin", "what", "sha256", ...}}}``."""
    return json.loads(MANIFEST.read_text(encoding="utf-8"))


def path(name: str) -> Path:
    """The stored file for ``name`` (e.g. ``"storedData/xcl_dt_mpc_0.5_lowLevelUsed_1"``).

    ``name`` is the original file's path under ``published-code/`` with or
    without ``.txt``; a file stored gzipped is found under ``.txt.gz``.
    """
    stem = name[:-4] if name.endswith(".txt") else name
    for rel in (f"{stem}.txt", f"{stem}.txt.gz"):
        if rel in manifest()["files"]:
            return PUBLISHED / rel
    raise KeyError(f"{name!r} is not in {MANIFEST} (copy it there with its origin)")


@functools.cache
def _load(name: str) -> np.ndarray:
    a = np.atleast_1d(np.loadtxt(path(name)))
    a.flags.writeable = False
    return a


def load(name: str) -> np.ndarray:
    """One published-code matrix as a read-only float array (at least 1-d)."""
    return _load(name)


def parameter(period: float, name: str) -> np.ndarray:
    """A matrix of ``parameter_dt_mpc_<period>/`` (``period`` 0.5 or 0.1)."""
    return load(f"parameter_dt_mpc_{period}/{name}")


def stored(name: str) -> np.ndarray:
    """A stored closed-loop signal of ``storedData/`` (one row per signal, one column per 1 ms)."""
    return load(f"storedData/{name}")
