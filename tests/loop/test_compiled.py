"""The compiled low-level flow (numba) against the scalar loop, signal by signal."""

from __future__ import annotations

import functools
import hashlib
import json
import logging
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mrverify.control.low_level.cbf_qp import CbfQp
from mrverify.control.registry import build_controller
from mrverify.design import load_design
from mrverify.errors import UsageError
from mrverify.loop import compiled
from mrverify.loop.hybrid import simulate
from mrverify.loop.integrate import PlanningFlow, make_step
from tests.loop._compare import assert_same
from tests.loop._doubles import EX1_TEXT, FixedPlanner, ProtocolOnly, variant

pytest.importorskip("numba")

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
PUB = EXAMPLES / "segway" / "published-code"




def both(design, make_planner, low, **kw):
    """(python run, numba run) of the same loop; the planner is rebuilt for each."""
    return (simulate(design, make_planner(), low, engine="python", **kw),
            simulate(design, make_planner(), low, engine="numba", **kw))


@pytest.mark.parametrize("path, duration", [
    (EXAMPLES / "segway" / "example1.toml", 6.0),
    (PUB / "example2.toml", 5.0),
    (EXAMPLES / "acc" / "acc.toml", 5.0),                 # two CBF rows (h_x, h_e), bounded U
    (EXAMPLES / "cart-pole" / "cart-pole.toml", 3.0),
    (EXAMPLES / "assumption2" / "di-positive-bounded-margin.toml", 3.0),   # margin 0.2
])
def test_proposed_loop_is_the_same_trajectory(path, duration):
    design = load_design(path)
    planner, low, _ = build_controller(design, "proposed")

    def fresh():
        planner.reset()
        return planner

    ref, run = both(design, fresh, low, duration=duration)
    assert len(ref.t) == int(round(duration / design.low_level_period))
    assert ref.qp_ok.all() and np.isfinite(ref.gamma).all()
    assert_same(ref, run)


def test_a_binding_sampled_data_margin_is_in_the_kernel():
    path = EXAMPLES / "assumption2"
    design = load_design(path / "di-positive-bounded-margin.toml")
    low, plain = CbfQp.from_design(design), CbfQp.from_design(design, margin=0.0)
    assert (low.margin, plain.margin) == (0.2, 0.0)
    offset = np.array([0.0, 0.66])                     # h_e = 0.129 after each reset: the row binds
    x0 = np.array([-0.5, 0.2])
    ref, run = both(design, lambda: FixedPlanner(0.1, [0.3], offset=offset), low, duration=0.5, x0=x0)
    assert_same(ref, run)
    other = simulate(design, FixedPlanner(0.1, [0.3], offset=offset), plain, duration=0.5, x0=x0,
                     engine="numba")
    assert np.max(np.abs(other.u - run.u)) > 1e-3


def test_non_optimal_qp_events_are_the_same():
    design = variant(EX1_TEXT, ('U = "unbounded"', 'U = { lower = [-0.01], upper = [0.01] }'))
    low = CbfQp.from_design(design)
    ref, run = both(design, lambda: FixedPlanner(0.5, 20.0), low, duration=1.0)
    bad = np.flatnonzero(~ref.qp_ok)
    assert bad.size > 100 and set(ref.qp_status[bad].tolist()) == {"infeasible"}
    assert len(run.events_of("qp_infeasible")) == bad.size
    assert np.all(np.abs(run.u) <= 0.01 + 1e-15)
    assert_same(ref, run)


@pytest.mark.parametrize("with_qp", [True, False])
def test_a_run_that_goes_non_finite_stops_at_the_same_sample(with_qp, ex1, caplog):
    low = CbfQp.from_design(ex1) if with_qp else None
    with caplog.at_level(logging.WARNING, logger="mrverify.loop.hybrid"):
        ref, run = both(ex1, lambda: FixedPlanner(0.5, [1e300]), low, duration=1.0)
    assert run.stopped and 0 < len(run.t) < 500 and run.events[-1].kind == "nonfinite_state"
    assert not np.all(np.isfinite(run.x_end)) and np.all(np.isfinite(run.x))
    assert_same(ref, run)
    np.testing.assert_array_equal(np.isnan(ref.x_end), np.isnan(run.x_end))


