"""Output paths checked before any work starts (exit 2, one line, nothing written).

A command that would only find at the end of a long run that its ``-o`` file or
``--plot`` directory cannot be written checks them first, with these helpers.
They create nothing: a path whose parent directories do not exist yet is
accepted when the nearest existing ancestor is a writable directory (the
atomic writer of :mod:`mrverify.io` creates the rest).
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from pathlib import Path

from mrverify.errors import UsageError

__all__ = ["check_output_dir", "check_output_file"]


def _writable_ancestor(path: Path, start: Path, option: str, expected: str) -> None:
    """The nearest existing ancestor of ``start`` must be a directory in which a file can be
    created: tried, with a temporary file removed at once (``os.access`` says yes to root on
    ``/proc`` or a read-only file system, where the atomic writer then fails)."""
    a = start
    while not os.path.lexists(a) and a != a.parent:
        a = a.parent
    if not a.is_dir():
        raise UsageError(f"{option} {path}: expected {expected}; {a} is an existing file, "
                         "not a directory")
    if not os.access(a, os.W_OK | os.X_OK):
        raise UsageError(f"{option} {path}: expected {expected}; the directory {a} is not "
                         "writable")
    try:
        fd, probe = tempfile.mkstemp(prefix=".mrverify-probe-", suffix=".tmp", dir=a)
    except OSError as exc:
        raise UsageError(f"{option} {path}: expected {expected}; no file can be created in "
                         f"{a} ({exc.strerror or exc})") from None
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(probe)


def check_output_file(path: str | os.PathLike | None, option: str) -> None:
    """Raise :class:`~mrverify.errors.UsageError` unless ``path`` can be written as a file.

    Examples
    --------
    >>> check_output_file(None, "-o")  # no output asked for
    >>> import tempfile
    >>> check_output_file(tempfile.mkdtemp(), "-o")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    mrverify.errors.UsageError: -o /tmp/...: expected a file path; it is an existing directory
    """
    if path is None:
        return
    p = Path(path)
    if not str(path) or str(path).endswith(("/", os.sep)):
        raise UsageError(f"{option} {str(path)!r}: expected a file path")
    if p.is_dir():
        raise UsageError(f"{option} {p}: expected a file path; it is an existing directory")
    if os.path.lexists(p):
        try:
            mode = os.stat(p).st_mode
        except OSError as exc:       # a dangling or looping symlink
            raise UsageError(f"{option} {p}: expected a file path; it cannot be replaced "
                             f"({exc.strerror or exc})") from None
        if not stat.S_ISREG(mode):   # the atomic writer would rename a file over a device or FIFO
            raise UsageError(f"{option} {p}: expected a regular file path; it is an existing "
                             f"{_kind(mode)}")
    _writable_ancestor(p, p.parent, option, "a file path in a writable directory")


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISFIFO, "FIFO"), (stat.S_ISCHR, "character device"),
                       (stat.S_ISBLK, "block device"), (stat.S_ISSOCK, "socket")):
        if test(mode):
            return name
    return "file that is not a regular file"


def check_output_dir(path: str | os.PathLike | None, option: str) -> None:
    """Raise :class:`~mrverify.errors.UsageError` unless ``path`` can hold new files."""
    if path is None:
        return
    p = Path(path)
    if not str(path):
        raise UsageError(f"{option} '': expected a directory")
    if os.path.lexists(p) and not p.is_dir():
        raise UsageError(f"{option} {p}: expected a directory; it is an existing file")
    _writable_ancestor(p, p, option, "a writable directory")
