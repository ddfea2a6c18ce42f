"""Progress of long runs: one line updated in place on a terminal, short log lines elsewhere.

Hand-written rather than tqdm or rich on purpose: it is one small class, it adds
no dependency to the core install, and off a terminal (CI, pipes, log files) it
goes through the package's logger at most every 10 % instead of writing
carriage returns into the log. Both forms show the elapsed time and an ETA.
"""

from __future__ import annotations

import logging
import sys
import time
from collections.abc import Callable

__all__ = ["Progress", "format_eta"]


def format_eta(seconds: float) -> str:
    """``"12.3 s"``, ``"4 min 05 s"`` or ``"?"`` (not yet known).

    Examples
    --------
    >>> format_eta(3.21), format_eta(245.0), format_eta(float("nan"))
    ('3.2 s', '4 min 05 s', '?')
    """
    if not seconds == seconds or seconds < 0 or seconds == float("inf"):
        return "?"
    if seconds < 60:
        return f"{seconds:.1f} s"
    m, s = divmod(int(round(seconds)), 60)
    return f"{m} min {s:02d} s"


class Progress:
    """``progress(done, total)`` callback.

    On a terminal it redraws one line on ``stream`` (stderr by default); otherwise
    it logs at most every 10 %. The ETA assumes the remaining work goes at the
    mean rate so far.

    Parameters
    ----------
    label : str
    logger : logging.Logger
        Where the non-terminal form goes (and whose level silences the bar: ``-q``).
    stream : file-like, optional
    clock : callable, optional
        Seconds, monotonic (``time.perf_counter``); for tests.

    Examples
    --------
    >>> import io, logging
    >>> t = iter([0.0, 2.0, 4.0])
    >>> p = Progress("run", logger=logging.getLogger("x"), stream=io.StringIO(), clock=lambda: next(t))
    >>> p.line(1, 4)
    'run [#######.....................]  25.0%  elapsed 2.0 s, ETA 6.0 s'
    """

    WIDTH = 28

    def __init__(self, label: str, *, logger: logging.Logger, stream=None,
                 clock: Callable[[], float] = time.perf_counter) -> None:
        self.label = label
        self.logger = logger
        self.stream = sys.stderr if stream is None else stream
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.clock = clock
        self.start = clock()
        self._last_decile = -1
        self._width = 0

    def line(self, done: int, total: int) -> str:
        """The progress line for ``done`` of ``total``."""
        frac = min(1.0, done / total) if total else 1.0
        elapsed = self.clock() - self.start
        eta = elapsed * (1.0 - frac) / frac if frac > 0 else float("nan")
        filled = int(round(self.WIDTH * frac))
        return (f"{self.label} [{'#' * filled}{'.' * (self.WIDTH - filled)}] {100 * frac:5.1f}%"
                f"  elapsed {format_eta(elapsed)}, ETA {format_eta(eta)}")

    def __call__(self, done: int, total: int) -> None:
        if not self.logger.isEnabledFor(logging.INFO):
            return
        frac = done / total if total else 1.0
        if self.tty:
            text = self.line(done, total)
            self.stream.write("\r" + text + " " * max(0, self._width - len(text)))
            self._width = len(text)
            if done >= total:
                self.stream.write("\n")
            self.stream.flush()
            return
        decile = int(frac * 10)
        if decile > self._last_decile:
            self._last_decile = decile
            self.logger.info("%s", self.line(done, total))
