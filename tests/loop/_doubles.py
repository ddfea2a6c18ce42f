"""Test doubles for the closed loop: planners with known behaviour, design variants."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mrverify.control.planner.protocol import PlanResult
from mrverify.design import load_design, load_design_bytes

SEGWAY = Path(__file__).resolve().parents[2] / "examples" / "segway"
EX1_TEXT = (SEGWAY / "example1.toml").read_text()
EX2_TEXT = (SEGWAY / "example2.toml").read_text()


def example(name: str = "example1.toml"):
    return load_design(SEGWAY / name)


def variant(text: str = EX1_TEXT, *replacements: tuple[str, str]):
    """A design from ``text`` with lines replaced (each old string must occur)."""
    for old, new in replacements:
        assert old in text, old
        text = text.replace(old, new)
    return load_design_bytes(text.encode(), "<test variant>")


class FixedPlanner:
    """Returns a fixed v (or ``v_of(k)`` on call k) and x_bar = x (+ ``offset``); records calls."""

    def __init__(self, period: float, v, *, offset=None, status: str = "optimal", ok: bool = True,
                 note: str = ""):
        self.period = period
        self.v = v
        self.offset = offset
        self.status, self.ok, self.note = status, ok, note
        self.calls: list[tuple[float, np.ndarray]] = []

    def plan(self, x, t):
        k = len(self.calls)
        self.calls.append((t, np.array(x)))
        v = np.atleast_1d(np.asarray(self.v(k) if callable(self.v) else self.v, dtype=float))
        xbar = np.array(x, dtype=float) + (0.0 if self.offset is None else self.offset)
        return PlanResult(v=v, xbar=xbar, status=self.status, ok=self.ok, solve_time=1e-4,
                          wall_time=2e-4, note=self.note)


class ProtocolOnly:
    """Wraps a low level so that only the ``LowLevel.solve`` protocol is visible."""

    def __init__(self, inner):
        self.inner = inner
        self.calls = 0

    def solve(self, x, xbar, v):
        self.calls += 1
        return self.inner.solve(x, xbar, v)
