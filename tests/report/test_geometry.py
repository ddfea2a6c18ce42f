"""The report's 2-D projections and its choice of projected pairs."""

from __future__ import annotations

import numpy as np

from mrverify.report.geometry import interval, project_ellipsoid, project_polytope
from mrverify.report.sections import choose_pairs


def test_projection_of_a_3d_simplex_is_the_triangle():
    # {x >= 0, x1 + x2 + x3 <= 1} projects onto (x1, x2) as the triangle (0,0), (1,0), (0,1)
    a = np.array([[-1.0, 0, 0], [0, -1, 0], [0, 0, -1], [1, 1, 1]])
    b = np.array([0.0, 0, 0, 1])
    v = project_polytope(a, b, 0, 1)
    assert sorted(map(tuple, np.round(v, 9).tolist())) == [(0.0, 0.0), (0.0, 1.0), (1.0, 0.0)]


def test_projection_clipped_to_the_box_and_empty_set():
    a = np.array([[1.0, 0]])           # x1 <= 1, unbounded otherwise: clipped to [-2, 2]^2
    v = project_polytope(a, np.array([1.0]), 0, 1, lower=[-2, -2], upper=[2, 2])
    assert np.allclose(sorted(set(np.round(v[:, 0], 9))), [-2.0, 1.0])
    assert np.allclose(sorted(set(np.round(v[:, 1], 9))), [-2.0, 2.0])
    assert project_polytope(np.array([[1.0, 0], [-1, 0]]), np.array([-1.0, -1.0]), 0, 1) is None
    assert project_polytope(a, np.array([1.0]), 0, 1) is None     # unbounded, no box
    assert interval(np.array([[1.0], [-1.0]]), np.array([0.5, 2.0]), 0) == (-2.0, 0.5)


def test_ellipsoid_projection_has_the_support_of_the_ellipsoid():
    rng = np.random.default_rng(0)
    m = rng.normal(size=(3, 3))
    q = m @ m.T + 3 * np.eye(3)
    p = np.linalg.inv(q)
    pts = project_ellipsoid(q, 0, 2, points=2000)
    for theta in np.linspace(0, np.pi, 7):
        d = np.array([np.cos(theta), np.sin(theta)])
        exact = np.sqrt(d @ p[np.ix_([0, 2], [0, 2])] @ d)   # h(S, d) of the projection
        assert abs((pts @ d).max() - exact) < 1e-5 * exact


def _cert(n: int, x_rows, supports) -> dict:
    return {"data": {"states": [f"s{i}" for i in range(n)],
                     "X": {"A": [[str(v) for v in r] for r in x_rows], "b": ["1"] * len(x_rows)},
                     "X_F": None},
            "claims": [{"id": "tube", "evidence": {"directions": [
                {"source": {"set": "X", "row": r}, "support": ["0", s]}
                for r, s in enumerate(supports)]}}]}


def test_pairs_are_the_first_two_and_where_the_tightening_binds_most():
    rows = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
    assert choose_pairs(_cert(4, rows, ["1/10", "1/10", "9/10", "1/2"])) == [(0, 1), (2, 3)]
    assert choose_pairs(_cert(4, rows, ["9/10", "1/10", "1/100", "1/2"])) == [(0, 1), (0, 3)]
    assert choose_pairs(_cert(4, rows, ["9/10", "8/10", "1/100", "1/2"])) == [(0, 1)]
    assert choose_pairs(_cert(1, [[1]], ["1/10"])) == [(0, 0)]


def test_state_sets_are_the_certificates_tightened_rows():
    from fractions import Fraction

    from mrverify.report.sections import set_sections, state_sets
    from tests.check._certs import find, shipped

    cert = shipped("scalar-floor")        # X: x <= 1, -x <= 1, -x <= 3/2; one state
    supports = {d["source"]["row"]: [Fraction(s) for s in d["support"]]
                for d in find(cert, "tube")["evidence"]["directions"]
                if d["source"]["set"] == "X"}
    sets = state_sets(cert, (0, 0))
    assert sets["X"] == (-1.0, 1.0)
    assert len(sets["X_k"]) == cert["data"]["horizon"] + 1
    for k, (lo, hi) in enumerate(sets["X_k"]):
        up = 1 - supports[0][k]
        down = min(1 - supports[1][k], Fraction(3, 2) - supports[2][k])
        assert abs(hi - float(up)) < 1e-9 and abs(lo + float(down)) < 1e-9
    tube = next(s for s in set_sections(cert) if s.title == "Tube")
    header, rows = tube.tables[0][:2]
    row = next(r for r in rows if r[0] == "X row 0")
    assert float(row[2]) == float(f"{float(supports[0][-1]):.6g}")
