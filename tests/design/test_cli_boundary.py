"""The CLI boundary (issue 7, item 7): bad input is exit 2, a bug is exit 4 (never 1)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from mrverify import cli
from mrverify.errors import DesignError, SetError, SolverError, UnsupportedDesign, UsageError

ROOT = Path(__file__).resolve().parents[2]
EX1 = ROOT / "examples" / "segway" / "example1.toml"


def _raiser(exc: BaseException):
    def run(args):
        raise exc
    return run


@pytest.mark.parametrize(("exc", "code", "fragment"), [
    (DesignError("d.toml", "planner.Q", "expected a symmetric matrix"), 2,
     "mrverify: error: d.toml: key 'planner.Q': expected a symmetric matrix"),
    (UnsupportedDesign("sets.h_x", "needs an affine h_x"), 2, "key 'sets.h_x': needs an affine h_x"),
    (UsageError("--planner-rate 3 is not a whole multiple"), 2, "whole multiple"),
    (ZeroDivisionError("division by zero"), 4, "internal error (a bug; please report it): ZeroDivisionError at"),
    (KeyError("A_bar"), 4, "KeyError at test_cli_boundary.py:"),
    (SetError("hull failed"), 4, "SetError at"),
    (SolverError("tube MPC", "clarabel", "MaxIterations"), 4, "SolverError at"),
    (RuntimeError("x" * 100_000), 4, "characters)"),
])
def test_exit_code_by_exception(monkeypatch, capsys, exc, code, fragment):
    monkeypatch.setattr("mrverify.commands.sets.run_sets", _raiser(exc))
    assert cli.main(["sets", str(EX1)]) == code
    err = capsys.readouterr().err
    assert fragment in err
    assert "Traceback" not in err
    assert len(err) < 1200
    if code == 4:
        assert "--debug" in err and err.count("\n") == 2


def test_debug_prints_the_traceback(monkeypatch, capsys):
    monkeypatch.setattr("mrverify.commands.sets.run_sets", _raiser(ZeroDivisionError("boom")))
    assert cli.main(["--debug", "sets", str(EX1)]) == cli.EXIT_INTERNAL == 4
    err = capsys.readouterr().err
    assert "ZeroDivisionError at test_cli_boundary.py:" in err
    assert "Traceback (most recent call last)" in err and err.rstrip().endswith("ZeroDivisionError: boom")


def test_internal_error_in_a_real_process_is_exit_4_not_1(tmp_path):
    """A bug provoked inside the package (a corrupt embedded resource) in a real `mrverify` process."""
    script = ("import sys, mrverify.commands.sets as s\n"
              "from mrverify import cli\n"
              "def broken(args):\n"
              "    return {}['missing']\n"
              "s.run_sets = broken\n"
              f"sys.exit(cli.main(['sets', {str(EX1)!r}]))\n")
    res = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=tmp_path)
    assert res.returncode == 4
    assert "internal error" in res.stderr and "KeyError" in res.stderr
    assert "Traceback" not in res.stderr and res.stdout == ""


def test_commands_table_dispatches_every_command():
    parser = cli.build_parser()
    required = {"repair": ["-o", "r.toml"], "sweep": ["--planner-periods", "0.1"],
                "export": ["-o", "out"]}
    for name, target in cli.COMMANDS.items():
        module, function = target.split(":")
        assert callable(getattr(__import__(module, fromlist=[function]), function))
        argv = [name] if name == "demo" else [name, "x.toml", *required.get(name, [])]
        assert parser.parse_args(argv).command == name


def test_long_argparse_error_is_bounded(capsys):
    with pytest.raises(SystemExit) as info:
        cli.main(["sets", "x.toml", "--format", "y" * 50_000])
    assert info.value.code == 2
    assert len(capsys.readouterr().err) < 1500