def test_a_qp_that_overflows_is_nonfinite_on_both_paths(ex1):
    """x_bar 1e160 away: Python's ``**`` raises OverflowError, numba gives inf; both say nonfinite."""
    low = CbfQp.from_design(ex1)
    offset = np.array([1e160, 0.0, 0.0, 0.0])
    ref, run = both(ex1, lambda: FixedPlanner(0.5, [0.1], offset=offset), low, duration=0.7)
    assert set(run.qp_status.tolist()) == {"nonfinite"} and np.isnan(run.gamma).all()
    assert len(run.events_of("qp_nonfinite")) == 700 and (run.u == 0.0).all()
    assert_same(ref, run)


def test_baseline_without_low_level_with_planner_failures():
    design = load_design(PUB / "example2.toml")
    planner, low, _ = build_controller(design, "linear-mpc")
    assert low is None

    def fresh():
        planner.reset()
        return planner

    ref, run = both(design, fresh, None, duration=1.0)
    assert ref.events_of("planner_failure") and (run.u == 0.0).all()
    assert_same(ref, run)


def test_euler10(ex1):
    low = CbfQp.from_design(ex1)
    ref, run = both(ex1, lambda: FixedPlanner(0.5, lambda k: [0.4, -0.2][k % 2]), low,
                    duration=1.5, integrator="euler10")
    assert run.integrator == "euler10" and len(run.t) == 1500
    assert_same(ref, run)


def test_auto_uses_the_kernel_once_compiled(ex1, monkeypatch):
    low = CbfQp.from_design(ex1)
    kern = compiled.kernel(ex1, low)
    calls = []
    original = compiled.Kernel.batch_flow

    def spy(self, *a, **k):
        calls.append(self)
        return original(self, *a, **k)

    monkeypatch.setattr(compiled.Kernel, "batch_flow", spy)
    traj = simulate(ex1, FixedPlanner(0.5, 0.0), low, duration=1.2)
    assert calls == [kern] * 3 and len(traj.t) == 1200
    calls.clear()
    simulate(ex1, FixedPlanner(0.5, 0.0), low, duration=1.2, engine="python")
    assert calls == []


def test_disturbance_enters_the_plant_only():
    """``batch_flow`` with D against a scalar reference: QP at v, plant at u + (v + d)."""
    design = load_design(EXAMPLES / "segway" / "example1.toml")
    low = CbfQp.from_design(design)
    kern = compiled.kernel(design, low)
    step = make_step(design)
    flow = PlanningFlow(design.A, design.B, design.low_level_period, 500)
    X0 = np.array([[0.0, 0.05, 0.0, 0.0], [0.1, -0.2, 0.05, 0.0], [0.0, 0.0, 0.02, 0.1]])
    V = np.array([[0.3], [-0.5], [0.0]])
    D = np.array([[0.0], [2.0], [-1.5]])
    XBAR = np.stack([flow.sequence(X0[b], V[b]) for b in range(3)])
    log = kern.batch_flow(X0, XBAR, V, D, steps=400)
    assert log.x.shape == (3, 400, 4) and log.stop.tolist() == [400] * 3
    for b in range(3):
        x, v, d = tuple(X0[b].tolist()), float(V[b, 0]), float(D[b, 0])   # Python floats
        for j in range(400):
            u, gamma, code = low.solve_flat(x + tuple(XBAR[b, j].tolist()) + (v,))
            assert (log.u[b, j, 0], log.gamma[b, j], log.code[b, j]) == (u[0], gamma, code)
            assert log.x[b, j].tolist() == list(x)
            x = step(x, (u[0] + (v + d),))
        assert log.x_end[b].tolist() == list(x)
    assert np.abs(log.x_end[1] - log.x_end[0]).max() > 1e-3


@pytest.mark.parametrize("bad, match", [
    (dict(steps=0), "steps must be 1 to 2"),
    (dict(steps=3), "steps must be 1 to 2"),
])
def test_batch_flow_refuses_steps_outside_the_period(bad, match, ex1):
    kern = compiled.kernel(ex1, CbfQp.from_design(ex1))
    with pytest.raises(ValueError, match=match):
        kern.batch_flow(np.zeros((1, 4)), np.zeros((1, 3, 4)), np.zeros((1, 1)), **bad)


