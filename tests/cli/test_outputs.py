"""Outputs that cannot be written are bad input found before any work; formats; help; defaults."""

from __future__ import annotations

import importlib
import inspect
import json
import os
import re
from pathlib import Path

import numpy as np
import pytest

import mrverify.commands.simulate as simulate_cmd
import mrverify.tube.sets_for_design as sfd
from mrverify.cli import COMMANDS, build_parser, main

ROOT = Path(__file__).resolve().parents[2]
EX1 = ROOT / "examples" / "segway" / "example1.toml"
EX2 = ROOT / "examples" / "segway" / "example2.toml"


def _unwritable_dir(tmp_path: Path) -> Path:
    d = tmp_path / "read-only"
    d.mkdir()
    d.chmod(0o555)
    if not os.access(d, os.W_OK):
        return d
    # root ignores permission bits; /proc/sys refuses new files even to root
    if os.path.isdir("/proc/sys") and not os.access("/proc/sys", os.W_OK):
        return Path("/proc/sys")
    pytest.skip("no unwritable directory available to this user")


@pytest.fixture
def no_work(monkeypatch):
    """Fail loudly if a command starts its simulation or set computation."""
    started = []

    def refuse(*args, **kwargs):
        started.append(args)
        raise AssertionError("the work started before the outputs were checked")

    monkeypatch.setattr(simulate_cmd, "run_one", refuse)
    monkeypatch.setattr(sfd, "compute_sets", refuse)
    return started


def _file(tmp_path: Path) -> Path:
    f = tmp_path / "existing.txt"
    f.write_text("not a directory\n")
    return f


# (argv with {ro} = an unwritable directory, {file} = an existing file, {dir} = tmp_path), message
FAILURES = [
    (["simulate", str(EX1), "-o", "{ro}/traj.csv"], r"-o \S+traj.csv: expected a file path in a "
     r"writable directory; the directory \S+ is not writable"),
    (["simulate", str(EX1), "--plot", "{file}"], r"--plot \S+existing.txt: expected a directory; "
     r"it is an existing file"),
    (["simulate", str(EX1), "--plot", "{file}/figs"], r"is an existing file, not a directory"),
    (["simulate", str(EX1), "-o", "{file}/traj.csv"], r"is an existing file, not a directory"),
    (["simulate", str(EX1), "-o", "{dir}"], r"expected a file path; it is an existing directory"),
    (["simulate", str(EX1), "--replay", "{file}", "-o", "{ro}/t.csv"], r"is not writable"),
    (["sets", str(EX1), "--format", "table", "-o", "{dir}/sets.json"],
     r"-o \S+sets.json: the extension says JSON but --format table was asked for"),
    (["sets", str(EX1), "-o", "{ro}/sets.json"], r"is not writable"),
    (["demo", "--out", "{file}"], r"--out \S+existing.txt: expected a directory; it is an "
     r"existing file"),
]


@pytest.mark.parametrize(("argv", "pattern"), FAILURES,
                         ids=[f"{a[0]} {' '.join(a[2:])}" for a, _ in FAILURES])
def test_unwritable_output_is_bad_input_before_any_work(tmp_path, capsys, no_work, argv,
                                                        pattern):
    fill = {"ro": str(_unwritable_dir(tmp_path)), "file": str(_file(tmp_path)),
            "dir": str(tmp_path)}
    before = sorted(p.name for p in tmp_path.rglob("*"))
    code = main([a.format(**fill) for a in argv])
    err = capsys.readouterr().err
    assert code == 2
    assert no_work == []                                    # no simulation, no sets computed
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mrverify: error: "), err
    assert re.search(pattern, lines[0]), lines[0]
    assert "Traceback" not in err
    assert sorted(p.name for p in tmp_path.rglob("*")) == before   # nothing written


def test_parent_directories_that_do_not_exist_yet_are_fine(tmp_path, no_work):
    from mrverify.commands._outputs import check_output_dir, check_output_file

    check_output_file(tmp_path / "a" / "b" / "traj.csv", "-o")
    check_output_dir(tmp_path / "new" / "figs", "--plot")
    assert list(tmp_path.iterdir()) == []                   # the checks create nothing


@pytest.mark.parametrize(("args", "name", "is_json"), [
    ([], "sets.json", True),                 # inferred from the extension
    ([], "sets.JSON", True),
    ([], "sets.txt", False),
    (["--format", "json"], "sets.txt", True),
    (["--format", "table"], "sets.txt", False),
])
def test_sets_format_follows_the_extension(tmp_path, args, name, is_json):
    out = tmp_path / name
    assert main(["-q", "sets", str(EX1), *args, "-o", str(out)]) == 0
    text = out.read_text()
    if is_json:
        assert json.loads(text)["tube"]["N"] == 10
    else:
        assert text.startswith("design segway-example1")


def _row(text: str, label: str) -> list[float]:
    line = next(ln for ln in text.splitlines() if ln.strip().startswith(label + " "))
    return [float(v) for v in line.split("<=")[1].split()]


def test_sets_table_shows_the_model_and_the_tightened_rhs(capsys):
    assert main(["-q", "sets", str(EX2)]) == 0
    text = capsys.readouterr().out
    ds = sfd.compute_sets(__import__("mrverify.design", fromlist=["load_design"]).load_design(EX2))
    for name in ("A_bar", "B_bar", "K", "A_K"):
        assert re.search(rf"^  {name} = \[\[", text, re.M), name
    first = re.search(r"A_bar = \[\[([^\]]+)\]", text).group(1).split()
    np.testing.assert_allclose([float(v) for v in first], ds.A_bar[0], rtol=1e-6)
    theta = _row(text, "theta")
    np.testing.assert_allclose(theta, ds.state_rhs[:, 0], rtol=1e-3)
    assert theta[0] == 0.78 and len(theta) == ds.horizon + 1
    np.testing.assert_allclose(_row(text, "w"), ds.input_rhs[:, 0], rtol=1e-3)
    assert _row(text, "w")[0] == 20.0
    assert text.count("terminal set X_F") == 1


def test_help_lists_exactly_the_commands_that_exist(capsys):
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    assert sorted(sub.choices) == sorted(COMMANDS)
    for name, target in COMMANDS.items():
        module, func = target.split(":")
        assert callable(getattr(importlib.import_module(module), func)), name
    with pytest.raises(SystemExit):
        main(["--help"])
    listed = re.findall(r"^    (\w+)\s", capsys.readouterr().out, re.M)
    assert sorted(listed) == sorted(COMMANDS)


def test_library_and_cli_defaults_agree():
    from mrverify.control.planner.baselines import LinearMpc
    from mrverify.control.planner.mpc_nonlinear import NonlinearMpc
    from mrverify.control.planner.mpc_sets import WEIGHT_SCALINGS
    from mrverify.control.registry import build_controller
    from mrverify.studies import RunSpec, run_one

    args = build_parser().parse_args(["simulate", str(EX1)])
    library = {inspect.signature(f).parameters["weights"].default
               for f in (LinearMpc.from_design, NonlinearMpc.from_design, NonlinearMpc,
                         build_controller, run_one)}
    assert library == {args.weights} == {WEIGHT_SCALINGS[0]} == {RunSpec("proposed").weights}
    assert args.weights == "per-time"
