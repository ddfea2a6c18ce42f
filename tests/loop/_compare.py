"""One comparison of two closed-loop runs, for the tests of simulators that must agree."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

#: Trajectory fields that are wall-clock measurements, not results.
TIMING = {"wall_time", "qp_solve_time", "plan_call_time", "plan_wall_time", "plan_solve_time"}
#: Which engine ran and why: they differ between the runs compared by construction.
ENGINE = {"engine", "engine_note"}
TOL = 1e-9


def assert_same(ref, run, tol=TOL):
    """Every logged signal of ``run`` within ``tol`` of ``ref`` (timings excepted), events equal."""
    compared = 0
    for f in dataclasses.fields(ref):
        if f.name in TIMING | ENGINE:
            continue
        a, b = getattr(ref, f.name), getattr(run, f.name)
        compared += 1
        if isinstance(a, np.ndarray) and a.dtype.kind == "f":
            assert a.shape == b.shape, f.name
            assert np.array_equal(np.isnan(a), np.isnan(b)), f.name
            with np.errstate(invalid="ignore"):         # inf - inf where both are inf
                gap = np.where(a == b, 0.0, np.abs(a - b))
            assert np.nanmax(gap, initial=0.0) <= tol, f.name
        elif f.name == "events":
            assert [(e.t, e.kind, e.message) for e in a] == [(e.t, e.kind, e.message) for e in b]
            for ea, eb in zip(a, b, strict=True):
                np.testing.assert_allclose(ea.state, eb.state, atol=tol, rtol=0)
        elif isinstance(a, np.ndarray):
            assert np.array_equal(a, b), f.name
        elif isinstance(a, float):
            assert a == pytest.approx(b, abs=tol, nan_ok=True), f.name
        else:
            assert a == b, f.name
    assert compared >= 30