def _osqp_low():
    design = load_design(EXAMPLES / "planar-double-integrator" / "planar-double-integrator.toml")
    return design, CbfQp.from_design(design)


@pytest.mark.parametrize("case, reason", [
    ("protocol", "not a closed-form CbfQp"),
    ("osqp", "solver 'osqp' (d = 2): only the one-input closed form"),
    ("integrator", "integrator 'rk45' is not one of rk4, euler10"),
    ("no-numba", "numba is not installed"),
])
def test_where_the_kernel_does_not_apply(case, reason, ex1, monkeypatch, caplog):
    design, low, integrator = ex1, CbfQp.from_design(ex1), "rk4"
    if case == "protocol":
        low = ProtocolOnly(low)
    elif case == "osqp":
        design, low = _osqp_low()
    elif case == "integrator":
        integrator = "rk45"
    else:
        monkeypatch.setitem(sys.modules, "numba", None)
    ok, why = compiled.available(design, low, integrator)
    assert not ok and reason in why
    if case == "integrator":
        return                                  # simulate refuses the integrator itself
    planner = FixedPlanner(design.planner_period, [0.0] * design.d)
    with pytest.raises(UsageError, match="engine 'numba': .*" + reason.split("(")[0].strip()):
        simulate(design, planner, low, duration=0.2, engine="numba")
    with caplog.at_level(logging.DEBUG, logger="mrverify.loop"):
        traj = simulate(design, planner, low, duration=0.2, engine="auto")
    assert len(traj.t) == 200 and reason.split("(")[0].strip() in caplog.text


def test_unknown_engine_is_refused(ex1):
    with pytest.raises(ValueError, match="engine must be 'auto', 'python' or 'numba', got 'jit'"):
        simulate(ex1, FixedPlanner(0.5, 0.0), None, duration=0.1, engine="jit")


_VALUES = st.one_of(st.sampled_from([0.0, -0.0, 1.0, -1.0, 2.0, -2.0, 0.5, 1e-300, -1e300]),
                    st.floats(-1e3, 1e3, allow_nan=False))


@functools.cache
def _pair(name: str):
    """ACC: two CBF rows, U = [-0.87, 0.87]; Segway Example 1: one row, U unbounded."""
    path = {"acc": EXAMPLES / "acc" / "acc.toml", "segway": EXAMPLES / "segway" / "example1.toml"}
    design = load_design(path[name])
    low = CbfQp.from_design(design)
    module = compiled.kernel(design, low).module
    assert (module.M, module.ULO, module.UHI) == ((2, -0.87, 0.87) if name == "acc"
                                                  else (1, -math.inf, math.inf))
    return low, module


@pytest.fixture(scope="module", params=["acc", "segway"])
def qp_pair(request):
    return _pair(request.param)


@given(st.lists(_VALUES, min_size=6, max_size=6))
def test_closed_form_is_the_python_one_statement_for_statement(qp_pair, vals):
    """Random (a_V, b_V, rows) with zeros, ties and huge entries: u, gamma and code bit for bit."""
    low, module = qp_pair
    vals = vals[:2 + 2 * module.M]
    tail = (1.0,) * (3 if module.M == 2 else 2)                   # V, h_e (, h_x)
    reference = CbfQp(low.rows, lambda *a: (*vals, *tail), c1=low.c1, A_U=low.A_U,
                      b_U=low.b_U, solver="closed_form")
    (u,), gamma, code = reference.solve_flat(())
    ra, rb = np.array(vals[2::2]), np.array(vals[3::2])
    got = module._qp(vals[0], vals[1], ra, rb)
    assert got[2] == code and _same_float(got[0], u) and _same_float(got[1], gamma)


def _same_float(a: float, b: float) -> bool:
    """Equal with the same sign of zero, or both NaN."""
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)


_CACHE_PROBE = """
import json, sys
from mrverify.design import load_design
from mrverify.control.low_level.cbf_qp import CbfQp
from mrverify.loop import compiled
design = load_design(sys.argv[1])
k = compiled.kernel(design, CbfQp.from_design(design))
stats = k.module.flow.stats
print(json.dumps([str(k.path), sum(stats.cache_hits.values()), sum(stats.cache_misses.values())]))
"""


