"""The exact rational checks decide what float arithmetic gets wrong."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from mrverify.sets import Polytope
from mrverify.sets.core.rounding import float_down, float_up, max_dot, sum_error, violates
from mrverify.sets.exact import (
    ellipsoid_in_halfspaces_exact,
    exact_inverse,
    image_in_ellipsoid_exact,
    is_pd_exact,
    point_in_hull_exact,
    points_in_hrep_exact,
    polytope_contains_exact,
)


def test_points_in_hrep_exact_sees_one_ulp() -> None:
    A = np.array([[1.0, 1.0]])
    assert not points_in_hrep_exact(np.array([[0.1, 0.2]]), A, np.array([0.3]))
    assert points_in_hrep_exact(np.array([[0.1, 0.2]]), A, np.array([np.nextafter(0.3, 1.0)]))
    assert points_in_hrep_exact(np.zeros((0, 2)), A, np.array([-1.0]))  # no points: vacuous


def test_polytope_contains_exact() -> None:
    P = Polytope.from_box(lower=[-1.0, -1.0], upper=[1.0, 1.0])
    assert polytope_contains_exact(P, np.array([[1.0, 1.0], [0.0, -1.0]]))
    assert not polytope_contains_exact(P, np.array([[1.0, np.nextafter(1.0, 2.0)]]))


def test_exact_inverse_and_pd() -> None:
    inv = exact_inverse(np.array([[2.0, 1.0], [1.0, 2.0]]))
    assert inv == [[Fraction(2, 3), Fraction(-1, 3)], [Fraction(-1, 3), Fraction(2, 3)]]
    assert exact_inverse(np.array([[1.0, 1.0], [1.0, 1.0]])) is None
    assert is_pd_exact([[Fraction(1), Fraction(0)], [Fraction(0), Fraction(1, 10**30)]])
    assert not is_pd_exact([[Fraction(1), Fraction(1)], [Fraction(1), Fraction(1)]])


def test_ellipsoid_in_halfspaces_exact_boundary_case() -> None:
    Q = np.diag([1.0, 4.0])
    A = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, -1.0]])
    b = np.array([1.0, 0.5, np.sqrt(1.25)])
    ok = ellipsoid_in_halfspaces_exact(Q, np.zeros(2), A, b)
    # sqrt(1.25) is irrational: the float is either just above or just below
    assert ok == (Fraction(float(np.sqrt(1.25))) ** 2 >= Fraction(5, 4))
    assert ellipsoid_in_halfspaces_exact(Q, np.zeros(2), A, np.array([1.0, 0.5, 1.2]))
    assert not ellipsoid_in_halfspaces_exact(Q, np.array([0.0, 1e-17]), A, b=np.array([1.0, 0.5, 2]))
    assert not ellipsoid_in_halfspaces_exact(np.array([[1.0, 2.0], [2.0, 1.0]]), np.zeros(2), A, b)


def test_image_in_ellipsoid_exact() -> None:
    I2 = np.eye(2)
    assert image_in_ellipsoid_exact(I2, np.zeros(2), 0.5 * I2, np.zeros(2), 3.9 * I2, np.zeros(2),
                                    0.01)
    assert not image_in_ellipsoid_exact(I2, np.zeros(2), 0.5 * I2, np.zeros(2), 4.1 * I2,
                                        np.zeros(2), 0.01)
    assert not image_in_ellipsoid_exact(I2, np.zeros(2), I2, np.array([0.5, 0.0]), 0.5 * I2,
                                        np.zeros(2), 0.01)


def test_point_in_hull_exact() -> None:
    V = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    assert point_in_hull_exact(np.array([0.3, 0.7]), V, [0, 1, 2])  # on the edge, exactly?
    assert point_in_hull_exact(np.array([0.5, 0.5]), V, [1, 2])
    assert not point_in_hull_exact(np.array([0.5, 0.5 + 2**-40]), V, [0, 1, 2])


def test_directed_rounding_helpers() -> None:
    x = Fraction(1, 3)
    assert Fraction(float_down(x)) <= x <= Fraction(float_up(x))
    assert float_up(Fraction(1, 2)) == float_down(Fraction(1, 2)) == 0.5
    lo, hi = max_dot(np.array([[1.0, 1.0]]), np.array([[0.1, 0.2], [0.0, 0.0]]))
    assert Fraction(lo[0]) < Fraction(0.1) + Fraction(0.2) < Fraction(hi[0])
    S, err = sum_error(np.array([0.1]), np.array([0.2]))
    assert Fraction(err) == abs(Fraction(S[0]) - Fraction(0.1) - Fraction(0.2))
    assert violates(np.array([[1.0, 1.0]]), np.array([0.3]), np.array([[0.1, 0.2]]))[0]


@pytest.mark.parametrize(("n", "scale"), [(1, 1.0), (3, 1.0), (3, 1e-300), (2, 1e250)])
def test_max_dot_is_exact_upper_rounding(n: int, scale: float) -> None:
    rng = np.random.default_rng(n)
    A, V = rng.normal(size=(5, n)), rng.normal(size=(7, n)) * scale  # also outside TwoProduct's range
    lo, hi = max_dot(A, V)
    for i in range(5):
        best = max(sum(Fraction(a) * Fraction(v) for a, v in zip(A[i], row, strict=True)) for row in V)
        assert Fraction(lo[i]) <= best <= Fraction(hi[i])
        assert np.nextafter(lo[i], np.inf) >= hi[i]  # adjacent floats (or equal)
