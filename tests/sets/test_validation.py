"""Bad inputs raise SetError naming the argument, and the values are immutable."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from mrverify.sets import Ellipsoid, Polytope, SetError

SQ = Polytope.from_box(lower=[-1.0, -1.0], upper=[1.0, 1.0])
CUBE = Polytope.from_box(lower=[-1.0, -1.0, -1.0], upper=[1.0, 1.0, 1.0])
DISC = Ellipsoid.from_semi_axes(semi_axes=[1.0, 1.0])

BAD: list[tuple[str, Callable[[], Any], type[Exception], str]] = [
    ("A 1-D", lambda: Polytope([1.0, 2.0, 3.0], [1.0]), SetError,
     r"Polytope A must be a 2-D array of shape \(m, n\); got shape \(3,\)"),
    ("A 3-D", lambda: Polytope(np.zeros((1, 2, 2)), [1.0]), SetError, r"Polytope A .*got shape \(1, 2, 2\)"),
    ("A no columns", lambda: Polytope(np.zeros((0, 0)), []), SetError, r"n >= 1 columns"),
    ("b length", lambda: Polytope([[1.0, 0.0]], [1.0, 2.0]), SetError,
     r"Polytope b must have shape \(1,\) to match A; got shape \(2,\)"),
    ("b 2-D", lambda: Polytope([[1.0, 0.0]], [[1.0]]), SetError, r"Polytope b must be a 1-D array"),
    ("A inf", lambda: Polytope([[np.inf, 0.0]], [1.0]), SetError, r"Polytope A must be finite"),
    ("A nan", lambda: Polytope([[np.nan, 0.0]], [1.0]), SetError, r"Polytope A must not contain NaN"),
    ("b inf", lambda: Polytope([[1.0, 0.0]], [np.inf]), SetError, r"Polytope b must be finite"),
    ("A text", lambda: Polytope([["a", "b"]], [1.0]), SetError, r"Polytope A must be a numeric array"),
    ("box order", lambda: Polytope.from_box(lower=[0.0, 2.0], upper=[1.0, 1.0]), SetError,
     r"lower <= upper; violated at indices \[1\]"),
    ("box sizes", lambda: Polytope.from_box(lower=[0.0], upper=[1.0, 1.0]), SetError,
     r"from_box upper must have shape \(1,\)"),
    ("box +inf lower", lambda: Polytope.from_box(lower=[np.inf], upper=[np.inf]), SetError,
     r"lower must be < \+inf"),
    ("V 1-D", lambda: Polytope.from_vertices([1.0, 2.0]), SetError,
     r"from_vertices V must be a 2-D array of shape \(k, n\); got shape \(2,\)"),
    ("rays cols", lambda: Polytope.from_vertices([[0.0, 0.0]], rays=[[1.0, 0.0, 0.0]]), SetError,
     r"rays must have shape \(r, 2\) with 2 columns; got shape \(1, 3\)"),
    ("rays, no V", lambda: Polytope.from_vertices(np.zeros((0, 2)), rays=[[1.0, 0.0]]), SetError,
     r"at least one vertex"),
    ("universe n", lambda: Polytope.universe(0), SetError, r"positive integer"),
    ("Q non-symmetric", lambda: Ellipsoid([[1.0, 0.5], [0.0, 1.0]]), SetError,
     r"Ellipsoid Q must be symmetric; got max \|Q - Q'\| = 0.5"),
    ("Q indefinite", lambda: Ellipsoid([[1.0, 2.0], [2.0, 1.0]]), SetError,
     r"Ellipsoid Q must be positive definite; got smallest eigenvalue -1"),
    ("Q singular", lambda: Ellipsoid([[1.0, 0.0], [0.0, 0.0]]), SetError, r"positive definite"),
    ("Q not square", lambda: Ellipsoid(np.ones((2, 3))), SetError,
     r"Ellipsoid Q must be a square array of shape \(n, n\); got shape \(2, 3\)"),
    ("center size", lambda: Ellipsoid(np.eye(2), center=[0.0]), SetError,
     r"Ellipsoid center must have shape \(2,\) to match Q; got shape \(1,\)"),
    ("semi-axes < 0", lambda: Ellipsoid.from_semi_axes(semi_axes=[1.0, -1.0]), SetError,
     r"semi_axes must be positive; got \[1.0, -1.0\]"),
    ("semi-axes = 0", lambda: Ellipsoid.from_semi_axes(semi_axes=[0.0]), SetError, r"positive"),
    ("sum dims", lambda: SQ + CUBE, SetError, r"Minkowski sum operands must have the same dimension; got 2 and 3"),
    ("diff dims", lambda: SQ - CUBE, SetError, r"Pontryagin difference .* got 2 and 3"),
    ("diff ellipsoid dims", lambda: CUBE - DISC, SetError, r"Pontryagin difference .* got 3 and 2"),
    ("and dims", lambda: SQ & CUBE, SetError, r"intersection operands .* got 2 and 3"),
    ("le dims", lambda: SQ <= CUBE, SetError, r"containment operands .* got 3 and 2"),
    ("matmul cols", lambda: np.eye(3) @ SQ, SetError,
     r"linear map M must have shape \(p, 2\) with 2 columns; got shape \(3, 3\)"),
    ("matmul 1-D", lambda: np.ones(2) @ SQ, SetError, r"linear map M must be a 2-D array"),
    ("ellipsoid matmul cols", lambda: np.eye(3) @ DISC, SetError, r"linear map M must have shape \(p, 2\)"),
    ("ellipsoid rank", lambda: np.array([[1.0, 0.0], [2.0, 0.0]]) @ DISC, SetError, r"full row rank"),
    ("point in P", lambda: np.zeros(3) in SQ, SetError, r"point x must have shape \(2,\); got shape \(3,\)"),
    ("point in E", lambda: np.zeros(3) in DISC, SetError, r"point x must have shape \(2,\)"),
    ("translate", lambda: SQ + np.zeros(3), SetError, r"translation vector must have shape \(2,\)"),
    ("support shape", lambda: SQ.support(np.zeros(3)), SetError,
     r"support direction c must have shape \(2,\) or \(m, 2\); got shape \(3,\)"),
    ("support nan", lambda: DISC.support([np.nan, 0.0]), SetError, r"must not contain NaN"),
    ("contains tol", lambda: SQ.contains(SQ, tol=-1.0), SetError, r"tol must be >= 0"),
    ("scale inf", lambda: np.inf * SQ, SetError, r"alpha must be finite"),
    ("facets odd", lambda: DISC.outer_polytope(facets=7), SetError,
     r"facets must be None or an even int >= 4; got 7"),
    ("facets small", lambda: DISC.outer_polytope(facets=2), SetError, r"even int >= 4; got 2"),
    ("ellipsoid scale 0", lambda: 0 * DISC, SetError, r"finite and non-zero"),
]


@pytest.mark.parametrize(("label", "call", "exc", "match"), BAD, ids=[row[0] for row in BAD])
def test_bad_input_raises(label: str, call: Callable[[], Any], exc: type[Exception],
                          match: str) -> None:
    with pytest.raises(exc, match=match):
        call()


def test_set_error_is_a_value_error() -> None:
    assert issubclass(SetError, ValueError)


def test_unhandled_operands_are_not_implemented() -> None:
    with pytest.raises(TypeError):
        SQ + "abc"  # noqa: B018
    with pytest.raises(TypeError):
        SQ * "abc"  # noqa: B018
    with pytest.raises(TypeError):
        SQ + DISC  # noqa: B018 - a polytope plus an ellipsoid is not a polytope
    with pytest.raises(TypeError):
        SQ <= 3  # noqa: B015


@pytest.mark.parametrize("obj", [SQ, Polytope.from_vertices([[0.0, 0.0], [1.0, 1.0]]), DISC],
                         ids=["box", "vrep", "ellipsoid"])
def test_values_are_immutable(obj: Any) -> None:
    with pytest.raises(AttributeError, match="immutable"):
        obj.foo = 1
    with pytest.raises(AttributeError, match="immutable"):
        obj._n = 5
    with pytest.raises(AttributeError):
        obj.dim = 3
    with pytest.raises(AttributeError, match="immutable"):
        del obj._n
    assert not hasattr(obj, "__dict__")
    arrays = [obj.Q, obj.center, obj.shape_matrix] if isinstance(obj, Ellipsoid) else \
        [obj.A, obj.b, obj.vertices, obj.rays, obj.inner_hrep()[1]]
    for arr in arrays:
        assert not arr.flags.writeable
        with pytest.raises(ValueError, match="read-only"):
            arr[...] = 0.0


def test_inputs_are_copied() -> None:
    A = np.array([[1.0, 0.0], [-1.0, 0.0]])
    b = np.array([1.0, 1.0])
    P = Polytope(A, b)
    A[0, 0] = 5.0
    b[0] = -7.0
    assert P.A[0, 0] == 1.0 and P.b[0] == 1.0