def test_kernel_is_cached_by_sha256_and_reused_by_another_process(tmp_path):
    env = {**os.environ, "MRVERIFY_CACHE_DIR": str(tmp_path)}
    design = str(EXAMPLES / "scalar" / "scalar.toml")

    def probe():
        out = subprocess.run([sys.executable, "-c", _CACHE_PROBE, design], env=env, cwd=ROOT,
                             capture_output=True, text=True, timeout=300, check=True)
        return json.loads(out.stdout.strip().splitlines()[-1])

    path, hits, misses = probe()
    path = Path(path)
    assert path.parent == tmp_path / "kernels" and (hits, misses) == (0, 1)
    assert path.name == f"k_{hashlib.sha256(path.read_bytes()).hexdigest()}.py"
    assert list((path.parent / "__pycache__").glob(f"{path.stem}.flow-*.nbi"))
    again, hits, misses = probe()
    assert again == str(path) and (hits, misses) == (1, 0)


@pytest.mark.parametrize("vals, code", [
    ([1.0, -2.0, 1.0, -1.0, -1.0, -1.0], 1),      # u <= -1 and u >= 1: relaxed to the crossing
    ([1.0, -2.0, 0.0, -1.0, 1.0, 0.5], 1),        # a = 0, b < 0: a floor no u removes
    ([0.5, 3.0, 2.0, -5.0, -1.0, 0.2], 1),        # u <= -2.5 against U's lower end -0.87
    ([1.0, -2.0, 1.0, 0.5, -1.0, 0.5], 0),        # feasible, clipped at u = 0.5
    ([-0.0, 0.0, 0.0, 0.0, -0.0, -0.0], 0),       # signed zeros everywhere
])
def test_closed_form_table(vals, code):
    low, module = _pair("acc")
    reference = CbfQp(low.rows, lambda *a: (*vals, 1.0, 1.0, 1.0), c1=low.c1, A_U=low.A_U,
                      b_U=low.b_U, solver="closed_form")
    (u,), gamma, ref_code = reference.solve_flat(())
    got = module._qp(vals[0], vals[1], np.array(vals[2::2]), np.array(vals[3::2]))
    assert ref_code == code == got[2] and _same_float(got[0], u) and _same_float(got[1], gamma)
    assert -0.87 <= got[0] <= 0.87


def test_powers_are_the_c_library_ones_bit_for_bit():
    """``_sq`` (product where provably equal, else pow) and ``_pow`` against CPython's ``**``."""
    _, module = _pair("segway")
    rng = np.random.default_rng(7)
    xs = np.concatenate([rng.normal(0.0, 1.0, 60000), rng.normal(0.0, 1e5, 20000),
                         10.0 ** rng.uniform(-150, 150, 20000), [0.0, -0.0, 1.0, -3.0, 1e-300]])
    xs = xs * np.where(rng.random(xs.size) < 0.5, -1.0, 1.0)
    squares = [module._sq(x) for x in xs.tolist()]
    assert sum(s != x**2 for s, x in zip(squares, xs.tolist(), strict=True)) == 0
    pow_ = module._pow                  # an external function: callable from compiled code
    from numba import njit

    @njit
    def cube(x):
        return pow_(x, 3.0)

    cubes = [cube(x) for x in xs[:20000].tolist()]
    assert sum(c != x**3 for c, x in zip(cubes, xs[:20000].tolist(), strict=True)) == 0


def test_an_unwritable_cache_is_a_usage_error_for_numba_and_python_for_auto(monkeypatch, tmp_path,
                                                                             caplog):
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("")
    monkeypatch.setenv("MRVERIFY_CACHE_DIR", str(blocker))
    design = variant(EX1_TEXT, ("c1 = 0.01", "c1 = 0.0125"))       # a kernel no other test built
    low = CbfQp.from_design(design)
    with pytest.raises(UsageError, match="engine 'numba': the kernel did not build: "):
        simulate(design, FixedPlanner(0.5, 0.0), low, duration=0.1, engine="numba")
    with caplog.at_level(logging.DEBUG, logger="mrverify.loop"):
        traj = simulate(design, FixedPlanner(0.5, 0.0), low, duration=0.1)
    assert len(traj.t) == 100 and "not compiled yet" in caplog.text
    assert blocker.read_text() == ""
