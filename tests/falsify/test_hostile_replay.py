"""Hostile counterexample files through ``mrverify simulate DESIGN --replay CEX``.

A counterexample file travels: every row below is a file an attacker could hand
over. Each must end in exit 2 naming the key (or exit 1 where a real re-run
finds the trouble), in one line without a traceback, within
:data:`REFUSAL_SECONDS`. The rows that attack resources (a 200 MB file,
``/dev/zero``, a symlink to it, a FIFO, a directory, deep nesting, a huge
vector) run the CLI in a process of its own with 1 GiB of address space and a
timeout, forked from one started interpreter (:func:`tests.hostile.run_forked`;
their budget is :data:`REFUSAL_SECONDS` plus the measured start-up of a
``python -m mrverify.cli`` subprocess: imports, on a shared machine, are not the
reader's work, and the forked run's seconds count its driver's start-up); the others
call :func:`mrverify.cli.main` in this process under an alarm of
:data:`REFUSAL_SECONDS`. The two files that used to give a wrong ``NOT
violated`` and exit 0 (a re-run stopped on a non-finite state, a property the
controller never had) do not any more.

The valid counterexamples the rows mutate are written by the campaign's own
writer (:func:`~mrverify.falsify.counterexample.write_counterexample`) from a
trial of the scalar design.
"""

from __future__ import annotations

import inspect
import json
import os
from pathlib import Path

import pytest

from mrverify.falsify.counterexample import (
    Counterexample,
    file_sha256,
    read_counterexample,
    write_counterexample,
)
from mrverify.falsify.evaluate import Evaluator, Setup, campaign_strategies, default_attacked
from tests.hostile import REFUSAL_SECONDS, run_cli, run_forked, run_main

ROOT = Path(__file__).resolve().parents[2]
SCALAR = ROOT / "examples" / "scalar" / "scalar.toml"
#: Seconds for a row whose file is valid and is re-run.
RERUN_SECONDS = 120.0
#: What the driver of :func:`tests.hostile.run_forked` imports before it forks a run.
SIMULATE = ("mrverify.commands.simulate",)


def run_simulate(argv: list[str], cwd: Path, timeout: float):
    """``mrverify ARGV`` in its own process (forked from a started driver, under the limits of
    :func:`tests.hostile.run_cli`; its seconds include the driver's start-up)."""
    return run_forked(argv, cwd, timeout, modules=SIMULATE)


def _written(tmp: Path, design: Path, controller: str) -> dict:
    setup = Setup(str(design), controller, 1.0, 1, 1e-6, default_attacked(controller), engine="python")
    ev = Evaluator(setup)
    (trial,) = ev.run([(0, "random", tuple([0.7] * ev.space.dim))])
    prop = "property_2" if controller == "proposed" else "property_3"
    cex = Counterexample.from_trial(setup, ev.design, 0, trial, prop)
    path = write_counterexample(tmp / f"base-{controller}.json", cex, ev.design.planner_period)
    return json.loads(path.read_text())


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    """A design copy, a cubic design (x_dot = x^3: a re-run from far out overflows) and the
    writer's counterexamples of both controllers on the scalar design."""
    tmp = tmp_path_factory.mktemp("hostile-replay")
    design = tmp / "scalar.toml"
    design.write_bytes(SCALAR.read_bytes())
    cube = tmp / "cube.toml"
    cube.write_text(SCALAR.read_text().replace('f = ["-x"]', 'f = ["x**3"]'))
    proc, startup = run_cli(["simulate", str(design), "--replay", str(tmp / "absent.json")], tmp,
                            timeout=120)
    assert proc.returncode == 2, proc.stderr
    return {"tmp": tmp, "design": design, "cube": cube, "startup": startup,
            "proposed": _written(tmp, design, "proposed"),
            "linear-mpc": _written(tmp, design, "linear-mpc")}


def _set(data: dict, dotted: str, value) -> dict:
    out = json.loads(json.dumps(data))
    *parents, last = dotted.split(".")
    node = out
    for k in parents:
        node = node[k]
    node[last] = value
    return out


def _without(data: dict, key: str) -> dict:
    return {k: v for k, v in data.items() if k != key}


def _text(data: dict) -> str:
    return json.dumps(data, indent=1)


def _deep(data: dict) -> str:
    return _text(data).replace('"theta": [', '"theta": [' + "[" * 100_000 + "]" * 100_000 + ",", 1)


def _duplicate(data: dict) -> str:
    return _text(data).replace('"duration": 1.0', '"duration": 1.0, "duration": 1e6', 1)


def _fifo(path: Path) -> None:
    os.mkfifo(path)


