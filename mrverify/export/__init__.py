"""Export a verified certificate as code for deployment: C99 (default) or one numpy module.

``mrverify export CERT -o DIR`` (:func:`export_certificate`) writes, for a certificate the
independent checker verifies with ``theorem_1`` proved (:mod:`mrverify.export.certified`):

* ``--lang c``: ``mrverify_cert.h`` (every constant and function documented) and
  ``mrverify_cert.c`` (:mod:`mrverify.export.c_lang`), libc and libm only;
* ``--lang python``: ``mrverify_cert.py`` (:mod:`mrverify.export.py_lang`), numpy only.

Both hold the certified data (hex literals, bit for bit), the certificate's and the design's
SHA-256, the plan monitor of ``mrverify/runtime/MONITOR.md`` over the row table of
:func:`mrverify.runtime.data.monitor_table`, the certified shifted-plan fallback and the
one-input closed-form CLF-CBF QP. The planner's QP itself is not exported: any solver on the
target may propose plans (the monitor decides); generate one with an embedded QP code generator.

The output directory is written atomically: the files are written into a temporary directory
next to it, which is then renamed onto it; on any error nothing is left behind.
"""

from __future__ import annotations

import contextlib
import logging
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

from mrverify.errors import BadInput

__all__ = ["FILES", "ExportResult", "export_certificate", "check_export_dir"]

logger = logging.getLogger(__name__)

#: The files each language writes.
FILES = {"c": ("mrverify_cert.h", "mrverify_cert.c"), "python": ("mrverify_cert.py",)}
_OURS = frozenset(f for names in FILES.values() for f in names)


@dataclass(frozen=True)
class ExportResult:
    """What :func:`export_certificate` wrote."""

    directory: Path
    files: tuple[Path, ...]
    certificate_sha256: str
    design_sha256: str
    rows: int


def check_export_dir(out: str | Path) -> Path:
    """``out`` as a directory the export may (re)place: absent, empty, or holding only files an
    earlier export wrote. Raises :class:`~mrverify.errors.BadInput` otherwise (before any work).
    """
    out = Path(out)
    if os.path.lexists(out):
        if not out.is_dir() or out.is_symlink():
            raise BadInput(f"-o {out}: expected a directory; it is an existing file")
        others = sorted(p.name for p in out.iterdir() if p.name not in _OURS)
        if others:
            raise BadInput(f"-o {out}: the directory holds other files ({', '.join(others[:3])}"
                           f"{', ...' if len(others) > 3 else ''}); the export replaces the whole "
                           "directory, so it must be new, empty or an earlier export")
    parent = out.absolute().parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not os.access(parent, os.W_OK | os.X_OK):
        raise BadInput(f"-o {out}: the directory {parent} is not writable")
    return out


def _place(tmp: Path, out: Path) -> None:
    """Rename the finished ``tmp`` onto ``out`` (an old export is swapped out, then removed)."""
    if not os.path.lexists(out) or not any(out.iterdir()):
        if out.is_dir():
            out.rmdir()
        os.rename(tmp, out)
        return
    old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old.", dir=out.parent))
    os.rename(out, old / out.name)
    try:
        os.rename(tmp, out)
    except OSError:
        os.rename(old / out.name, out)
        raise
    finally:
        shutil.rmtree(old, ignore_errors=True)


def export_certificate(certificate: str | Path, out: str | Path, *, lang: str = "c",
                       design: str | Path | None = None) -> ExportResult:
    """Verify ``certificate`` and write its export into the directory ``out``.

    Parameters
    ----------
    certificate : path
    out : path
        The directory to write (new, empty, or an earlier export: replaced as a whole).
    lang : {"c", "python"}
    design : path, optional
        The design file (default: the path the certificate records).

    Raises
    ------
    BadInput
        The certificate is not verified with theorem_1 proved, ``out`` is not usable, or
        ``lang`` is not one of the languages.

    Examples
    --------
    >>> import tempfile, pathlib, mrverify
    >>> root = pathlib.Path(mrverify.__file__).parents[1]
    >>> r = export_certificate(root / "certificates" / "scalar-floor.json",
    ...                        pathlib.Path(tempfile.mkdtemp()) / "c")
    >>> sorted(p.name for p in r.files), r.rows
    (['mrverify_cert.c', 'mrverify_cert.h'], 35)
    """
    from mrverify import __version__
    from mrverify.export.certified import load_for_export

    if lang not in FILES:
        raise BadInput(f"--lang: expected one of {', '.join(FILES)}, got {lang!r}")
    out = check_export_dir(out)
    inp = load_for_export(certificate, design)
    if lang == "c":
        from mrverify.export.c_lang import c_header, c_source

        texts = {"mrverify_cert.h": c_header(inp, __version__), "mrverify_cert.c": c_source(inp)}
    else:
        from mrverify.export.py_lang import python_module

        texts = {"mrverify_cert.py": python_module(inp, __version__)}
    parent = out.absolute().parent
    parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".tmp", dir=parent))
    try:
        for name, text in texts.items():
            with open(tmp / name, "w", encoding="utf-8") as fh:
                fh.write(text)
                fh.flush()
                os.fsync(fh.fileno())
        os.chmod(tmp, 0o755)
        _place(tmp, out)
    except BaseException:
        with contextlib.suppress(OSError):
            shutil.rmtree(tmp)
        raise
    files = tuple(out / name for name in texts)
    logger.info("wrote %s (%s)", out, ", ".join(texts))
    return ExportResult(out, files, inp.table.certificate_sha256, inp.table.design_sha256,
                        len(inp.table.rows))
