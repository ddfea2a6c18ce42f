"""The batched prefilter of the set checks never hides an event the per-point check gives."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mrverify.design.schema import HalfSpaces
from mrverify.loop.hybrid import _clearly_inside, _outside

_ROWS = HalfSpaces(np.array([[1.0, 0.0], [-1.0, 0.0], [0.3, 0.7], [0.0, -2.0]]),
                   np.array([0.78, 0.78, 1.5, 4.0]))
_NAMES = ("theta", "omega")


def _near_facets(draw_scale):
    """Points on, just inside and just outside each facet, and far away."""
    pts = []
    for a, b in zip(_ROWS.A, _ROWS.b, strict=True):
        foot = a * b / float(a @ a)
        for off in (0.0, 1e-9, -1e-9, 1e-12, -1e-12, 1e-7, -1e-7, draw_scale):
            pts.append(foot - off * a / np.linalg.norm(a))
    return np.array(pts)


@settings(max_examples=60, deadline=None)
@given(st.floats(-10.0, 10.0), st.floats(-10.0, 10.0), st.floats(1e-15, 1e3))
def test_clearly_inside_implies_no_event(x, y, scale):
    pts = np.vstack([_near_facets(scale), [[x, y]], [[x * 1e-8, y]], [[math.inf, 0.0]],
                     [[math.nan, 0.0]], [[1e305, 1e305]]])
    clear = _clearly_inside(_ROWS, pts)
    for p, c in zip(pts, clear, strict=True):
        if c:
            assert _outside(_ROWS, _NAMES, p) is None, p


def test_the_prefilter_passes_most_points_inside():
    rng = np.random.default_rng(0)
    pts = rng.uniform(-0.5, 0.5, size=(200, 2))
    assert _clearly_inside(_ROWS, pts).all()
    outside = np.array([[0.79, 0.0], [0.0, -2.1], [math.nan, 0.0], [math.inf, 0.0]])
    assert not _clearly_inside(_ROWS, outside).any()
    assert [(_outside(_ROWS, _NAMES, p) is None) for p in outside[:2]] == [False, False]
    assert _clearly_inside(HalfSpaces.universe(2), pts).all()
