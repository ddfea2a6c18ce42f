"""Running the CLI against hostile input files, for the tests of every reader of such files.

A refused file must be refused within :data:`REFUSAL_SECONDS` and :data:`MEMORY` bytes of
address space, with no traceback: :func:`run_cli` runs ``python -m mrverify.cli`` in a
subprocess under that memory limit, :func:`run_main` runs ``main`` in this process under a
wall-clock alarm.
"""

from __future__ import annotations

import os
import resource
import signal
import subprocess
import sys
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


def run_cli(argv: list[str], cwd: Path, timeout: float) -> tuple[subprocess.CompletedProcess, float]:
    """``mrverify ARGV`` in a subprocess under :data:`MEMORY`; (the process, its seconds)."""
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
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
