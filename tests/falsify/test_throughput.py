"""Campaign engine: "auto" is the compiled flow where it applies; the report is the same
serial and on 2 workers for a given engine, and agrees across engines to 1e-9."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import pytest

from mrverify.design import load_design
from mrverify.errors import UsageError
from mrverify.falsify.campaign import run_campaign
from mrverify.falsify.evaluate import campaign_engine

ROOT = Path(__file__).resolve().parents[2] / "examples"
EX2 = str(ROOT / "segway" / "published-code" / "example2.toml")
DI = ROOT / "double-integrator" / "double-integrator.toml"
NUMBA = importlib.util.find_spec("numba") is not None
needs_numba = pytest.mark.skipif(not NUMBA, reason="numba not installed (extra 'fast')")


def _variant(tmp_path, table: str) -> str:
    path = tmp_path / "di-uncertain.toml"
    path.write_text(DI.read_text() + "\n[uncertainty]\n" + table + "\n")
    return str(path)


def _margins(report) -> list[tuple[int, str, float]]:
    return [(t.index, p, m.margin) for t in report.trials
            for p, m in sorted(t.robustness.properties.items())]


@pytest.mark.parametrize("controller", ["proposed", "linear-mpc"])
def test_auto_is_numba_where_the_kernel_applies(controller):
    design = load_design(EX2)
    assert campaign_engine(design, controller, "auto") == ("numba" if NUMBA else "python")
    assert campaign_engine(design, controller, "python") == "python"


@pytest.mark.parametrize("table", [
    "sensor_noise = { lower = [-0.01, -0.01], upper = [0.01, 0.01] }",
    "low_level_jitter = 0.0002",
])
def test_auto_is_python_for_noise_or_jitter_and_numba_is_refused(tmp_path, table):
    design = load_design(_variant(tmp_path, table))
    assert campaign_engine(design, "proposed", "auto") == "python"
    with pytest.raises(UsageError, match="engine numba: .*(numba|noise)"):
        campaign_engine(design, "proposed", "numba")


@pytest.mark.parametrize("bad", ["Auto", "compiled", "", "numba "])
def test_an_unknown_engine_is_usage_error(bad):
    with pytest.raises(UsageError, match="engine: expected one of auto, python, numba"):
        campaign_engine(load_design(DI), "proposed", bad)


@needs_numba
def test_campaign_reports_its_engine_same_serial_and_on_two_workers():
    kw = dict(controller="proposed", trials=8, seed=4, batch=4, duration=0.5, optimiser="none")
    serial = run_campaign(EX2, **kw)
    pool = run_campaign(EX2, workers=2, **kw)
    assert serial.setup.engine == pool.setup.engine == "numba"
    assert [t.digest for t in serial.trials] == [t.digest for t in pool.trials]
    assert _margins(serial) == _margins(pool)


@needs_numba
def test_numba_and_python_campaigns_agree_to_1e9():
    kw = dict(controller="proposed", trials=6, seed=7, batch=3, duration=0.5, optimiser="none")
    fast = run_campaign(EX2, engine="numba", **kw)
    slow = run_campaign(EX2, engine="python", **kw)
    assert (fast.setup.engine, slow.setup.engine) == ("numba", "python")
    assert [t.inputs for t in fast.trials] == [t.inputs for t in slow.trials]
    a, b = _margins(fast), _margins(slow)
    assert [k[:2] for k in a] == [k[:2] for k in b] and len(a) == 6 * 4
    # equal (infinite margins included) or within 1e-9
    assert all(x[2] == y[2] or abs(x[2] - y[2]) <= 1e-9 for x, y in zip(a, b, strict=True))
    assert sum(math.isfinite(x[2]) for x in a) >= 12


def _args(**kw):
    import argparse

    base = dict(controller="proposed", falsify=2, seed=0, workers=1, dask=None,
                falsify_duration=0.2, junit=None, falsify_json=None, counterexamples=".",
                engine="auto")
    return argparse.Namespace(**{**base, **kw})


@pytest.mark.parametrize("engine", ["python"] + (["numba"] if NUMBA else []))
def test_check_falsify_engine_option_reaches_the_report(tmp_path, capsys, engine):
    from mrverify.commands.falsify import run_falsify

    data, code = run_falsify(_args(engine=engine, counterexamples=str(tmp_path)), str(DI), 0)
    assert data["engine"] == engine and data["trials_run"] == 2 and code in (0, 1)
    assert f"engine {engine}" in capsys.readouterr().out


def test_engine_numba_where_the_kernel_does_not_apply_is_usage_error(tmp_path):
    from mrverify.commands.falsify import run_falsify

    planar = ROOT / "planar-double-integrator" / "planar-double-integrator.toml"
    with pytest.raises(UsageError, match="engine numba: .*(numba|solver)"):
        run_falsify(_args(engine="numba", counterexamples=str(tmp_path)), str(planar), 0)
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("bad", ["compiled", "NUMBA"])
def test_check_refuses_an_unknown_engine_exit_2(bad, capsys):
    from mrverify.cli import main

    with pytest.raises(SystemExit) as exc:
        main(["check", "x.json", "--falsify", "2", "--engine", bad])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "--engine" in err and "Traceback" not in err


@pytest.mark.parametrize("path, count", [(EX2, 40), (str(ROOT / "cart-pole" / "cart-pole.toml"), 20)])
def test_decode_with_the_quick_daqp_test_is_the_bisection_on_the_full_test(path, count):
    from mrverify.falsify.attack import AttackSpace
    from mrverify.falsify.campaign import _random_theta
    from mrverify.falsify.evaluate import Evaluator, Setup, default_attacked

    ev = Evaluator(Setup(path, "proposed", 1.0, 1, 1e-6, default_attacked("proposed")))
    space = ev.space
    assert space._quick is not None                  # the tube MPC on DAQP
    calls = {"full": 0, "quick": 0}

    def counted(name, fn):
        def call(x):
            calls[name] += 1
            return fn(x)
        return call

    fast = AttackSpace(space.design, counted("full", space._feasible), resets=space.resets,
                       errors=space.errors, quick=counted("quick", space._quick))
    full_only = {"full": 0}

    def full(x):
        full_only["full"] += 1
        return space._feasible(x)

    slow = AttackSpace(space.design, full, resets=space.resets, errors=space.errors)
    calls["full"] = full_only["full"] = 0           # the centres' checks
    thetas = [_random_theta(3, i, space.dim) for i in range(count)]
    assert [fast.decode(t) for t in thetas] == [slow.decode(t) for t in thetas]
    # a start asks the full test for raw and the nearest refused start (twice), or once more
    # per bisection step where DAQP refused a start Clarabel solves (Example 2: 1 of 40)
    assert calls["quick"] > 0 and 3 * calls["full"] < full_only["full"], (calls, full_only)


def test_daqp_probe_without_fallback_never_calls_clarabel_and_agrees_where_solved(monkeypatch):
    import numpy as np

    from mrverify.control.registry import build_controller

    design = load_design(EX2)
    planner = build_controller(design, "proposed", solver="daqp")[0]
    inside, outside = np.zeros(4), np.array([9.0, 4.0, 0.7, 30.0])
    full = planner.solve(inside)
    assert planner.solve(outside).status == "PrimalInfeasible"     # Clarabel's answer
    monkeypatch.setattr(planner._qp, "_clarabel", lambda *a: pytest.fail("Clarabel called"))
    quick = planner.solve(inside, fallback=False)
    assert quick.ok and quick.solver == "daqp" and np.array_equal(quick.v, full.v)
    refused = planner.solve(outside, fallback=False)
    assert (refused.ok, refused.status, refused.solver) == (False, "not solved by daqp", "daqp")
    assert "daqp exit flag" in refused.note and refused.v is None


@pytest.mark.parametrize("solver", ["clarabel", "daqp"])
def test_a_cloned_planner_keeps_its_solver(solver):
    from mrverify.control.registry import build_controller
    from mrverify.design import load_design
    from mrverify.falsify.evaluate import _clone

    design = load_design(EX2)
    planner = build_controller(design, "proposed", solver=solver)[0]
    assert planner.solver == solver
    assert _clone(planner, design, "proposed").solver == solver


@pytest.mark.parametrize("path, count", [(EX2, 60), (str(ROOT / "cart-pole" / "cart-pole.toml"), 20)])
def test_decode_on_the_linear_program_reaches_the_boundary_the_bisection_approaches(path, count):
    """With the planner's LP for the boundary, every start is admissible (X_d, and DAQP's
    verified optimum from it) and lies on its segment at least as far out as the bisection's
    start, to within the bisection's 2**-20."""
    import numpy as np

    from mrverify.falsify.attack import AttackSpace
    from mrverify.falsify.campaign import _random_theta
    from mrverify.falsify.evaluate import Evaluator, Setup, default_attacked

    ev = Evaluator(Setup(path, "proposed", 1.0, 1, 1e-6, default_attacked("proposed")))
    space = ev.space
    assert space._boundary is not None                # the tube MPC on DAQP
    used = {"lp": 0}
    lp = space._boundary

    def counted(*a):
        t = lp(*a)
        used["lp"] += t is not None
        return t

    fast = AttackSpace(space.design, space._feasible, resets=space.resets, errors=space.errors,
                       quick=space._quick, boundary=counted)
    slow = AttackSpace(space.design, space._feasible, resets=space.resets, errors=space.errors,
                       quick=space._quick)
    further = 0
    for i in range(count):
        th = np.array(_random_theta(5, i, space.dim))
        a, b = np.array(fast.decode(th).x0), np.array(slow.decode(th).x0)
        assert fast._in_X_d_S_x(a) and space._quick(a)
        raw = space.lo + th[:space.n] * (space.hi - space.lo)
        d = raw - space.centre
        ta, tb = (float((x - space.centre) @ d / (d @ d)) if d @ d else 1.0 for x in (a, b))
        assert ta >= tb - 2.0 ** -20, (i, ta, tb)
        further += ta > tb
    assert used["lp"] >= count // 4 and further >= 1, (used, further)
