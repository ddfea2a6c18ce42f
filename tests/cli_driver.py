"""Run ``mrverify`` command lines, each in a child process forked from one started interpreter.

Started by :func:`tests.hostile.run_forked` as ``python cli_driver.py REQ ANS MODULE...``
under the same memory limit, environment and ``stdin`` as :func:`tests.hostile.run_cli`.
The driver imports ``mrverify.cli`` and the MODULEs (the modules of the commands it will
run) once, then reads one request a line (JSON) from file descriptor REQ. For each it forks:
the child points descriptors 0, 1 and 2 at ``/dev/null`` and the request's two output files,
changes to the request's directory, sets ``sys.argv`` and calls the console script's entry
point :func:`mrverify.cli.entry` at the top level of this script, as ``python -m
mrverify.cli`` does, so the interpreter's own exit (``SystemExit``, the traceback of an
uncaught exception, ``atexit``, flushing the streams) makes the exit status. Every child
starts from the state the imports left; no request runs in the driver itself, which only
waits for the child, kills it at the request's timeout and answers one line (JSON) on
file descriptor ANS: the wait status as ``subprocess`` reports it, the seconds from fork to
exit, whether the timeout killed it.
"""

from __future__ import annotations

import importlib
import json
import os
import select
import signal
import sys
import time


def _wait(pid: int, timeout: float) -> tuple[int, bool]:
    """``(returncode as subprocess gives it, killed at the timeout)`` of the child ``pid``."""
    fd = os.pidfd_open(pid)
    try:
        ready, _, _ = select.select([fd], [], [], timeout)
    finally:
        os.close(fd)
    if not ready:
        os.kill(pid, signal.SIGKILL)
    _, status = os.waitpid(pid, 0)
    return os.waitstatus_to_exitcode(status), not ready


def serve(req_fd: int, ans_fd: int) -> dict | None:
    """Answer requests until REQ closes (returns None); in a child, return its request."""
    requests = os.fdopen(req_fd, "r", encoding="utf-8")
    answers = os.fdopen(ans_fd, "w", encoding="utf-8")
    answers.write("ready\n")
    answers.flush()
    for line in requests:
        request = json.loads(line)
        sys.stdout.flush()
        sys.stderr.flush()
        start = time.monotonic()
        pid = os.fork()
        if pid == 0:
            requests.close()
            answers.close()
            return request
        code, killed = _wait(pid, request["timeout"])
        answers.write(json.dumps({"returncode": code, "seconds": time.monotonic() - start,
                                  "timed_out": killed}) + "\n")
        answers.flush()
    return None


def enter_child(request: dict) -> None:
    """Give the child the descriptors, directory and ``argv`` of a fresh ``mrverify`` process."""
    for fd, path, flags in ((0, os.devnull, os.O_RDONLY),
                            (1, request["stdout"], os.O_WRONLY | os.O_TRUNC),
                            (2, request["stderr"], os.O_WRONLY | os.O_TRUNC)):
        opened = os.open(path, flags)
        os.dup2(opened, fd)
        os.close(opened)
    os.chdir(request["cwd"])
    sys.argv = [sys.modules["mrverify.cli"].__file__, *request["argv"]]


if __name__ == "__main__":
    sys.path[0] = os.getcwd()      # as ``python -m`` has it, not this folder (tests/control, ...)
    import mrverify.cli

    for module in sys.argv[3:]:
        importlib.import_module(module)
    child = serve(int(sys.argv[1]), int(sys.argv[2]))
    if child is None:
        sys.exit(0)
    enter_child(child)
    mrverify.cli.entry()
