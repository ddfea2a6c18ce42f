"""The condensed planner QP on DAQP is the same QP as the sparse one on Clarabel.

Reference values come from Clarabel run to tight tolerances (``TIGHT``): at its
default tolerances Clarabel's inputs differ from the exact optimum by up to
about 5e-5 relative on these designs (the objective by about 4e-9), which is
Clarabel's accuracy, not a difference of problem. The status is compared with
the Clarabel the planner uses (default settings), since that is the one whose
status DAQP's fallback reports.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import linprog

from mrverify.control.planner import qp_dense, qp_dense_choice
from mrverify.control.planner._qp_mpc import ClarabelMpcQp, MpcWeights
from mrverify.control.planner.baselines import LinearMpc
from mrverify.control.planner.mpc_sets import MpcSets
from mrverify.control.planner.qp_dense import DaqpUnsuitable, DenseMpcQp, dense_fit, plan_violation
from mrverify.control.planner.qp_dense_choice import make_planner_qp
from mrverify.control.planner.qp_infeasible import input_bounds
from mrverify.control.planner.tube_mpc import TubeMpc
from mrverify.control.registry import build_controller
from mrverify.design import load_design
from mrverify.errors import BadInput, SolverStatus, UnsupportedDesign
from mrverify.tube.sets_for_design import compute_sets

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
TIGHT = (dict(tol_gap_abs=1e-14, tol_gap_rel=1e-14, tol_feas=1e-13, tol_ktratio=1e-12, max_iter=400),
         dict(tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12, tol_ktratio=1e-10, max_iter=400))
SAMPLES = 200

DESIGNS = {
    "example1": "segway/example1.toml",
    "example2-published": "segway/published-code/example2.toml",
    "example2": "segway/example2.toml",
    "acc": "acc/acc.toml",
    "double-integrator": "double-integrator/double-integrator.toml",
    "planar-double-integrator": "planar-double-integrator/planar-double-integrator.toml",  # d = 2
    "cart-pole": "cart-pole/cart-pole.toml",
}


def _tube_case(key):
    d = load_design(EXAMPLES / DESIGNS[key])
    s = MpcSets.coerce(compute_sets(d))
    w = MpcWeights.checked(d.Q, d.R, d.Q_F, d.goal, n=s.n, d=s.d, convention=d.cost_convention)
    return d, s, w


def _linear_case(key, rate, N, tightening):
    d = load_design(EXAMPLES / DESIGNS[key])
    m = LinearMpc.from_design(d, rate_hz=rate, horizon=N, tightening=tightening, solver="clarabel")
    return d, m.sets, m._mpc.weights


CASES = {
    **{f"tube-{k}": (lambda k=k: _tube_case(k)) for k in DESIGNS},
    "linear-example2-published-20Hz-N20": lambda: _linear_case("example2-published", 20, 20,
                                                               "design-time"),
    "linear-example1-20Hz-N100": lambda: _linear_case("example1", 20, 100, False),
}


def _box(sets, x0):
    """The bounding box of the state rows at k = 0 (or 2 max(|x0|, 1) where unbounded)."""
    G, h = sets.state_rows, sets.state_rhs[0]
    lo, hi = -2 * np.maximum(np.abs(x0), 1.0), 2 * np.maximum(np.abs(x0), 1.0)
    for i in range(sets.n):
        for sign in (1.0, -1.0):
            if not G.shape[0]:
                continue
            c = np.zeros(sets.n)
            c[i] = -sign
            r = linprog(c, A_ub=G, b_ub=h, bounds=[(None, None)] * sets.n)
            if r.status == 0:
                if sign > 0:
                    hi[i] = -r.fun
                else:
                    lo[i] = r.fun
    return lo, hi


def _starts(sets, x0, seed):
    """SAMPLES seeded states, from near the box's centre to 1.6 times its half-widths."""
    lo, hi = _box(sets, np.asarray(x0, dtype=float))
    mid, half = (lo + hi) / 2, (hi - lo) / 2
    rng = np.random.default_rng(seed)
    radius = rng.uniform(0.02, 1.6, size=(SAMPLES, 1))
    return mid + radius * half * rng.uniform(-1, 1, size=(SAMPLES, sets.n))


