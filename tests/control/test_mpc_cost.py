"""The FTOCP cost conventions ("paper" and "published") of the tube and baseline MPCs.

"paper": sum_{k=0}^{N} (|x_k - x_g|_Q + |v_k|_R) + |x_N - x_g|_{Q_F};
"published": sum_{k=0}^{N-1} (|x_k - x_g|_Q + |v_k + K x_k|_R) + |x_N - x_g|_{Q_F}
(+ |v_N + K x_N|_R, zero at the optimum). See ``mrverify.control.planner._qp_mpc``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from mrverify.control.planner._qp_mpc import CONVENTIONS, ClarabelMpcQp, CvxpyMpcQp, MpcWeights
from mrverify.control.planner.baselines import LinearMpc, NonlinearMpc
from mrverify.control.planner.mpc_sets import MpcSets
from mrverify.control.planner.tube_mpc import TubeMpc
from mrverify.design import load_design
from tests.data import published

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "segway"
X0 = np.array([-1.0, 0.0, 0.0, 0.0])


@pytest.fixture(scope="module")
def pub1():
    return load_design(EXAMPLES / "published-code" / "example1.toml")


def _design(path: str, convention: str):
    return dataclasses.replace(load_design(EXAMPLES / path), cost_convention=convention)


def _sets(design, kind: str) -> MpcSets:
    if kind == "untightened":
        return MpcSets.untightened(design, period=design.planner_period, horizon=design.horizon)
    elif kind == "compute_sets":
        from mrverify.tube import sets_for_design as pipeline
        return MpcSets.coerce(pipeline.compute_sets(design))
    else:
        raise ValueError(f"unknown sets kind {kind!r}")


def literal_cost(w: MpcWeights, K: np.ndarray, x: np.ndarray, v: np.ndarray) -> float:
    """The convention's cost evaluated term by term (reference for both backends)."""
    N = x.shape[0] - 1
    e = x - w.goal
    J = e[N] @ w.Q_F @ e[N]
    for k in range(N + 1):
        if w.convention == "paper":
            J += e[k] @ w.Q @ e[k] + v[k] @ w.R @ v[k]
        else:
            u = v[k] + K @ x[k]
            J += u @ w.R @ u + (e[k] @ w.Q @ e[k] if k < N else 0.0)
    return float(J)


def _solve_pair(design, sets, x0):
    w = MpcWeights.checked(design.Q, design.R, design.Q_F, design.goal, n=design.n, d=design.d,
                           convention=design.cost_convention)
    return w, ClarabelMpcQp(sets, w).solve(x0), CvxpyMpcQp(sets, w).solve(x0)


@pytest.mark.parametrize("kind", ["untightened", "compute_sets"])
@pytest.mark.parametrize("path", ["example1.toml", "example2.toml",
                                  "published-code/example1.toml"])
@pytest.mark.parametrize("convention", CONVENTIONS)
def test_clarabel_and_cvxpy_agree(convention, path, kind):
    d = _design(path, convention)
    sets = _sets(d, kind)
    rng = np.random.default_rng(7)
    starts = [X0] + [rng.uniform([-2, -0.3, -0.1, -0.3], [2, 0.3, 0.1, 0.3]) for _ in range(3)]
    for x0 in starts:
        w, a, b = _solve_pair(d, sets, x0)
        assert a.ok and b.ok, (a.status, b.status)
        assert a.objective == pytest.approx(b.objective, rel=1e-6)
        # each backend's objective is the convention's cost of its own solution
        assert a.objective == pytest.approx(literal_cost(w, sets.K, a.x, a.v), rel=1e-7)
        assert b.objective == pytest.approx(literal_cost(w, sets.K, b.x, b.v), rel=1e-6)
        u_a, u_b = a.v[0] + sets.K @ a.x[0], b.v[0] + sets.K @ b.x[0]
        np.testing.assert_allclose(u_a, u_b, atol=1e-4 * max(1.0, np.abs(u_b).max()))


@pytest.mark.parametrize("path", ["example1.toml", "published-code/example1.toml"])
def test_published_v_N_cancels_the_feedback(path):
    """Under "published" v_N = -K x_N: its term is zero, the optimum that of the published cost."""
    d = _design(path, "published")
    sets = _sets(d, "untightened")
    _, a, b = _solve_pair(d, sets, X0)
    for sol in (a, b):
        np.testing.assert_allclose(sol.v[-1] + sets.K @ sol.x[-1], 0.0, atol=1e-6)


