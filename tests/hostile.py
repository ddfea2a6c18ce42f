"""Running the CLI against hostile input files, for the tests of every reader of such files.

A refused file must be refused within :data:`REFUSAL_SECONDS` and :data:`MEMORY` bytes of
address space, with no traceback: :func:`run_cli` runs ``python -m mrverify.cli`` in a
subprocess under that memory limit, :func:`run_main` runs ``main`` in this process under a
wall-clock alarm. :func:`run_forked` runs ``mrverify ARGV`` in a child process forked from
an interpreter started once under the same limit (``tests/cli_driver.py``): a real process
with its own exit status, descriptors and memory limit, without each case paying the
interpreter's start-up and imports (its seconds still count them: they are added).
"""

from __future__ import annotations

import atexit
import json
import locale
import os
import resource
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from mrverify.cli import main

#: Seconds within which a refused file must be refused (a loaded 2-core machine; the
#: process's own start-up, imports included, is most of it).
REFUSAL_SECONDS = float(os.environ.get("MRVERIFY_REFUSAL_SECONDS", "10"))
#: Address space of a hostile-input run.
MEMORY = 1 << 30


def limit_memory() -> None:  # pragma: no cover - runs in the child
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY, MEMORY))


#: The environment of a hostile-input run (one BLAS thread: nothing runs beside the reader).
ENV = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def run_cli(argv: list[str], cwd: Path, timeout: float) -> tuple[subprocess.CompletedProcess, float]:
    """``mrverify ARGV`` in a subprocess under :data:`MEMORY`; (the process, its seconds)."""
    env = ENV
    start = time.monotonic()
    proc = subprocess.run([sys.executable, "-m", "mrverify.cli", *argv], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=timeout, preexec_fn=limit_memory,
                          stdin=subprocess.DEVNULL)
    return proc, time.monotonic() - start


class Overrun(Exception):
    """``main`` was still running when its alarm rang."""


def run_main(argv: list[str], capsys, seconds: float) -> tuple[int, str, str, float]:
    """``main(argv)`` in this process, interrupted after ``seconds`` (SIGALRM)."""
    def alarm(signum, frame):
        raise Overrun(f"still running after {seconds} s")

    previous = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    start = time.monotonic()
    try:
        code = main(argv)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    out = capsys.readouterr()
    return code, out.out, out.err, time.monotonic() - start


class _Driver:
    """One ``tests/cli_driver.py`` process: it has imported ``mrverify.cli`` and ``modules``."""

    def __init__(self, modules: tuple[str, ...]) -> None:
        self.dir = tempfile.TemporaryDirectory(prefix="mrverify-cli-driver-")
        req_r, self.req = os.pipe()
        self.ans, ans_w = os.pipe()
        self.log = open(Path(self.dir.name) / "driver.err", "w+b")  # noqa: SIM115 (closed in close)
        start = time.monotonic()
        self.proc = subprocess.Popen(
            [sys.executable, str(Path(__file__).with_name("cli_driver.py")), str(req_r), str(ans_w),
             *modules], env=ENV, cwd=Path(__file__).resolve().parents[1], stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL, stderr=self.log, pass_fds=(req_r, ans_w),
            preexec_fn=limit_memory)
        os.close(req_r)
        os.close(ans_w)
        self.requests = os.fdopen(self.req, "w", encoding="utf-8")
        self.answers = os.fdopen(self.ans, "r", encoding="utf-8")
        if self.answers.readline() != "ready\n":
            self.proc.wait(timeout=60)
            self.log.seek(0)
            raise RuntimeError(f"the CLI driver did not start: {self.log.read().decode()[-2000:]}")
        #: Seconds from starting the interpreter to its imports done (a process's start-up).
        self.startup = time.monotonic() - start
        self.count = 0

    def run(self, argv: list[str], cwd: Path, timeout: float) -> tuple[subprocess.CompletedProcess, float]:
        self.count += 1
        out = Path(self.dir.name) / f"{self.count}.out"
        err = Path(self.dir.name) / f"{self.count}.err"
        out.write_bytes(b"")
        err.write_bytes(b"")
        self.requests.write(json.dumps({"argv": [str(a) for a in argv], "cwd": str(cwd),
                                        "stdout": str(out), "stderr": str(err),
                                        "timeout": timeout}) + "\n")
        self.requests.flush()
        line = self.answers.readline()
        if not line:
            self.log.seek(0)
            raise RuntimeError(f"the CLI driver ended: {self.log.read().decode()[-2000:]}")
        answer = json.loads(line)
        stdout, stderr = _text(out.read_bytes()), _text(err.read_bytes())
        out.unlink()
        err.unlink()
        if answer["timed_out"]:
            raise subprocess.TimeoutExpired(["mrverify", *argv], timeout, stdout, stderr)
        proc = subprocess.CompletedProcess(["mrverify", *argv], answer["returncode"], stdout, stderr)
        return proc, self.startup + answer["seconds"]

    def close(self) -> None:
        self.requests.close()
        try:
            self.proc.wait(timeout=30)
        except subprocess.TimeoutExpired:  # pragma: no cover - the driver only waits on REQ
            self.proc.kill()
            self.proc.wait()
        self.answers.close()
        self.log.close()
        self.dir.cleanup()


def _text(raw: bytes) -> str:
    """Bytes read back as ``subprocess.run(..., text=True)`` decodes a child's output."""
    return raw.decode(locale.getpreferredencoding(False)).replace("\r\n", "\n").replace("\r", "\n")


_DRIVERS: dict[tuple[str, ...], _Driver] = {}


@atexit.register
def _close_drivers() -> None:
    while _DRIVERS:
        _DRIVERS.popitem()[1].close()


def run_forked(argv: list[str], cwd: Path, timeout: float,
               modules: tuple[str, ...] = ()) -> tuple[subprocess.CompletedProcess, float]:
    """``mrverify ARGV`` in a process forked from a driver that imported ``modules``.

    As :func:`run_cli`: the process (exit status, stdout, stderr; ``stdin`` is ``/dev/null``)
    under :data:`MEMORY` and :data:`ENV`, killed at ``timeout`` (``subprocess.TimeoutExpired``),
    and its seconds, which include the driver's start-up (interpreter and imports), so they
    are never less than a separate process would take for the same imports.
    """
    driver = _DRIVERS.get(modules)
    if driver is None or driver.proc.poll() is not None:
        driver = _DRIVERS[modules] = _Driver(modules)
    return driver.run(argv, cwd, timeout)