@pytest.mark.parametrize("case", sorted(CASES))
def test_daqp_and_clarabel_agree_on_random_starts(case):
    design, sets, weights = CASES[case]()
    planner_clarabel = ClarabelMpcQp(sets, weights)
    references = [ClarabelMpcQp(sets, weights, settings=t) for t in TIGHT]
    dense = DenseMpcQp(sets, weights)
    counts = dict(daqp=0, infeasible=0, declined=0, declined_infeasible=0, certified=0)
    for x in _starts(sets, design.initial_state, seed=7):
        ours, theirs = dense.solve(x), planner_clarabel.solve(x)
        assert (ours.ok, SolverStatus.parse(ours.status)) == \
            (theirs.ok, SolverStatus.parse(theirs.status)), (case, x, ours.note)
        if ours.solver == "certificate":
            # x_0 violates a row on x alone by more than the margin, or the least-violation
            # multipliers are a Farkas certificate: Clarabel agrees
            assert not theirs.ok, ours.note
            assert ours.note.startswith(("a constraint on x_0 alone",
                                         "daqp exit flag -1 (infeasible); infeasible by a Farkas "
                                         "certificate")), ours.note
            counts["certified"] += 1
        elif ours.solver != "daqp":
            # DAQP found it infeasible itself, x_0 violates a row on x alone (within the
            # margin), or DAQP's plan failed the recheck (declined: Clarabel decided)
            assert ours.note.endswith("; Clarabel used"), ours.note
            if ours.note.startswith("daqp plan violates"):
                counts["declined" if theirs.ok else "declined_infeasible"] += 1
            else:
                assert not theirs.ok, ours.note
                assert ours.note.startswith(("daqp exit flag -1 (infeasible)",
                                             "a constraint on x_0 alone")), ours.note
        if not theirs.ok:
            counts["infeasible"] += 1
        if ours.solver != "daqp":
            continue
        counts["daqp"] += 1
        ref = next((r for r in (q.solve(x) for q in references) if r.ok), None)
        assert ref is not None, (case, x)
        scale = max(1.0, float(np.abs(ref.v).max()))
        assert np.abs(ours.v - ref.v).max() <= 1e-6 * scale
        assert abs(ours.objective - ref.objective) <= 1e-7 * max(1.0, abs(ref.objective))
        np.testing.assert_allclose(ours.x[0], x, rtol=0, atol=1e-12)
        z = np.concatenate([ours.x.ravel(), ours.v.ravel()])
        b = np.array(dense.data.b)
        b[: sets.n] = x
        assert plan_violation(dense.data.A.toarray(), b, dense.data.n_eq, z) <= 1e-9
    # both outcomes are exercised, and DAQP answers (almost) every feasible start itself
    assert counts["daqp"] >= 15, counts
    if sets.state_rows.shape[0] or sets.terminal_rows is not None:
        assert counts["infeasible"] >= 15, counts
        # and proofs without Clarabel are too, where the input bounds the proof rests on are
        # not so loose (Example 1's, about 1e10) that no certificate's residual fits in them
        bounds = input_bounds(*dense._rows_in)
        if bounds is not None and bounds.max() < 1e6:
            assert counts["certified"] >= 0.9 * counts["infeasible"], counts
    else:
        # only input rows on v_k + K x_k with v_k free: feasible from every x. Clarabel's
        # default tolerances call a few far, badly scaled starts (plans of size ~1e6)
        # infeasible; DAQP never does (it declines those: its plan misses the 1e-9
        # recheck by roundoff, and Clarabel's status is reported as the planner's today)
        assert counts["infeasible"] == counts["declined_infeasible"], counts
    assert counts["declined"] <= 0.05 * SAMPLES, counts


