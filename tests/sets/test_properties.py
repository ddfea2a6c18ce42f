"""Property tests on random polytopes (random vertex sets in 2-3 D) and ellipsoids.

Each property is compared against a reference that does not use the code under
test: brute-force maxima over vertices, exact rational checks, sampled points.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from mrverify.sets import Ellipsoid, Polytope
from mrverify.sets.exact import (
    ellipsoid_in_halfspaces_exact,
    points_in_hrep_exact,
)

SETTINGS = settings(deadline=None, derandomize=True, max_examples=40, database=None)
coords = st.floats(-10.0, 10.0, allow_nan=False, allow_infinity=False)


@st.composite
def vertex_sets(draw, n: int | None = None, scale: float = 1.0) -> np.ndarray:
    n = draw(st.sampled_from([2, 3])) if n is None else n
    k = draw(st.integers(n + 1, 8))
    V = draw(arrays(float, (k, n), elements=coords))
    return V * scale


@st.composite
def polytope_pairs(draw) -> tuple[np.ndarray, np.ndarray]:
    n = draw(st.sampled_from([2, 3]))
    return draw(vertex_sets(n=n)), draw(vertex_sets(n=n, scale=0.1))


@st.composite
def ellipsoids(draw) -> Ellipsoid:
    n = draw(st.sampled_from([2, 3]))
    L = draw(arrays(float, (n, n), elements=st.floats(-3.0, 3.0)))
    c = draw(arrays(float, (n,), elements=coords))
    return Ellipsoid(L @ L.T + 0.05 * np.eye(n), center=c)


def _directions(n: int, seed: int, m: int = 16) -> np.ndarray:
    return np.random.default_rng(seed).normal(size=(m, n))


def _brute_support(V: np.ndarray, C: np.ndarray) -> np.ndarray:
    return np.max(V @ C.T, axis=0)


def _close(h: np.ndarray, ref: np.ndarray, rel: float = 1e-9) -> bool:
    return bool(np.all(np.abs(h - ref) <= rel * (1.0 + np.abs(ref))))


@SETTINGS
@given(polytope_pairs(), st.booleans())
def test_pontryagin_then_minkowski_is_inside(pair, as_hrep: bool) -> None:
    VP, VQ = pair
    P = Polytope.from_vertices(VP)
    if as_hrep:
        P = Polytope(P.A, P.b)
    Q = Polytope.from_vertices(VQ)
    D = P - Q
    assume(not D.is_empty())
    assert (D + Q) <= P


@SETTINGS
@given(polytope_pairs(), st.integers(0, 2**16))
def test_support_of_minkowski_sum_is_sum_of_supports(pair, seed: int) -> None:
    VP, VQ = pair
    P, Q = Polytope.from_vertices(VP), Polytope.from_vertices(VQ)
    S = P + Q
    C = _directions(P.dim, seed)
    ref = _brute_support(VP, C) + _brute_support(VQ, C)
    h = S.support(C)
    assert np.all(h >= ref - 1e-12 * (1 + np.abs(ref)))  # outer
    assert _close(h, ref)
    cand = (VP[:, None, :] + VQ[None, :, :]).reshape(-1, P.dim)
    assert points_in_hrep_exact(cand, S.A, S.b)  # the H-form contains every pairwise sum


@SETTINGS
@given(vertex_sets(), st.integers(0, 2**16), st.sampled_from([0, -1, 1]))
def test_support_of_linear_image(V: np.ndarray, seed: int, extra_rows: int) -> None:
    n = V.shape[1]
    rng = np.random.default_rng(seed)
    M = rng.uniform(-2.0, 2.0, size=(n + extra_rows, n))
    C = _directions(M.shape[0], seed)
    for P in (Polytope.from_vertices(V), Polytope(Polytope.from_vertices(V).A,
                                                  Polytope.from_vertices(V).b)):
        _, h = (M @ P).support_bounds(C)  # from verified vertices (not an LP)
        ref = _brute_support(V, C @ M)  # h(M P, c) = h(P, M' c)
        assert np.all(h >= ref - 1e-9 * (1 + np.abs(ref)))
        assert _close(h, ref, 1e-7)


@SETTINGS
@given(ellipsoids(), st.sampled_from([None, 0, 2, 6]), st.integers(0, 2**16))
def test_outer_polytope_contains_the_ellipsoid(E: Ellipsoid, extra, seed: int) -> None:
    n = E.dim
    facets = None if extra is None else 2 * n + extra
    P = E.outer_polytope(facets=facets)
    assert ellipsoid_in_halfspaces_exact(E.Q, E.center, P.A, P.b)
    U = _directions(n, seed, 64)
    U /= np.linalg.norm(U, axis=1, keepdims=True)
    X = E.center + U @ np.linalg.cholesky(E.shape_matrix).T  # boundary points
    slack = P.b - X @ P.A.T
    assert np.all(slack >= -1e-9 * (1 + np.abs(P.b)))
    assert np.all(E.support(P.A) <= P.b)


@SETTINGS
@given(ellipsoids(), st.integers(0, 2**16))
def test_ellipsoid_support_and_image(E: Ellipsoid, seed: int) -> None:
    n = E.dim
    rng = np.random.default_rng(seed)
    U = rng.normal(size=(64, n))
    U /= np.linalg.norm(U, axis=1, keepdims=True)
    T = np.linalg.cholesky(E.shape_matrix)
    X = E.center + U @ T.T
    C = _directions(n, seed)
    assert np.all(E.support(C) >= np.max(X @ C.T, axis=0) - 1e-9)
    M = rng.uniform(-2.0, 2.0, size=(n, n)) + 3.0 * np.eye(n)
    F = M @ E
    Y = X @ M.T
    assert np.all(np.einsum("ij,jk,ik->i", Y - F.center, F.Q, Y - F.center) <= 1.0 + 1e-9)
    assert _close(F.support(C), E.support(C @ M), 1e-8)


@SETTINGS
@given(vertex_sets(), st.integers(0, 2**16))
def test_h_and_v_forms_agree(V: np.ndarray, seed: int) -> None:
    P = Polytope.from_vertices(V)
    C = _directions(P.dim, seed)
    ref = _brute_support(V, C)
    h = P.support(C)
    for hi, c in zip(h, C, strict=True):  # the smallest float >= the exact maximum
        best = max(sum(Fraction(x) * Fraction(y) for x, y in zip(v, c, strict=True)) for v in V)
        assert Fraction(hi) >= best > Fraction(float(np.nextafter(hi, -np.inf)))
    H_v = Polytope(P.A, P.b)
    _ = H_v.vertices  # cdd H->V, verified and completed
    assert _close(H_v.support(C), ref, 1e-8)  # P.A, P.b are outer: tight to ~1e-9 at worst
    assert np.all(H_v.support(C) >= ref - 1e-12 * (1 + np.abs(ref)))
    if _fat(V):  # HiGHS is accurate to ~1e-9 relative only on well-conditioned problems
        assert _close(Polytope(P.A, P.b).support(C), ref, 1e-7)  # LP path (no vertices)


def _fat(V: np.ndarray) -> bool:
    """Whether the hull of ``V`` contains a ball of radius 1e-3 of its size."""
    sv = np.linalg.svd(V - V.mean(axis=0), compute_uv=False)
    return bool(sv[-1] > 1e-3 * max(sv[0], 1e-300))


@SETTINGS
@given(vertex_sets(), ellipsoids(), st.integers(0, 2**16))
def test_pontryagin_by_ellipsoid_is_inner(V: np.ndarray, E: Ellipsoid, seed: int) -> None:
    assume(V.shape[1] == E.dim)
    P = Polytope.from_box(lower=V.min(axis=0) - 20.0, upper=V.max(axis=0) + 20.0)
    E0 = Ellipsoid(E.Q / max(1.0, float(E.support(np.eye(E.dim)).max() - E.center.max())))
    D = P - E0
    A, b_in = D.inner_hrep()
    assert np.all(b_in + E0.support_bounds(A)[1] <= P.b + 1e-12)
    if not D.is_empty():
        C = _directions(P.dim, seed)
        assert np.all(D.support(C) + E0.support(C) <= P.support(C) + 1e-9)
