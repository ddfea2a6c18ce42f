"""Atomic file output: a temporary file in the target's directory, then rename.

A reader never sees a half-written file, and a failure leaves no partial
output behind.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any


@contextlib.contextmanager
def atomic_open(path: str | Path, mode: str = "w", **kwargs) -> Iterator[IO]:
    """Open a temporary file next to ``path``; rename it onto ``path`` on success.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> target = pathlib.Path(tempfile.mkdtemp()) / "out.txt"
    >>> with atomic_open(target) as fh:
    ...     _ = fh.write("done")
    >>> target.read_text()
    'done'
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, mode, **kwargs) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, _mode_for(path))
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def _mode_for(path: Path) -> int:
    """Keep an existing file's mode; a new file gets 0o666 minus the umask (mkstemp uses 0o600)."""
    try:
        return path.stat().st_mode & 0o777
    except FileNotFoundError:
        mask = os.umask(0)
        os.umask(mask)
        return 0o666 & ~mask


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    with atomic_open(path, "w", encoding="utf-8") as fh:
        fh.write(text)


def json_float(x: float) -> float | str:
    """``x``, or ``"inf"``/``"-inf"``/``"nan"`` when it is not finite (JSON has no infinities).

    Examples
    --------
    >>> json_float(1.5), json_float(float("-inf")), json_float(float("nan"))
    (1.5, '-inf', 'nan')
    """
    x = float(x)
    return x if math.isfinite(x) else ("inf" if x > 0 else "-inf" if x < 0 else "nan")


def _strict(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _strict(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_strict(v) for v in value]
    if isinstance(value, float):   # numpy float64 is a float subclass
        return json_float(value)
    return value


def json_text(value: Any, *, indent: int | None = 2) -> str:
    """Strict JSON text of ``value`` with a final newline: non-finite floats become strings.

    Python's ``json`` writes ``Infinity`` and ``NaN`` by default, which no JSON parser
    outside Python accepts; every JSON file mrverify writes goes through here.

    Examples
    --------
    >>> json_text({"margin": float("-inf"), "t": [0.5]}, indent=None)
    '{"margin": "-inf", "t": [0.5]}\\n'
    """
    return json.dumps(_strict(value), indent=indent, allow_nan=False) + "\n"