def _fake_solve(model, result):
    class Fake:
        def __init__(self, inner):
            self._inner = inner

        def update(self, **kw):
            self._inner.update(**kw)

        def solve(self):
            return result(self._inner.solve())

    return Fake(model)


@pytest.fixture(scope="module")
def ex2():
    return _tube_case("example2-published")


@pytest.mark.parametrize("label, result, note", [
    ("iteration limit", lambda r: (r[0], r[1], -4, r[3]), "daqp exit flag -4 (iteration limit)"),
    ("infeasible", lambda r: (r[0], r[1], -1, r[3]), "daqp exit flag -1 (infeasible)"),
    ("unknown flag", lambda r: (r[0], r[1], -99, r[3]), "daqp exit flag -99 (unknown)"),
    ("plan off by 1e3", lambda r: (r[0] + 1e3, r[1], 1, r[3]), "daqp plan violates"),
    ("plan NaN", lambda r: (r[0] * np.nan, r[1], 1, r[3]), "daqp plan violates"),
    # feasible (no row is active at the goal) but not optimal: the KKT check catches it
    ("plan off by 1e-4 at the goal", lambda r: (r[0] + 1e-4, r[1], 1, r[3]),
     "misses the optimality"),
    ("multiplier negative", lambda r: (r[0], r[1], 1, {**r[3], "lam": r[3]["lam"] - 1.0}),
     "misses the optimality"),
    ("multiplier NaN", lambda r: (r[0], r[1], 1, {**r[3], "lam": r[3]["lam"] * np.nan}),
     "misses the optimality"),
])
def test_a_daqp_answer_not_optimal_or_infeasible_goes_to_clarabel(ex2, label, result, note):
    design, sets, weights = ex2
    x = np.array(design.goal if "goal" in label else design.initial_state, dtype=float)
    dense = DenseMpcQp(sets, weights)
    truth = ClarabelMpcQp(sets, weights).solve(x)
    assert truth.ok and dense.solve(x).solver == "daqp"  # DAQP's own answer is used
    dense._model = _fake_solve(dense._model, result)
    sol = dense.solve(x)
    assert sol.solver == "clarabel" and note in sol.note, sol.note
    assert (sol.status, sol.ok) == (truth.status, truth.ok)
    np.testing.assert_array_equal(sol.v, truth.v)


def test_warm_start_is_forgotten_on_reset(ex2):
    design, sets, _ = ex2
    mpc = TubeMpc.from_design(design, sets, solver="daqp")
    fresh = TubeMpc.from_design(design, sets, solver="daqp")
    A_bar = sets.A_K - sets.B_K @ sets.K
    starts = _starts(sets, design.initial_state, seed=3)[:20]
    for x in starts:  # a history of other states
        mpc.plan(x, 0.0)
    mpc.reset()
    x, y = np.array(design.initial_state, dtype=float), np.array(design.initial_state, dtype=float)
    for k in range(30):
        r, q = mpc.plan(x, 0.1 * k), fresh.plan(y, 0.1 * k)
        assert r.note == q.note == "solver: daqp"
        np.testing.assert_array_equal(r.v, q.v)  # bit for bit after reset
        x = A_bar @ x + sets.B_K @ r.v
        y = A_bar @ y + sets.B_K @ q.v


def test_a_probe_solve_does_not_seed_the_next_plan(ex2):
    design, sets, _ = ex2
    probed = TubeMpc.from_design(design, sets, solver="daqp")
    fresh = TubeMpc.from_design(design, sets, solver="daqp")
    x = np.array(design.initial_state, dtype=float)
    for y in _starts(sets, design.initial_state, seed=5)[:10]:
        probed.solve(y)
    r, q = probed.plan(x, 0.0), fresh.plan(x, 0.0)
    np.testing.assert_array_equal(r.v, q.v)
    np.testing.assert_array_equal(r.predicted, q.predicted)