def test_conventions_give_different_first_inputs(pub1):
    sets = _sets(pub1, "untightened")
    u = {}
    for convention in CONVENTIONS:
        mpc = TubeMpc.from_design(dataclasses.replace(pub1, cost_convention=convention), sets)
        assert mpc.weights.convention == convention
        r = mpc.plan(X0, 0.0)
        assert r.ok
        u[convention] = float(r.v[0])
    # "paper" charges only the correction v = u - K x, not the applied u: a harder first push
    assert u["paper"] == pytest.approx(-5.41521, abs=1e-4)
    assert u["published"] == pytest.approx(-3.59977, abs=1e-4)


def test_first_input_matches_the_published_code(pub1):
    """Example 1 of the published code, low level off: its first planner input is -3.599770.

    The file has 6 decimals; we get -3.5997664 (3.4e-6 off, 1e-6 relative).
    No constraint is active at this optimum (the unconstrained LQ problem gives
    the same input to 1e-9), so our extra constraints at k = N do not matter,
    and compute_sets finds no terminal set for this design. The remainder is
    below what the problem determines: the published-convention optimum does
    not depend on K, but moving u_0 by 3.4e-6 (re-optimising the other inputs)
    raises the objective (3.10) by only 1e-12, about 3e-13 relative, below
    any QP solver's tolerance; and a 5e-6 relative change of the model (the
    precision of the code's MPC_A_B.txt, which our model rounds to exactly)
    moves u_0 by up to 6e-5.
    """
    from mrverify.tube import sets_for_design as pipeline
    assert pub1.cost_convention == "published"
    sets = MpcSets.coerce(pipeline.compute_sets(pub1))
    assert sets.terminal_rows is None and sets.terminal_reason
    u_ref = float(published.stored("ucl_mpc_dt_mpc_0.5_lowLevelUsed_0")[0])
    assert u_ref == pytest.approx(-3.59977, abs=1e-6)
    for backend in ("clarabel", "cvxpy"):
        r = TubeMpc.from_design(pub1, sets, backend=backend).plan(X0, 0.0)
        assert r.ok
        assert abs(float(r.v[0]) - u_ref) < 5e-6, (backend, float(r.v[0]))


# ---- n = 1 by hand -------------------------------------------------------------------------
# x+ = x + u (A_bar = B_bar = 1), K = -1/2: A_K = 1/2, B_K = 1, u = v + K x.
# Q = R = 1, Q_F = 2, goal 0, N = 1, x0 = 1, so x_1 = 1/2 + v_0 = 1 + u_0.
#   paper:      J = 1 + v0^2 + (1 + 2)(1/2 + v0)^2 + v1^2  -> v0 = -3/8, v1 = 0, J = 19/16
#   published:  J = 1 + u0^2 + 2(1 + u0)^2 + (v1 + K x1)^2 -> u0 = -2/3, v0 = -1/6,
#               x1 = 1/3, v1 = -K x1 = 1/6, J = 5/3
# With |u_k| <= 1/2 (a 1-D convex problem: the optimum is the clipped one)
#   paper:      u0 = v0 - 1/2 >= -1/2 -> v0 = 0, x1 = 1/2, J = 1 + 3/4 = 7/4
#   published:  u0 = -1/2, v0 = 0, x1 = 1/2, v1 = 1/4, J = 1 + 1/4 + 2/4 = 7/4

def _scalar_sets(u_max: float | None) -> MpcSets:
    rows = np.zeros((0, 1)) if u_max is None else np.array([[1.0], [-1.0]])
    rhs = np.zeros((2, 0)) if u_max is None else np.full((2, 2), u_max)
    return MpcSets(A_K=[[0.5]], B_K=[[1.0]], K=[[-0.5]], state_rows=np.zeros((0, 1)),
                   state_rhs=np.zeros((2, 0)), input_rows=rows, input_rhs=rhs)


@pytest.mark.parametrize("backend", ["clarabel", "cvxpy"])
@pytest.mark.parametrize("convention,u_max,v,x1,J", [
    ("paper", None, [-3 / 8, 0.0], 1 / 8, 19 / 16),
    ("published", None, [-1 / 6, 1 / 6], 1 / 3, 5 / 3),
    ("paper", 0.5, [0.0, 0.0], 1 / 2, 7 / 4),
    ("published", 0.5, [0.0, 1 / 4], 1 / 2, 7 / 4),
])
def test_scalar_case_by_hand(backend, convention, u_max, v, x1, J):
    mpc = TubeMpc(_scalar_sets(u_max), Q=1.0, R=1.0, Q_F=2.0, goal=[0.0], period=1.0,
                  backend=backend, convention=convention)
    sol = mpc.solve([1.0])
    assert sol.ok
    np.testing.assert_allclose(sol.v[:, 0], v, atol=1e-6)
    np.testing.assert_allclose(sol.x[:, 0], [1.0, x1], atol=1e-6)
    assert sol.objective == pytest.approx(J, rel=1e-6)


