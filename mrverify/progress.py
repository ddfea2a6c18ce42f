"""Progress reporting for long runs: a bar on a terminal, log lines elsewhere."""

from __future__ import annotations

import logging
import sys
import time


class Progress:
    """``progress(done, total)`` callback.

    On a terminal it redraws one line on stderr; otherwise (CI, pipes) it logs
    at most every 10 %, so logs stay short.
    """

    def __init__(self, label: str, *, logger: logging.Logger, stream=None) -> None:
        self.label = label
        self.logger = logger
        self.stream = sys.stderr if stream is None else stream
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.start = time.perf_counter()
        self._last_decile = -1

    def __call__(self, done: int, total: int) -> None:
        frac = done / total if total else 1.0
        if self.tty and self.logger.isEnabledFor(logging.INFO):
            width = 30
            filled = int(round(width * frac))
            self.stream.write(f"\r{self.label} [{'#' * filled}{'.' * (width - filled)}] "
                              f"{100 * frac:5.1f}% {time.perf_counter() - self.start:6.1f}s")
            if done >= total:
                self.stream.write("\n")
            self.stream.flush()
            return
        decile = int(frac * 10)
        if decile > self._last_decile:
            self._last_decile = decile
            self.logger.info("%s: %3d%% (%.1f s)", self.label, 10 * decile,
                             time.perf_counter() - self.start)
