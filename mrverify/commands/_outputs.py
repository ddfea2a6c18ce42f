"""Output paths checked before any work starts (exit 2, one line, nothing written).

A command that would only find at the end of a long run that its ``-o`` file or
``--plot`` directory cannot be written checks them first, with these helpers.
They create nothing: a path whose parent directories do not exist yet is
accepted when the nearest existing ancestor is a writable directory (the
atomic writer of :mod:`mrverify.io` creates the rest).
"""

from __future__ import annotations

import os
from pathlib import Path

from mrverify.errors import UsageError

__all__ = ["check_output_dir", "check_output_file"]


def _writable_ancestor(path: Path, start: Path, option: str, expected: str) -> None:
    """The nearest existing ancestor of ``start`` must be a writable, searchable directory."""
    a = start
    while not a.exists() and a != a.parent:
        a = a.parent
    if not a.is_dir():
        raise UsageError(f"{option} {path}: expected {expected}; {a} is an existing file, "
                         "not a directory")
    if not os.access(a, os.W_OK | os.X_OK):
        raise UsageError(f"{option} {path}: expected {expected}; the directory {a} is not "
                         "writable")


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
    if p.is_dir():
        raise UsageError(f"{option} {p}: expected a file path; it is an existing directory")
    _writable_ancestor(p, p.parent, option, "a file path in a writable directory")


def check_output_dir(path: str | os.PathLike | None, option: str) -> None:
    """Raise :class:`~mrverify.errors.UsageError` unless ``path`` can hold new files."""
    if path is None:
        return
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise UsageError(f"{option} {p}: expected a directory; it is an existing file")
    _writable_ancestor(p, p, option, "a writable directory")