def _big(path: Path, data: dict) -> None:
    with open(path, "wb") as fh:
        fh.write(_text(data).encode())
        fh.truncate(200 * 1024 * 1024)          # 200 MB (sparse: nothing to write)


# id -> (controller, what to write: a dict, a str, bytes or a callable(path, data), exit code,
#        a part of the message on stderr)
ROWS = {
    "duration -1": ("proposed", lambda d: _set(d, "duration", -1), 2, "key 'duration'"),
    "duration 0": ("proposed", lambda d: _set(d, "duration", 0), 2, "key 'duration'"),
    "duration NaN literal": ("proposed", lambda d: _text(d).replace('"duration": 1.0', '"duration": NaN'),
                             2, "NaN is not a JSON number"),
    "duration 'nan'": ("proposed", lambda d: _set(d, "duration", "nan"), 2, "key 'duration'"),
    "duration 1e400": ("proposed", lambda d: _text(d).replace('"duration": 1.0', '"duration": 1e400'),
                       2, "key 'duration'"),
    "duration 1e6": ("proposed", lambda d: _set(d, "duration", 1e6), 2, "low-level steps"),
    "duration below one step": ("proposed", lambda d: _set(d, "duration", 1e-5), 2, "key 'duration'"),
    "reset.k 1e12": ("proposed", lambda d: _set(d, "reset.k", 10**12), 2, "key 'reset.k'"),
    "reset.k 10**6": ("proposed", lambda d: _set(d, "reset.k", 10**6), 2, "key 'reset.k'"),
    "reset.k 0": ("proposed", lambda d: _set(d, "reset.k", 0), 2, "key 'reset.k'"),
    "reset.k -1": ("proposed", lambda d: _set(d, "reset.k", -1), 2, "key 'reset.k'"),
    "reset.k 1.5": ("proposed", lambda d: _set(d, "reset.k", 1.5), 2, "key 'reset.k'"),
    "reset.k true": ("proposed", lambda d: _set(d, "reset.k", True), 2, "key 'reset.k'"),
    "reset.k string": ("proposed", lambda d: _set(d, "reset.k", "1"), 2, "key 'reset.k'"),
    "reset not an object": ("proposed", lambda d: _set(d, "reset", [1, 2]), 2, "key 'reset'"),
    "initial_state too long": ("proposed", lambda d: _set(d, "initial_state", [0.5, 0.5]), 2,
                               "key 'initial_state'"),
    "initial_state empty": ("proposed", lambda d: _set(d, "initial_state", []), 2, "key 'initial_state'"),
    "initial_state 10**6 long": ("proposed", lambda d: _set(d, "initial_state", [0.0] * 10**6), 2,
                                 "key '(file)'"),
    "initial_state a string": ("proposed", lambda d: _set(d, "initial_state", ["0.5"]), 2,
                               "key 'initial_state'"),
    "initial_state a boolean": ("proposed", lambda d: _set(d, "initial_state", [True]), 2,
                                "key 'initial_state'"),
    "initial_state 1e13": ("proposed", lambda d: _set(d, "initial_state", [1e13]), 2,
                           "key 'initial_state'"),
    "initial_state 10**400": ("proposed", lambda d: _set(d, "initial_state", [10**400]), 2,
                              "key 'initial_state'"),
    "duration 10**400": ("proposed", lambda d: _set(d, "duration", 10**400), 2, "key 'duration'"),
    "initial_error too short": ("proposed", lambda d: _set(d, "initial_error", [0.0, 0.0]), 2,
                                "key 'initial_error'"),
    "reset.error wrong length": ("proposed", lambda d: _set(d, "reset.error", [0.0, 0.0, 0.0]), 2,
                                 "key 'reset.error'"),
    "property unknown": ("proposed", lambda d: _set(d, "property", "property_9"), 2, "key 'property'"),
    "property not attacked": ("proposed", lambda d: _set(_set(d, "attacked", ["property_1"]),
                                                         "margins", {}), 2, "key 'property'"),
    "property_2 on linear MPC": ("linear-mpc", lambda d: _set(d, "property", "property_2"), 2,
                                 "key 'property'"),
    "property_2 attacked on linear MPC": (
        "linear-mpc", lambda d: _set(_set(d, "attacked", ["property_1", "property_2", "property_3"]),
                                     "property", "property_2"), 2, "key 'attacked'"),
    "attacked twice": ("proposed", lambda d: _set(d, "attacked", ["property_2", "property_2"]), 2,
                       "key 'attacked'"),
    "margins of another property": ("linear-mpc", lambda d: _set(d, "margins", {"property_4": 1.0}), 2,
                                    "property_4"),
    "controller unknown": ("proposed", lambda d: _set(d, "controller", "nonlinear-mpc"), 2,
                           "key 'controller'"),
    "engine unknown": ("proposed", lambda d: _set(d, "engine", "cuda"), 2, "key 'engine'"),
    "tolerance 1e300": ("proposed", lambda d: _set(d, "tolerance", 1e300), 2, "key 'tolerance'"),
    "tolerance negative": ("proposed", lambda d: _set(d, "tolerance", -1.0), 2, "key 'tolerance'"),
    "seed a string": ("proposed", lambda d: _set(d, "seed", "x"), 2, "key 'seed'"),
    "trial negative": ("proposed", lambda d: _set(d, "trial", -3), 2, "key 'trial'"),
    "theta outside the unit box": ("proposed", lambda d: _set(d, "theta", [2.0]), 2, "key 'theta'"),
    "time a string": ("proposed", lambda d: _set(d, "time", "soon"), 2, "key 'time'"),
    "margin a list": ("proposed", lambda d: _set(d, "margin", [1]), 2, "key 'margin'"),
    "digest not hex": ("proposed", lambda d: _set(d, "digest", "zz" * 40), 2, "key 'digest'"),
    "sha256 malformed": ("proposed", lambda d: _set(d, "design.sha256", "0"), 2, "key 'design.sha256'"),
    "sha256 of another file": ("proposed", lambda d: _set(d, "design.sha256", "0" * 64), 2,
                               "the design file the counterexample was found on"),
    "design not an object": ("proposed", lambda d: _set(d, "design", "scalar.toml"), 2, "key 'design'"),
    "key missing": ("proposed", lambda d: _without(d, "digest"), 2, "key 'digest'"),
    "unknown key": ("proposed", lambda d: {**d, "extra": 1}, 2, "key 'extra'"),
    "duplicate key": ("proposed", _duplicate, 2, "appears twice"),
    "100,000-deep nesting": ("proposed", _deep, 2, "nested 100002 deep"),
    "undeclared disturbance": ("proposed", lambda d: _set(d, "uncertainty", {"input_disturbance": [1e9]}),
                               2, "key 'uncertainty.input_disturbance'"),
    "undeclared parameters": ("proposed", lambda d: _set(d, "uncertainty", {"parameters": {"tau": 0.0}}),
                              2, "key 'uncertainty.parameters'"),
    "unknown uncertainty key": ("proposed", lambda d: _set(d, "uncertainty", {"gremlins": 1}), 2,
                                "key 'uncertainty.gremlins'"),
    "noise seed too large": ("proposed", lambda d: _set(d, "uncertainty", {"seed": 2**80}), 2,
                             "key 'uncertainty.seed'"),
    "schema other": ("proposed", lambda d: _set(d, "schema", "mrverify-counterexample/0"), 2,
                     "key 'schema'"),
    "a JSON list": ("proposed", lambda d: "[1, 2, 3]", 2, "key 'schema'"),
    "empty file": ("proposed", lambda d: "", 2, "key '(file)'"),
    "not UTF-8": ("proposed", lambda d: b"\xff\xfe{}", 2, "UTF-8"),
    "200 MB file": ("proposed", _big, 2, "the limit is 1000000"),
    "a FIFO": ("proposed", lambda p, d: _fifo(p), 2, "FIFO"),
    "a directory": ("proposed", lambda p, d: p.mkdir(), 2, "directory"),
    "/dev/zero": ("proposed", "/dev/zero", 2, "character device"),
    "symlink to /dev/zero": ("proposed", lambda p, d: p.symlink_to("/dev/zero"), 2, "character device"),
    "missing file": ("proposed", lambda p, d: None, 2, "can be read"),
}