def test_scalar_case_brute_force():
    """N = 3, |u| <= 0.6, both conventions: the QP optimum is the best point of a fine grid."""
    N, K, u_max = 3, -0.5, 0.6
    sets = MpcSets(A_K=[[0.5]], B_K=[[1.0]], K=[[K]], state_rows=np.zeros((0, 1)),
                   state_rhs=np.zeros((N + 1, 0)), input_rows=np.array([[1.0], [-1.0]]),
                   input_rhs=np.full((N + 1, 2), u_max))
    grid = np.linspace(-u_max, u_max, 121)  # applied inputs u_0..u_{N-1}, step 0.01
    U = np.stack(np.meshgrid(grid, grid, grid, indexing="ij"), axis=-1).reshape(-1, N)
    X = np.empty((U.shape[0], N + 1))
    X[:, 0] = 2.0
    for k in range(N):
        X[:, k + 1] = X[:, k] + U[:, k]  # A_bar = B_bar = 1
    for convention in CONVENTIONS:
        w = MpcWeights.checked(1.0, 0.5, 3.0, [0.0], n=1, d=1, convention=convention)
        if convention == "paper":
            V = U - K * X[:, :N]
            # best v_N: 0 unless |K x_N| > u_max, then the nearest feasible one
            v_N = np.clip(0.0, -u_max - K * X[:, N], u_max - K * X[:, N])
            J = (X ** 2).sum(1) + 0.5 * ((V ** 2).sum(1) + v_N ** 2) + 3.0 * X[:, N] ** 2
        else:  # v_N = -K x_N makes its term zero
            J = (X[:, :N] ** 2).sum(1) + 0.5 * (U ** 2).sum(1) + 3.0 * X[:, N] ** 2
        best = int(np.argmin(J))
        sol = ClarabelMpcQp(sets, w).solve([2.0])
        assert sol.ok
        u = sol.v[:N, 0] + K * sol.x[:N, 0]
        assert sol.objective <= J[best] + 1e-7  # the QP is at least as good as the grid
        assert sol.objective == pytest.approx(J[best], abs=1e-3)
        np.testing.assert_allclose(u, U[best], atol=0.02)
        assert u[0] == pytest.approx(-u_max, abs=1e-6)  # the input bound is active


# ---- plumbing -------------------------------------------------------------------------------

@pytest.mark.parametrize("kwargs,exc,match", [
    ({"convention": "Paper"}, ValueError, "accepted: paper, published"),
    ({"convention": None}, ValueError, "unknown cost convention None"),
    ({"convention": "literal"}, ValueError, "unknown cost convention 'literal'"),
])
def test_bad_convention(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        MpcWeights.checked(1.0, 1.0, 1.0, [0.0], n=1, d=1, **kwargs)
    with pytest.raises(exc, match=match):
        TubeMpc(_scalar_sets(None), Q=1.0, R=1.0, Q_F=1.0, goal=[0.0], period=1.0, **kwargs)


def test_weights_are_immutable():
    w = MpcWeights.checked(1.0, 1.0, 1.0, [0.0], n=1, d=1, convention="published")
    with pytest.raises(dataclasses.FrozenInstanceError):
        w.convention = "paper"


def test_from_design_passes_the_convention(pub1):
    assert TubeMpc.from_design(pub1, _sets(pub1, "untightened")).weights.convention == "published"
    lin = LinearMpc.from_design(pub1, rate_hz=10, horizon=20, tightening=False)
    assert lin._mpc.weights.convention == "published"
    paper = load_design(EXAMPLES / "example1.toml")
    assert paper.cost_convention == "paper"
    assert TubeMpc.from_design(paper, _sets(paper, "untightened")).weights.convention == "paper"


@pytest.mark.parametrize("convention", CONVENTIONS)
def test_nonlinear_mpc_stage_range_follows_the_convention(pub1, convention):
    pytest.importorskip("casadi")
    d = dataclasses.replace(pub1, cost_convention=convention)
    mpc = NonlinearMpc.from_design(d, rate_hz=2, horizon=5)
    assert mpc.weights.convention == convention
    rng = np.random.default_rng(1)
    X, U = rng.normal(size=(6, 4)), rng.normal(size=(5, 1))
    e = X - d.goal
    stages = range(6) if convention == "paper" else range(5)
    J = (sum(e[k] @ d.Q @ e[k] for k in stages) + sum(U[k] @ d.R @ U[k] for k in range(5))
         + e[5] @ d.Q_F @ e[5])
    assert mpc.cost(X, U) == pytest.approx(float(J), rel=1e-12)
