"""``--engine auto|python|numba`` on the commands that run a closed loop, and the summary line.

The compiled flow's dependencies (numba, daqp, threadpoolctl) are mrverify's own, so ``auto``
takes the compiled flow wherever it applies, and the summary line says which engine ran and,
for the Python loop, why.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from mrverify.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[2]
SCALAR = ROOT / "examples" / "scalar" / "scalar.toml"
#: two inputs: the compiled flow has only the one-input closed form of the QP
PLANAR = ROOT / "examples" / "planar-double-integrator" / "planar-double-integrator.toml"
SUMMARY = re.compile(r"^proposed .*: (\d+) samples, .*wall time [\d.]+ s, engine (numba|python)"
                     r"(?: \((.*)\))?$", re.M)


def _summary(out: str) -> tuple[str, str | None]:
    m = SUMMARY.search(out)
    assert m is not None, out
    return m.group(2), m.group(3)


@pytest.mark.parametrize("command", ["simulate", "check", "sweep", "demo"])
def test_the_commands_that_run_a_loop_take_engine(command):
    (sub,) = [a for a in build_parser()._actions if hasattr(a, "choices") and a.choices
              and command in a.choices]
    (action,) = [a for a in sub.choices[command]._actions if "--engine" in a.option_strings]
    assert tuple(action.choices) == ("auto", "python", "numba") and action.default == "auto"


def test_simulate_summary_names_the_engine_and_numba_equals_python(tmp_path, capsys):
    files = {}
    for engine in ("auto", "python", "numba"):
        files[engine] = tmp_path / f"{engine}.npz"
        assert main(["-q", "simulate", str(SCALAR), "--engine", engine, "-o",
                     str(files[engine])]) == 0
        name, why = _summary(capsys.readouterr().out)
        if engine == "python":
            assert (name, why) == ("python", "asked for")
        else:                             # one input, the closed-form QP: compiled
            assert (name, why) == ("numba", None)
    a, b, c = (np.load(files[e]) for e in ("numba", "python", "auto"))
    assert set(a.files) == set(b.files) == set(c.files) and "t" in a.files
    numeric = [k for k in a.files if np.issubdtype(a[k].dtype, np.number)]
    assert len(numeric) >= 5
    for key in numeric:
        np.testing.assert_allclose(a[key], b[key], rtol=0, atol=1e-9, err_msg=key)
        np.testing.assert_array_equal(a[key], c[key], err_msg=key)     # auto ran numba


def test_two_inputs_run_in_python_and_say_why(capsys):
    code = main(["-q", "simulate", str(PLANAR), "--duration", "1"])
    assert code in (0, 1)
    name, why = _summary(capsys.readouterr().out)
    assert name == "python"
    assert why is not None and "d = 2" in why and "only the one-input closed form" in why


def test_engine_numba_where_the_kernel_does_not_apply_is_exit_2_with_the_reason(capsys):
    assert main(["-q", "simulate", str(PLANAR), "--engine", "numba", "--duration", "1"]) == 2
    err = capsys.readouterr().err
    assert "--engine numba" in err and "d = 2" in err and "only the one-input closed form" in err


def test_docs_cli_lists_engine_for_each_loop_command():
    text = (ROOT / "docs" / "cli.md").read_text()
    for command in ("simulate", "check", "sweep", "demo"):
        section = re.search(rf"^## mrverify {command}\s*$(.*?)(?=^## |\Z)", text, re.M | re.S)
        assert section is not None
        assert "| `--engine auto\\|python\\|numba` |" in section.group(1), command