def test_plan_reports_the_solver(ex2):
    design, sets, _ = ex2
    x = np.array(design.initial_state, dtype=float)
    r_d = TubeMpc.from_design(design, sets, solver="daqp").plan(x, 0.0)
    r_c = TubeMpc.from_design(design, sets, solver="clarabel").plan(x, 0.0)
    assert (r_d.status, r_d.note, r_d.ok) == ("optimal", "solver: daqp", True)
    assert (r_c.status, r_c.note, r_c.ok) == ("Solved", "", True)
    assert np.abs(r_d.v - r_c.v).max() <= 1e-6 * max(1.0, np.abs(r_c.v).max())


def test_auto_selection(ex2, monkeypatch):
    design, sets, weights = ex2
    assert TubeMpc.from_design(design, sets).solver == "daqp"
    assert TubeMpc.from_design(design, sets, solver="clarabel").solver == "clarabel"
    assert TubeMpc.from_design(design, sets, backend="cvxpy").solver == "cvxpy"
    big = LinearMpc.from_design(load_design(EXAMPLES / DESIGNS["example1"]), rate_hz=100,
                                horizon=500, tightening=False)
    assert big.solver == "clarabel"  # 501 inputs > MAX_VARIABLES
    pub2 = load_design(EXAMPLES / DESIGNS["example2-published"])
    wide = LinearMpc.from_design(pub2, rate_hz=100, horizon=100, tightening="design-time")
    assert wide.solver == "clarabel"  # 101 x 1002 > AUTO_MAX_WORK: Clarabel measured faster
    assert LinearMpc.from_design(pub2, rate_hz=100, horizon=100, tightening="design-time",
                                 solver="daqp").solver == "daqp"
    monkeypatch.setitem(sys.modules, "daqp", None)  # import daqp raises ImportError
    assert not qp_dense_choice.daqp_installed()
    assert TubeMpc.from_design(design, sets).solver == "clarabel"
    with pytest.raises(ImportError):
        TubeMpc.from_design(design, sets, solver="daqp")
    with pytest.raises(UnsupportedDesign, match="key 'solver'.*daqp"):
        build_controller(design, "linear-mpc", solver="daqp")


@pytest.mark.parametrize("backend, solver, exc, match", [
    ("clarabel", "osqp", ValueError, "unknown MPC solver 'osqp'; accepted: auto, clarabel, daqp"),
    ("clarabel", None, ValueError, "unknown MPC solver None"),
    ("cvxpy", "daqp", ValueError, "solver='daqp' needs backend='clarabel'"),
    ("scs", "auto", ValueError, "unknown MPC backend 'scs'"),
])
def test_bad_solver_options(ex2, backend, solver, exc, match):
    _, sets, weights = ex2
    with pytest.raises(exc, match=match):
        make_planner_qp(backend, solver, sets, weights)


@pytest.mark.parametrize("solver, exc, match", [
    ("osqp", BadInput, "solver 'osqp': expected one of auto, clarabel, daqp"),
    ("", BadInput, "solver '': expected one of"),
])
def test_build_controller_rejects_bad_solver(solver, exc, match):
    design = load_design(EXAMPLES / DESIGNS["example1"])
    with pytest.raises(exc, match=match):
        build_controller(design, "proposed", solver=solver)


def test_explicit_daqp_on_a_qp_it_does_not_take():
    design = load_design(EXAMPLES / DESIGNS["example1"])
    with pytest.raises(DaqpUnsuitable, match="501 inputs > 400"):
        LinearMpc.from_design(design, rate_hz=100, horizon=500, tightening=False, solver="daqp")
    with pytest.raises(UnsupportedDesign, match="key 'solver'.*501 inputs"):
        build_controller(design, "linear-mpc", rate_hz=100, horizon=500, solver="daqp")


