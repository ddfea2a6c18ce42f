"""Terminal-set outcomes in one vocabulary; float evidence is never reported as a theorem."""

from __future__ import annotations

import numpy as np
import pytest

from mrverify.errors import SetResult, SolverStatus
from mrverify.sets import Ellipsoid, Polytope
from mrverify.sets.core.outcomes import (
    LINPROG_INFEASIBLE,
    LINPROG_ITERATION_LIMIT,
    LINPROG_NUMERICAL,
    LINPROG_OPTIMAL,
    LINPROG_UNBOUNDED,
    linprog_status,
)
from mrverify.tube import maximal_rpi
from mrverify.tube._certify import SupportOracle
from mrverify.tube.invariant import STATUSES, RPIResult

ROT = 0.95 * np.array([[np.cos(0.3), -np.sin(0.3)], [np.sin(0.3), np.cos(0.3)]])
W = Polytope.from_box(lower=[-0.1, -0.1], upper=[0.1, 0.1])


def _box(b: float) -> Polytope:
    return Polytope.from_box(lower=[-b, -b], upper=[b, b])


def test_margin_chosen_status_is_only_suspected():
    """X just wide enough for the minimal RPI set: the margins shrink to ~0 in floats."""
    r = maximal_rpi(ROT, W, _box(1.985944780707359), max_iter=30)
    assert r.result is SetResult.SUSPECTED_NOT_FINITELY_DETERMINED
    assert r.status == "suspected-not-finitely-determined"
    assert r.set is None and r.iterations == 30
    assert "without proving it" in r.reason and "floating-point" in r.reason


@pytest.mark.parametrize("b,status", [(1.0, SetResult.EMPTY), (2.9, SetResult.CONVERGED),
                                      (2.425, SetResult.ITERATION_LIMIT)])
def test_statuses_are_set_results(b, status):
    r = maximal_rpi(ROT, W, _box(b), max_iter=40 if status is SetResult.ITERATION_LIMIT else 200)
    assert r.result is status
    assert (r.set is not None) == (status is SetResult.CONVERGED)


def test_every_status_is_a_set_result_and_others_are_refused():
    assert all(SetResult(s).value == s for s in STATUSES)
    assert "not-finitely-determined" not in STATUSES   # only the suspected form is produced
    with pytest.raises(ValueError, match="RPIResult status must be one of converged, empty"):
        RPIResult("not-finitely-determined", None, 0, False, "")


@pytest.mark.parametrize("code,want", [
    (LINPROG_OPTIMAL, SolverStatus.OPTIMAL), (LINPROG_INFEASIBLE, SolverStatus.INFEASIBLE),
    (LINPROG_UNBOUNDED, SolverStatus.UNBOUNDED), (LINPROG_ITERATION_LIMIT, SolverStatus.ERROR),
    (LINPROG_NUMERICAL, SolverStatus.ERROR),
])
def test_linprog_outcomes_by_name(code, want):
    class Res:
        status = code

    assert linprog_status(Res()) is want


def test_support_oracle_takes_sets_by_type():
    class Duck:
        dim = 2

        def support(self, d):
            return np.zeros(len(d))

    with pytest.raises(TypeError, match="W must be a Polytope or an Ellipsoid, got Duck"):
        SupportOracle(Duck(), 2)


def test_ellipsoid_supports_are_the_exact_bounds():
    E = Ellipsoid.from_semi_axes(semi_axes=[0.1, 0.3])
    D = np.array([[1.0, 0.0], [0.0, -1.0], [0.6, 0.8]])
    o = SupportOracle(E, 2)
    lo, hi = E.support_bounds(D)
    np.testing.assert_array_equal(o.upper(D), hi)
    np.testing.assert_array_equal(o.lower(D), lo)
    assert np.all(lo <= o.value(D)) and np.all(o.value(D) <= hi)
    # a direction known to within E: the bound grows by at most |E|' R, R the certified radius
    err = np.full((3, 2), 1e-6)
    up = o.upper(D, err)
    assert np.all(up >= hi + err @ np.array([0.1, 0.3]))
    assert np.all(up <= hi + err @ np.array([0.1, 0.3]) * (1 + 1e-9) + 1e-15)
