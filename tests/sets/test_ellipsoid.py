"""Known answers for Ellipsoid and its exactly verified outer operations."""

from __future__ import annotations

import pickle
from fractions import Fraction

import numpy as np
import pytest

from mrverify.sets import Ellipsoid, Polytope
from mrverify.sets.exact import ellipsoid_in_halfspaces_exact, image_in_ellipsoid_exact

ETAS = [10.0**-k for k in range(3, 16)]  # the inflation the code chose is one of these


def test_semi_axes_supports_and_shape() -> None:
    E = Ellipsoid.from_semi_axes(semi_axes=[2.0, 0.5], center=[1.0, -1.0])
    np.testing.assert_array_equal(E.Q, np.diag([0.25, 4.0]))
    np.testing.assert_array_equal(E.shape_matrix, np.diag([4.0, 0.25]))
    C = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    np.testing.assert_array_equal(E.support(C), [3.0, 1.0, -0.5, 1.5])
    assert E.support(np.array([3.0, 4.0])) == pytest.approx(3.0 - 4.0 + np.sqrt(36.0 + 4.0))
    assert E.dim == 2 and not E.is_empty()


@pytest.mark.parametrize("a", [3.0, 0.1, 7.0])
def test_semi_axes_are_rounded_outward(a: float) -> None:
    E = Ellipsoid.from_semi_axes(semi_axes=[a])  # 1/a^2 is not a float
    q = Fraction(float(E.Q[0, 0]))
    assert q <= 1 / Fraction(a) ** 2 < Fraction(float(np.nextafter(E.Q[0, 0], np.inf)))
    # so the stored ellipsoid reaches at least the requested semi-axis
    assert not ellipsoid_in_halfspaces_exact(E.Q, np.zeros(1), np.eye(1),
                                             np.array([np.nextafter(a, 0.0)]))


def test_membership() -> None:
    E = Ellipsoid(np.array([[2.0, 0.5], [0.5, 1.0]]), center=[1.0, 1.0])
    assert np.array([1.0, 1.0]) in E
    assert np.array([1.0, 2.0]) in E  # (0,1) Q (0,1) = 1: on the boundary
    assert np.array([1.0, 2.01]) not in E


def test_support_bounds_are_proven() -> None:
    E = Ellipsoid(np.array([[2.0, 0.3], [0.3, 0.7]]), center=[0.1, -0.2])
    C = np.random.default_rng(3).normal(size=(30, 2))
    lo, hi = E.support_bounds(C)
    h = E.support(C)
    assert np.all(lo <= h) and np.all(h <= hi) and np.all(hi - lo <= 1e-12 * (1 + np.abs(h)))
    assert ellipsoid_in_halfspaces_exact(E.Q, E.center, C, hi)
    assert not ellipsoid_in_halfspaces_exact(E.Q, E.center, C, lo)


@pytest.mark.parametrize("facets", [None, 4, 6, 16])
def test_outer_polytope_is_outer_and_tight(facets: int | None) -> None:
    E = Ellipsoid(np.array([[2.0, 0.5], [0.5, 1.0]]), center=[1.0, -2.0])
    P = E.outer_polytope(facets=facets)
    assert P.n_facets == (4 if facets is None else facets)
    assert ellipsoid_in_halfspaces_exact(E.Q, E.center, P.A, P.b)
    np.testing.assert_allclose(P.b, E.support(P.A), rtol=1e-12)
    np.testing.assert_allclose(np.abs(P.A[: 2]), np.eye(2))  # the box axes come first
    assert E <= P


def test_outer_polytope_3d_with_extra_facets() -> None:
    E = Ellipsoid.from_semi_axes(semi_axes=[1.0, 2.0, 0.5])
    P = E.outer_polytope(facets=26)
    assert P.n_facets == 26 and P.is_bounded()
    assert ellipsoid_in_halfspaces_exact(E.Q, E.center, P.A, P.b)
    box = E.outer_polytope()
    assert P <= box and not box <= P


def test_linear_image_is_outer_and_close() -> None:
    E = Ellipsoid.from_semi_axes(semi_axes=[1.0, 2.0])
    M = np.array([[0.3, -1.2], [0.7, 0.1]])
    F = M @ E
    np.testing.assert_allclose(F.shape_matrix, M @ E.shape_matrix @ M.T, rtol=1e-9)
    assert any(image_in_ellipsoid_exact(E.Q, E.center, M, np.zeros(2), F.Q, F.center, eta)
               for eta in ETAS)
    t = np.linspace(0.0, 2 * np.pi, 64)
    boundary = np.column_stack([np.cos(t), 2.0 * np.sin(t)]) @ M.T
    assert all(x in F for x in boundary)
    P = np.array([[1.0, 1.0]]) @ E  # a projection: an interval
    assert P.dim == 1
    assert P.support(np.array([1.0])) == pytest.approx(np.sqrt(1.0 + 4.0))


def test_translation_and_scaling() -> None:
    E = Ellipsoid.from_semi_axes(semi_axes=[1.0, 1.0])
    T = E + np.array([0.1, 0.2])
    assert T.support(np.array([1.0, 0.0])) == pytest.approx(1.1, abs=1e-14)
    assert (E - np.array([1.0, 0.0])).support(np.array([-1.0, 0.0])) == pytest.approx(2.0)
    assert (3 * E).support(np.array([0.0, 1.0])) == pytest.approx(3.0)
    assert any(image_in_ellipsoid_exact(E.Q, E.center, np.eye(2), np.array([0.1, 0.2]), T.Q,
                                        T.center, eta) for eta in ETAS)


def test_containment_of_points_and_polytopes() -> None:
    E = Ellipsoid.from_semi_axes(semi_axes=[2.0, 2.0])
    assert E.contains(Polytope.from_box(lower=[-1.0, -1.0], upper=[1.0, 1.0]))
    assert not E.contains(Polytope.from_box(lower=[-1.5, -1.5], upper=[1.5, 1.5]))
    assert E.contains(np.array([[0.0, 2.0], [2.0, 0.0]]))
    assert not E.contains(Polytope([[1.0, 0.0]], [0.0]))  # unbounded


def test_repr_and_pickle() -> None:
    E = Ellipsoid.from_semi_axes(semi_axes=[2.0, 0.5], center=[1.0, 0.0])
    assert repr(E) == "Ellipsoid(dim=2, center=[1, 0], semi_axes=[0.5, 2])"
    F = pickle.loads(pickle.dumps(E))
    np.testing.assert_array_equal(F.Q, E.Q)
    assert "Ellipsoid" in repr(object.__new__(Ellipsoid))