def _make(base: dict, row: str) -> Path:
    controller, what, _, _ = ROWS[row]
    data = base[controller]
    if isinstance(what, str):
        return Path(what)
    path = base["tmp"] / f"row-{list(ROWS).index(row)}.json"
    if os.path.lexists(path):
        return path
    if len(inspect.signature(what).parameters) == 2:    # (path, data): it makes the file
        what(path, data)
        return path
    made = what(data)
    if isinstance(made, dict):
        made = _text(made)
    path.write_bytes(made if isinstance(made, bytes) else made.encode())
    return path


#: Rows that attack the machine (memory, a blocking read): run in a subprocess.
RESOURCE_ROWS = ("initial_state 10**6 long", "100,000-deep nesting", "200 MB file", "a FIFO",
                 "a directory", "/dev/zero", "symlink to /dev/zero")


@pytest.mark.parametrize("row", list(ROWS))
def test_hostile_counterexample_is_refused_naming_the_key(base, row, capsys):
    path = _make(base, row)
    _, _, code, needle = ROWS[row]
    argv = ["simulate", str(base["design"]), "--replay", str(path)]
    if row in RESOURCE_ROWS:
        budget = REFUSAL_SECONDS + base["startup"]
        proc, seconds = run_simulate(argv, base["tmp"], timeout=max(60.0, 3 * budget))
        got, out, err = proc.returncode, proc.stdout, proc.stderr
    else:
        budget = REFUSAL_SECONDS
        got, out, err, seconds = run_main(argv, capsys, REFUSAL_SECONDS)
    assert got == code, err[-2000:]
    assert "Traceback" not in err and "internal error" not in err
    assert needle in err, err
    assert len(err.strip().splitlines()) == 1 and out == ""
    assert seconds < budget, f"refused after {seconds:.1f} s (budget {budget:.1f} s)"


