"""Issue 7: design files are a trust boundary.

Every payload and every reproduction of the issue is a table row, run through
the CLI (``mrverify sets``) in a temporary working directory: each is exit 2
with one line naming the key, no traceback, and leaves no file behind (in
particular no ``pwned``); or, where the input is valid, it computes.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from mrverify.cli import main

ROOT = Path(__file__).resolve().parents[2]
EX1 = (ROOT / "examples" / "segway" / "example1.toml").read_text()
PUB1 = (ROOT / "examples" / "segway" / "published-code" / "example1.toml").read_text()

TOUCH = "__import__('os').system('touch pwned')"
PAYLOADS = [
    "0*Symbol.__new__.__globals__['__builtins__']['__import__']('os').system('touch pwned') + v_x",
    "0*sin.eval.__globals__['__builtins__']['__import__']('os').system('touch pwned') + v_x",
    "0*[c for c in ().__class__.__base__.__subclasses__() if c.__name__ == 'Popen'][0]"
    "(['touch', 'pwned']) + v_x",
    "0*(lambda: __import__('os').system('touch pwned'))() + v_x",
    f"0*{TOUCH} + v_x",
    "0*eval(\"__import__('os').system('touch pwned')\") + v_x",
    "0*exec(\"open('pwned', 'w')\") + v_x",
    "0*open('pwned', 'w').close() + v_x",
    "0*getattr(v_x, '__class__') + v_x",
    "0*v_x.__class__.__mro__[1] + v_x",
    "(lambda p_x: p_x)(3)",
    "[v_x, 2][1]",
    "(x := 3) + v_x",
    "f'{v_x}' ",
    "2**10**10",
    "Integer(1) + v_x",
    "Symbol('pwned') + v_x",
    "v_x if 1 else 0",
]


def _replace(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


def _in_field(field: str, payload: str) -> tuple[str, str]:
    """The example design with ``payload`` in one expression field, and the key it must name."""
    s = json.dumps(payload)  # a valid TOML basic string
    if field == "f":
        return _replace(EX1, '  "v_x",\n', f"  {s},\n"), "system.f"
    if field == "g":
        return _replace(EX1, '  ["0"],\n', f"  [{s}],\n"), "system.g"
    if field == "h_x":
        return _replace(EX1, 'U = "unbounded"\n', f'U = "unbounded"\nh_x = {s}\n'), "sets.h_x"
    if field == "S_e.h":
        text = _replace(EX1, "ellipsoid = { semi_axes = [0.2, 0.1, 0.05, 0.01] }", f"h = {s}")
        return _replace(text, 'kind = "box"', 'kind = "given"\nset = { lower = [-1, -1, -1, -1], '
                                              'upper = [1, 1, 1, 1] }'), "sets.S_e.h"
    raise AssertionError(field)


def _run(tmp_path: Path, text: str, *extra: str) -> int:
    design = tmp_path / "d.toml"
    design.write_text(text)
    before = sorted(os.listdir(tmp_path))
    out = tmp_path / "out.json"
    try:
        code = main(["sets", str(design), "--format", "json", "-o", str(out), *extra])
    except SystemExit as exc:
        code = int(exc.code)
    after = sorted(os.listdir(tmp_path))
    if code != 0:
        assert after == before, f"files left behind: {set(after) - set(before)}"
    return code


@pytest.mark.parametrize("field", ["f", "g", "h_x", "S_e.h"])
@pytest.mark.parametrize("payload", PAYLOADS, ids=[p[:40] for p in PAYLOADS])
def test_payload_never_runs_and_is_exit_2_naming_the_key(tmp_path, monkeypatch, capsys, field, payload):
    monkeypatch.chdir(tmp_path)
    text, key = _in_field(field, payload)
    assert _run(tmp_path, text) == 2
    err = capsys.readouterr().err
    assert f"key '{key}'" in err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert len(err) < 1100
    assert not (tmp_path / "pwned").exists()


GROWS = "grows by exp("
REPRODUCTIONS = [
    # (old text, new text, exit code, key named, fragment of the message); base EX1 unless PUB1 noted
    # 2. names
    ('states = ["p_x", "v_x", "theta", "omega"]', 'states = ["p_x", "v_x", "E", "omega"]', 2,
     "system.states", "'E' is reserved"),
    ('states = ["p_x", "v_x", "theta", "omega"]', 'states = ["p_x", "v_x", "I", "omega"]', 2,
     "system.states", "'I' is reserved"),
    ('states = ["p_x", "v_x", "theta", "omega"]', 'states = ["p_x", "v_x", "pi", "omega"]', 2,
     "system.states", "'pi' is reserved"),
    ('states = ["p_x", "v_x", "theta", "omega"]', 'states = ["p_x", "v_x", "sin", "omega"]', 2,
     "system.states", "reserved names:"),
    ('inputs = ["w"]', 'inputs = ["Integer"]', 2, "system.inputs", "'Integer' is reserved"),
    ('inputs = ["w"]', 'inputs = ["None"]', 2, "system.inputs", "'None' is reserved"),
    ('inputs = ["w"]', 'inputs = ["lambda"]', 2, "system.inputs", "'lambda' is reserved"),
    ('inputs = ["w"]', 'inputs = ["__class__"]', 2, "system.inputs", "'__class__' is reserved"),
    # 3. numbers at the edges
    ("Q = [0.0, 1e-3, 1e-3, 1e-2]", "Q = [[1e308, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]", 2,
     "planner.Q", "|x| <= 1e+12"),
    ("Q_F = [100.0, 100.0, 100.0, 200.0]", "Q_F = [1e308, 1e308, 1e308, 1e308]", 2, "planner.Q_F",
     "|x| <= 1e+12"),
    ("planner_period = 0.5", "planner_period = 1e308", 2, "timing.planner_period", "|x| <= 1e+12"),
    ("planner_period = 0.5", "planner_period = 1e5", 2, "timing.planner_period", "in [0.0001, 10000] s"),
    ("low_level_period = 0.001", "low_level_period = 5e-324", 2, "timing.low_level_period",
     "expected a period in"),
    ("semi_axes = [0.2, 0.1, 0.05, 0.01]", "semi_axes = [5e-324, 0.1, 0.05, 0.01]", 2,
     "sets.S_e.ellipsoid.semi_axes", "in [1e-09, 1e+09]"),
    ("semi_axes = [0.2, 0.1, 0.05, 0.01]", "semi_axes = [1e308, 0.1, 0.05, 0.01]", 2,
     "sets.S_e.ellipsoid.semi_axes", "|x| <= 1e+12"),
    ("semi_axes = [0.2, 0.1, 0.05, 0.01]", "semi_axes = [1e10, 0.1, 0.05, 0.01]", 2,
     "sets.S_e.ellipsoid.semi_axes", "in [1e-09, 1e+09]"),
    ("[planning_model]", "[reset]\nT = [[1e308, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n\n"
     "[planning_model]", 2, "reset.T", "|x| <= 1e+12"),
    ("PUB:B = [[0.0], [0.540084388185654], [0.0], [-2.0210970464135023]]", "B = [[1e308], [0.5], [0], [-2]]",
     2, "planning_model.B", "|x| <= 1e+12"),
    ("V = { lower = [-20.0], upper = [20.0] }", "V = { lower = [inf], upper = [inf] }", 2, "sets.V",
     "a lower bound of +inf"),
    ('X_d = "unbounded"', "X_d = { bounds = { theta = [-inf, -inf] } }", 2, "sets.X_d",
     "an upper bound of -inf"),
    ("planner_period = 0.5", "planner_period = 100", 2, "timing.planner_period", GROWS),
    ("planner_period = 0.5", "planner_period = 100.0", 2, "timing.planner_period", "period below 6.53 s"),
    # 4. not real or not smooth where used
    ('  "v_x",\n', '  "v_x + sqrt(-1)",\n', 2, "system.f", "not real"),
    ('  "v_x",\n', '  "v_x + log(-1)",\n', 2, "system.f", "not real"),
    ('  "v_x",\n', '  "v_x + sin(theta)/theta - 1",\n', 2, "planning_model.linearize_at.x",
     "divides by theta = 0"),
    ('  "v_x",\n', '  "v_x + sqrt(theta)",\n', 2, "planning_model.linearize_at.x", "needs theta > 0"),
    ('  "v_x",\n', '  "v_x + sign(theta)",\n', 2, "planning_model.linearize_at.x", "not differentiable"),
    ('  "v_x",\n', '  "v_x + exp(1/theta)",\n', 2, "planning_model.linearize_at.x", "divides by theta = 0"),
    ('  "v_x",\n', '  "v_x + tan(theta + pi/2)",\n', 2, "planning_model.linearize_at.x", "cot(theta) has a pole"),
    ('  "v_x",\n', '  "v_x + tan(theta - pi/2)*theta**2",\n', 2, "planning_model.linearize_at.x",
     "has a pole"),
    ('  "v_x",\n', '  "v_x + 1/cos(theta + pi/2)",\n', 2, "planning_model.linearize_at.x", "divides by"),
    ('  "v_x",\n', '  "v_x + abs(theta)",\n', 2, "planning_model.linearize_at.x", "not differentiable"),
    ('  "v_x",\n', '  "v_x + log(theta + 0.5) - log(0.5)",\n', 2, "system.f",
     "not finite and real on the verification domain"),
    ('  ["0"],\n', '  ["sqrt(theta + 0.5)"],\n', 2, "system.g", "not finite and real on the verification"),
    ("PUB:  [0.0, 0.0, 0.0, 1.0],\n", "  [0.0, 0.0, 0.0, 1.0],\n", 0, "", ""),  # the design as given works
    ("PUB:  \"v_x\",\n", '  "v_x + sin(theta)/theta - 1",\n', 2, "system.f",
     "not finite and real on the verification domain: at x = [0.0, 0.0, 0.0, 0.0]"),
    ('U = "unbounded"', 'U = "unbounded"\nh_x = "exp(theta)"', 2, "sets.h_x", "needs an affine h_x"),
    ('U = "unbounded"', 'U = "unbounded"\nh_x = "0"', 0, "", ""),
    ('U = "unbounded"', 'U = "unbounded"\nh_x = "0.78 - theta"', 0, "", ""),
    ('U = "unbounded"', 'U = "unbounded"\nh_x = "-1"', 2, "sets.h_x", "S_x = {x : h_x(x) >= 0} is empty"),
    # 5. sets that contradict the design
    ('kind = "box"', 'kind = "given"\nset = { lower = [0, 0, 0, 0], upper = [0, 0, 0, 0] }', 2,
     "sets.S_e_outer.set", "does not contain S_e"),
    ('kind = "box"', 'kind = "given"\nset = { lower = [-0.2, -0.1, -0.05, -0.01], '
     'upper = [0.2, 0.1, 0.05, 0.0099] }', 2, "sets.S_e_outer.set", "row 6"),
    ('kind = "box"', 'kind = "given"\nset = { lower = [-0.2, -0.1, -0.05, -0.01], '
     'upper = [0.2, 0.1, 0.05, 0.01] }', 0, "", ""),  # exactly the bounding box: contains S_e exactly
    ('kind = "box"', 'kind = "given"\nset = { A = [[1, 0, 0, 0]], b = [1] }', 2, "sets.S_e_outer.set",
     "unbounded"),
    ('kind = "box"', 'kind = "given"\nset = "unbounded"', 2, "sets.S_e_outer.set", "bounded polytope"),
    ('kind = "box"', 'kind = "given"\nset = { A = [[1, 0, 0, 0], [-1, 0, 0, 0]], b = [-1, -1] }', 2,
     "sets.S_e_outer.set", "is empty"),
    ('U = "unbounded"', "U = { A = [[1], [-1]], b = [-1, -1] }", 2, "sets.U", "U is empty"),
    ("V = { lower = [-20.0], upper = [20.0] }", "V = { A = [[1], [-1]], b = [-1, -1] }", 2, "sets.V",
     "is empty"),
    ('X_c = "unbounded"', "X_c = { A = [[1, 0, 0, 0], [-1, 0, 0, 0]], b = [-1, -1] }", 2, "sets.X_c",
     "is empty"),
    ('gain = [[0.0, -7.3989, -10.435, -3.7039]]\nconvention = "minus"',
     'lqr = { states = ["v_x", "v_x", "theta"], Q = [1, 1, 1], R = [1] }', 2, "planner.K.lqr.states",
     "distinct"),
    # 6. resource limits
    ('states = ["p_x", "v_x", "theta", "omega"]', 'states = ["p_x", "v_x", "theta", "omega", "a", "b", "c", '
     '"d", "e_", "f_", "g_", "h_", "i_"]', 2, "system.states", "at most 12 names (the limit)"),
    ("horizon = 10", "horizon = 1000000000", 2, "planner.horizon", "<= 500 (the limit)"),
    ("horizon = 10", "horizon = 1000000", 2, "planner.horizon", "<= 500 (the limit)"),
    ('kind = "box"', 'kind = "polytope"\nfacets = 1000000', 2, "sets.S_e_outer.facets", "<= 1024"),
    ("low_level_period = 0.001", "low_level_period = 1e-308", 2, "timing.low_level_period",
     "expected a period in [1e-06, 10] s"),
    ("planner_period = 0.5", "planner_period = 1.0\n", 0, "", ""),
    ("low_level_period = 0.001", "low_level_period = 0.000001", 2, "timing.planner_period",
     "100000 low-level steps"),
    ("duration = 10.0", "duration = 1e-320", 2, "simulation.duration", "between 1 and 10000000"),
    ("duration = 10.0", "duration = 1e11", 2, "simulation.duration", "between 1 and 10000000"),
    # 7. bounded excerpts of the input
    ('  "v_x",\n', '  "v_x + ' + "z" * 100_000 + '",\n', 2, "system.f", "characters"),
    ('name = "segway-example1"', 'name = "segway-example1"\n' + "q" * 100_000 + " = 1", 2,
     "q", "unknown key"),
    ('inputs = ["w"]', 'inputs = ["' + "w" * 100_000 + '"]', 2, "system.inputs", "longer than 64"),
]


@pytest.mark.parametrize(("old", "new", "code", "key", "message"), REPRODUCTIONS,
                         ids=[f"{r[3] or 'ok'}:{r[1][:30]}" for r in REPRODUCTIONS])
def test_reproduction(tmp_path, monkeypatch, capsys, old, new, code, key, message):
    monkeypatch.chdir(tmp_path)
    base = EX1
    if old.startswith("PUB:"):
        base, old = PUB1, old[4:]
    assert _run(tmp_path, _replace(base, old, new)) == code
    err = capsys.readouterr().err
    if code == 2:
        assert err.startswith("mrverify: error: ") and err.count("\n") == 1, err[:300]
        assert f"key '{key[:60]}" in err and message in err, err[:600]
        assert len(err) < 1100 and "Traceback" not in err
    else:
        assert json.loads((tmp_path / "out.json").read_text())["design"]["name"]