def test_dense_fit_rejects_a_singular_hessian(ex2):
    _, sets, weights = ex2
    singular = MpcWeights.checked(weights.Q, np.zeros_like(weights.R), weights.Q_F, weights.goal,
                                  n=sets.n, d=sets.d, convention="paper")
    fits, why = dense_fit(ClarabelMpcQp(sets, singular).data, sets)
    assert not fits and "not positive definite" in why
    assert make_planner_qp("clarabel", "auto", sets, singular).solver == "clarabel"


@pytest.mark.parametrize("A, b, n_eq, z, expected", [
    ([[1.0, 0.0], [0.0, 1.0]], [1.0, 0.5], 1, [1.0, 1.5], 1 / 3),    # inequality 1.0 over 3
    ([[1.0, 0.0], [0.0, 1.0]], [1.0, 0.5], 1, [1.0, 0.2], 0.0),      # satisfied
    ([[2.0, 0.0], [0.0, 1.0]], [1.0, 0.5], 1, [0.0, 0.0], 0.5),      # equality |0 - 1| over 2
    ([[1.0, 0.0], [0.0, 1.0]], [1.0, 0.5], 1, [-1.0, 0.5], 2 / 3),   # equality |-1 - 1| over 3
    ([[1.0], [1.0]], [1.0, 0.5], 1, [np.nan], np.nan),               # NaN is no solution
    ([[1.0, 0.0], [0.0, 1.0]], [0.0, 0.0], 0, [-3.0, -1.0], 0.0),    # both inequalities hold
])
def test_plan_violation_known_answers(A, b, n_eq, z, expected):
    got = plan_violation(np.array(A), np.array(b), n_eq, np.array(z))
    if np.isnan(expected):
        assert np.isnan(got) and not got <= qp_dense.FEASIBILITY_TOL
    else:
        assert got == pytest.approx(expected, abs=1e-15)


PAPER = {"example1": "segway/example1.toml", "example2": "segway/example2.toml",
         "example2-published": "segway/published-code/example2.toml"}


@pytest.mark.parametrize("controller", ["proposed", "linear-mpc"])
@pytest.mark.parametrize("key", sorted(PAPER))
def test_closed_loop_with_daqp_follows_the_clarabel_one(key, controller):
    from mrverify.loop.hybrid import simulate

    design = load_design(EXAMPLES / PAPER[key])
    runs = {}
    for solver in ("clarabel", "daqp"):
        planner, low, _ = build_controller(design, controller, solver=solver)
        runs[solver] = simulate(design, planner, low)
    ref, ours = runs["clarabel"], runs["daqp"]
    assert ours.x.shape == ref.x.shape
    assert set(ours.plan_note[ours.plan_ok]) == {"solver: daqp"}
    np.testing.assert_array_equal(ours.plan_ok, ref.plan_ok)
    assert np.abs(ours.x - ref.x).max() <= 1e-6
    # the planner inputs differ by Clarabel's default accuracy (measured up to 3.2e-6 on
    # the published Example 2; the random-start test compares with a tight Clarabel)
    assert np.abs(ours.v_plan - ref.v_plan).max() <= 1e-5


def _exact(a):
    from fractions import Fraction

    import flint

    def q(v):
        f = Fraction(float(v))
        return flint.fmpq(f.numerator, f.denominator)

    a = np.atleast_2d(np.asarray(a, dtype=float))
    return flint.fmpq_mat(a.shape[0], a.shape[1], [q(v) for v in a.ravel()])