def test_hostile_design_file_of_a_replay_is_refused(base):
    """The DESIGN argument (or a design path a file records) may be /dev/zero or a FIFO too."""
    cex = base["tmp"] / "valid-for-design-row.json"
    cex.write_text(_text(base["proposed"]))
    for design in ("/dev/zero", str(base["tmp"])):
        proc, seconds = run_simulate(["simulate", design, "--replay", str(cex)], base["tmp"], timeout=60)
        assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
        assert "expected a regular file" in proc.stderr
        assert seconds < REFUSAL_SECONDS + base["startup"]


def test_the_writers_own_file_replays_identically(base):
    """The control row: the unmutated file re-runs, bit for bit."""
    cex = base["tmp"] / "valid.json"
    cex.write_text(_text(base["proposed"]))
    proc, _ = run_simulate(["-q", "simulate", str(base["design"]), "--replay", str(cex)], base["tmp"],
                      timeout=RERUN_SECONDS)
    assert proc.returncode in (0, 1), proc.stderr
    assert "identical to the recorded one" in proc.stdout


def test_rerun_stopped_on_a_non_finite_state_is_not_a_pass(base):
    """Was: ``property_4 NOT violated`` and exit 0 from a run that overflowed at t = 1 ms."""
    data = _set(_set(_set(base["proposed"], "design.path", str(base["cube"])), "design.sha256",
                     file_sha256(base["cube"])), "initial_state", [1e6])
    data = _set(data, "property", "property_4")
    cex = base["tmp"] / "nonfinite.json"
    cex.write_text(_text(data))
    proc, _ = run_simulate(["-q", "simulate", str(base["cube"]), "--replay", str(cex)], base["tmp"],
                      timeout=RERUN_SECONDS)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "NOT violated" not in proc.stdout and "STOPPED" in proc.stdout
    assert "non-finite" in proc.stdout and "Traceback" not in proc.stderr


def test_property_the_controller_never_had_is_bad_input(base):
    """Was: ``property_2 NOT violated`` and exit 0 on a linear-MPC counterexample."""
    data = _set(_set(base["linear-mpc"], "property", "property_2"), "margin", -1392.0)
    cex = base["tmp"] / "linear-property-2.json"
    cex.write_text(_text(data))
    proc, _ = run_simulate(["simulate", str(base["design"]), "--replay", str(cex)], base["tmp"], timeout=60)
    assert proc.returncode == 2 and "NOT violated" not in proc.stdout
    assert "key 'property'" in proc.stderr and "linear-mpc" in proc.stderr


def test_applicable_properties_are_the_low_levels_declarations():
    assert campaign_strategies() == ("proposed", "linear-mpc")
    assert default_attacked("proposed") == ("property_1", "property_2", "property_3", "property_4")
    assert default_attacked("linear-mpc") == ("property_1", "property_3")


def test_a_registered_strategy_is_readable_in_a_counterexample(base):
    """The reader takes the strategies and properties from the registry: a strategy added
    there (here the tube MPC without a low level) needs no edit of the falsifier."""
    from mrverify.control.registry import register_strategy, unregister_strategy

    data = dict(base["linear-mpc"], controller="tube-alone")
    cex = base["tmp"] / "registered.json"
    cex.write_text(_text(data))
    with pytest.raises(Exception, match="key 'controller'"):
        read_counterexample(cex)
    register_strategy("tube-alone", planner="tube-mpc", low_level=None)
    try:
        assert read_counterexample(cex).controller == "tube-alone"
        assert "tube-alone" in campaign_strategies()
    finally:
        unregister_strategy("tube-alone")


def test_reader_keeps_what_the_writer_wrote(base):
    cex = base["tmp"] / "read-back.json"
    cex.write_text(_text(base["proposed"]))
    read = read_counterexample(cex)
    assert read.to_json(0.5) == base["proposed"]
