"""mrverify.timing: the one whole-multiple-of-the-period check and its one tolerance."""

from __future__ import annotations

import math

import pytest

from mrverify.errors import BadInput
from mrverify.timing import TIME_RTOL, ceil_steps, same_time, whole_steps


@pytest.mark.parametrize("period,base,want", [
    (0.05, 0.001, 50), (1 / 20, 0.001, 50), (0.5, 0.001, 500), (0.1, 0.1, 1),
    (0.3, 0.1, 3),                  # 2.9999999999999996: within the tolerance
    (0.001 * (1 + 0.5 * TIME_RTOL), 0.001, 1),
])
def test_whole_steps(period, base, want):
    assert whole_steps(period, base) == want


@pytest.mark.parametrize("period,base,match", [
    (1 / 3, 0.001, r"period 0.333333 s: expected a positive whole multiple of the low-level "
                   r"period 0.001 s \(ratio 333.333\)"),
    (0.0005, 0.001, r"ratio 0.5"),
    (0.0015, 0.001, r"ratio 1.5"),
    (0.001 * (1 + 10 * TIME_RTOL), 0.001, "whole multiple"),
    (0.0, 0.001, "positive finite"),
    (-0.1, 0.001, "positive finite"),
    (math.inf, 0.001, "positive finite"),
    (math.nan, 0.001, "positive finite"),
    (0.1, 0.0, "positive finite"),
])
def test_whole_steps_rejects(period, base, match):
    with pytest.raises(BadInput, match=match):
        whole_steps(period, base)


@pytest.mark.parametrize("t,base,want", [(0.0, 0.1, 0), (0.5, 0.1, 5), (0.55, 0.1, 6),
                                         (0.3, 0.1, 3), (0.30001, 0.1, 4)])
def test_ceil_steps(t, base, want):
    assert ceil_steps(t, base) == want


def test_same_time():
    assert same_time(10 * 0.1, 1.0) and not same_time(1.0, 1.0 + 1e-6)
