"""Files in and out: atomic output, and bounded input of files that come from someone else.

Output goes to a temporary file in the target's directory, then a rename: a reader never
sees a half-written file, and a failure leaves no partial output behind.

Input from outside (a certificate, the design file it names, a sets file, a counterexample)
is read by :func:`read_regular_file` only: a regular file, at most a limit of bytes, so that
``/dev/zero``, a FIFO, a directory, a symlink to a device or a file of gigabytes never hangs
a reader or exhausts its memory; :func:`json_structure` measures a JSON text's nesting and
size before a parser's recursion can meet it.

Examples
--------
>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> _ = (d / "a.txt").write_bytes(b"hello")
>>> read_regular_file(d / "a.txt", limit=10, what="the note")
b'hello'
>>> try:
...     read_regular_file(d / "a.txt", limit=4, what="the note")
... except FileRefused as exc:
...     print(exc)
is 5 bytes; the limit is 4
>>> try:
...     read_regular_file(d, limit=4, what="the note")
... except OSError as exc:          # FileRefused is an OSError
...     print(exc)
expected a regular file; it is a directory
>>> json_structure(b'{"a": [1, 2, {"b": "[[["}]}')
(3, 6)
"""

from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import re
import stat
import tempfile
from collections.abc import Iterator
from itertools import accumulate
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


# --- bounded input ---------------------------------------------------------------------------
_CHUNK = 1 << 20


class FileRefused(OSError):
    """``path`` is not a regular file, or is larger than the limit.

    A subclass of :class:`OSError`, so an ``except OSError`` around a read catches it;
    ``strerror`` is the reason ("is not a regular file (a FIFO)", "is larger than
    N bytes"), ``filename`` the path, ``what`` what the file was read as.
    """

    def __init__(self, path: str | os.PathLike, what: str, problem: str,
                 code: int = errno.EINVAL) -> None:
        super().__init__(code, problem, os.fsdecode(path) if not isinstance(path, str) else path)
        self.what = what
        self.problem = problem

    def __str__(self) -> str:
        return self.problem

    def __reduce__(self):
        return (type(self), (self.filename, self.what, self.problem, self.errno))


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISDIR, "a directory"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a regular file"


def _require_regular(st: os.stat_result, path, what: str, limit: int) -> None:
    if not stat.S_ISREG(st.st_mode):
        raise FileRefused(path, what, f"expected a regular file; it is {_kind(st.st_mode)}")
    if st.st_size > limit:
        raise FileRefused(path, what, f"is {st.st_size} bytes; the limit is {limit}", errno.EFBIG)


def read_regular_file(path: str | os.PathLike, *, limit: int, what: str = "the file") -> bytes:
    """The bytes of the regular file at ``path``, at most ``limit`` of them.

    Symlinks are followed, and the file they lead to must be regular: a character or
    block device (``/dev/zero``), a FIFO, a socket or a directory is refused without
    reading. The file is opened with ``O_NONBLOCK`` (a FIFO swapped in after the
    check cannot block the open) and checked again on the open descriptor; at most
    ``limit + 1`` bytes are read, so a file that grows meanwhile is still refused.

    Raises
    ------
    FileRefused
        Not a regular file, larger than ``limit`` bytes, or a path the OS cannot take
        (an embedded NUL, a lone surrogate).
    OSError
        The OS's own error: missing, a permission, a symlink loop, ...
    """
    try:
        st = os.stat(path)
    except (ValueError, UnicodeError) as exc:       # embedded NUL, unencodable path
        raise FileRefused(path if isinstance(path, str) else str(path), what,
                          f"is not a usable path ({exc})") from None
    _require_regular(st, path, what, limit)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0) \
        | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_BINARY", 0)
    fd = os.open(path, flags)
    try:
        _require_regular(os.fstat(fd), path, what, limit)
        chunks: list[bytes] = []
        size = 0
        while size <= limit:
            chunk = os.read(fd, min(_CHUNK, limit + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    finally:
        os.close(fd)
    if size > limit:
        raise FileRefused(path, what, f"is more than {limit} bytes; the limit is {limit}", errno.EFBIG)
    return b"".join(chunks)


_NOT_STRUCTURE = bytes(sorted(set(range(256)) - set(b'"[]{},')))
_DEPTH_STEP = [0] * 256
_DEPTH_STEP[ord("[")] = _DEPTH_STEP[ord("{")] = 1
_DEPTH_STEP[ord("]")] = _DEPTH_STEP[ord("}")] = -1
_QUOTED = re.compile(rb'"[^"]*"')


def json_structure(raw: bytes) -> tuple[int, int]:
    """(nesting depth, JSON values) of ``raw`` without parsing it, in linear C-speed passes.

    The strings are removed first (escaped backslashes and quotes, then every quoted
    span), leaving the brackets and commas of the structure; the value count is the
    commas plus the opening brackets (plus one). Exact for valid JSON; for invalid
    text the numbers may be off, and the parser then reports the syntax error.
    """
    t = raw.replace(b"\\\\", b"").replace(b'\\"', b"").translate(None, _NOT_STRUCTURE)
    t = t.replace(b'""', b"")               # strings holding no bracket or comma
    if b'"' in t:
        t = _QUOTED.sub(b"", t)
    values = t.count(b",") + t.count(b"[") + t.count(b"{") + 1
    brackets = t.translate(None, b",")
    depth = max(accumulate(map(_DEPTH_STEP.__getitem__, brackets)), default=0)
    return depth, values