@pytest.mark.parametrize("case", ["tube-example2-published", "tube-acc", "tube-double-integrator"])
def test_daqp_answer_is_the_exact_kkt_point_of_its_active_set(case):
    """DAQP's active set, solved as a KKT system in rationals (python-flint) on the float
    data DAQP was given: the multipliers are >= 0 exactly and the point meets every row
    exactly or within DAQP's primal tolerance 1e-11 (then the exact optimum has that row
    active too); DAQP's V is within 1e-9 of that point."""
    design, sets, weights = CASES[case]()
    dense = DenseMpcQp(sets, weights)
    H, G = dense._H, dense._G
    nV = H.shape[0]
    checked = exactly_feasible = 0
    for x in _starts(sets, design.initial_state, seed=11)[:40]:
        sol = dense.solve(x, warm=False)
        if sol.solver != "daqp":
            continue
        fb = dense._FE @ x + dense._fb0
        f, bu = fb[:nV], fb[nV:]
        dense._model.update(f=f, bupper=bu, sense=dense._sense0)
        V, _, flag, info = dense._model.solve()
        assert flag == 1
        act = np.flatnonzero(np.asarray(info["lam"]) != 0.0)
        k = nV + act.size
        K = np.zeros((k, k))
        K[:nV, :nV], K[:nV, nV:], K[nV:, :nV] = H, G[act].T, G[act]
        Kq = _exact(K)
        if Kq.rank() < k:
            continue  # degenerate active set: not decided here
        rhs = _exact(np.concatenate([-f, bu[act]]).reshape(-1, 1))
        w = Kq.solve(rhs)
        Vq = _exact(np.zeros((nV, 1)))
        for i in range(nV):
            Vq[i, 0] = w[i, 0]
        assert all(w[nV + j, 0] >= 0 for j in range(act.size))            # dual feasible
        slack = _exact(bu.reshape(-1, 1)) - _exact(G) * Vq
        # primal feasible exactly, or within DAQP's primal tolerance 1e-11 (unit rows)
        worst = min(slack[i, 0] for i in range(G.shape[0]))
        exactly_feasible += worst >= 0
        assert worst >= 0 or float(worst) >= -1e-11, float(worst)
        exact_v = np.array([float(w[i, 0]) for i in range(nV)])
        assert np.abs(V - exact_v).max() <= 1e-9 * max(1.0, np.abs(exact_v).max())
        np.testing.assert_array_equal(V, sol.v.ravel())
        checked += 1
    assert checked >= 10, (checked, exactly_feasible)


@pytest.mark.parametrize("case", ["tube-example2-published", "tube-planar-double-integrator"])
def test_the_compiled_recheck_is_the_numpy_one(case):
    """The recheck compiled by numba and run by numpy: the same answers, bit for bit."""
    pytest.importorskip("numba")
    design, sets, weights = CASES[case]()
    compiled, plain = DenseMpcQp(sets, weights), DenseMpcQp(sets, weights, compiled=False)
    assert compiled._kernels[1] is not plain._kernels[1]
    for x in _starts(sets, design.initial_state, seed=13)[:80]:
        a, b = compiled.solve(x), plain.solve(x)
        assert (a.status, a.ok, a.solver, a.note) == (b.status, b.ok, b.solver, b.note)
        if a.ok:
            np.testing.assert_array_equal(a.v, b.v)
            np.testing.assert_array_equal(a.x, b.x)
            assert a.objective == b.objective


def test_a_recheck_numba_cannot_compile_or_cache_runs_in_numpy(monkeypatch):
    """No locator for numba's cache (a read-only install) must not fail a planner: the
    recheck falls back to the numpy functions, which compute the same."""
    numba = pytest.importorskip("numba")
    from mrverify.control.planner import _qp_dense_kernel as k

    def refuse(**opts):
        raise RuntimeError("cannot cache function: no locator available")

    monkeypatch.setattr(numba, "njit", refuse)
    k.kernels.cache_clear()
    try:
        assert k.kernels(True) == (k.data, k.recheck)
    finally:
        k.kernels.cache_clear()
    monkeypatch.undo()
    assert k.kernels(True)[1] is not k.recheck            # compiled again once numba works
