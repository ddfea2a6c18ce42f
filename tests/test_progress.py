"""Progress: one line updated in place with an ETA on a terminal; deciles in the log elsewhere."""

from __future__ import annotations

import io
import logging

import pytest

from mrverify.progress import Progress, format_eta


class Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def _clock(times):
    it = iter(times)
    return lambda: next(it)


def test_terminal_line_updates_in_place_with_eta():
    log = logging.getLogger("mrverify.test.progress")
    log.setLevel(logging.INFO)
    out = Tty()
    p = Progress("sim", logger=log, stream=out, clock=_clock([0.0, 1.0, 2.0, 4.0]))
    p(1, 4)
    p(2, 4)
    p(4, 4)
    text = out.getvalue()
    assert text.count("\n") == 1 and text.endswith("\n")        # one line, ended once
    frames = text.rstrip("\n").split("\r")[1:]
    assert [f.split("ETA ")[1].strip() for f in frames] == ["3.0 s", "2.0 s", "0.0 s"]
    assert "elapsed 4.0 s" in frames[-1] and "100.0%" in frames[-1]


def test_off_terminal_logs_each_decile_once(caplog):
    log = logging.getLogger("mrverify.test.progress2")
    now = [0.0]
    p = Progress("sim", logger=log, stream=io.StringIO(), clock=lambda: now[0])
    with caplog.at_level(logging.INFO, logger="mrverify.test.progress2"):
        for done in range(1, 101):
            now[0] = float(done)             # one second per step
            p(done, 100)
    msgs = [r.getMessage() for r in caplog.records]
    assert len(msgs) == 11                         # the first call, then 10 %, 20 %, ..., 100 %
    assert "  1.0%" in msgs[0] and " 10.0%" in msgs[1] and "100.0%" in msgs[-1]
    assert msgs[1].endswith("elapsed 10.0 s, ETA 1 min 30 s")


def test_quiet_logger_silences_the_bar():
    log = logging.getLogger("mrverify.test.progress3")
    log.setLevel(logging.WARNING)
    out = Tty()
    Progress("sim", logger=log, stream=out, clock=_clock([0.0, 1.0]))(1, 2)
    assert out.getvalue() == ""


@pytest.mark.parametrize("seconds,text", [(0.04, "0.0 s"), (59.9, "59.9 s"), (60.0, "1 min 00 s"),
                                          (3725.0, "62 min 05 s"), (-1.0, "?"),
                                          (float("inf"), "?")])
def test_format_eta(seconds, text):
    assert format_eta(seconds) == text
