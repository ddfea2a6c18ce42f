"""``mrverify certify``: exit codes, default output path, nothing written on bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mrverify.cli import main

ROOT = Path(__file__).resolve().parents[2]
SCALAR = ROOT / "examples" / "scalar" / "scalar.toml"
#: the scalar system with a floor kept by h_x: theorem_1 proved (scalar.toml refutes S_x ⊆ X_c)
FLOOR = ROOT / "examples" / "scalar" / "scalar-floor.toml"


def test_certify_proved_exit_0_default_path(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["-q", "certify", str(FLOOR)]) == 0
    cert = json.loads((tmp_path / "certificates" / "scalar-floor.json").read_text())
    assert cert["schema"] == "mrverify-certificate/1"
    assert cert["design"]["path"] == str(FLOOR)
    out = capsys.readouterr().out
    assert "theorem_1: proved" in out


def test_certify_not_proved_exit_1(tmp_path):
    out = tmp_path / "c.json"
    design = ROOT / "examples" / "scalar" / "scalar-infeasible-start.toml"
    assert main(["-q", "certify", str(design), "-o", str(out)]) == 1
    assert out.exists()


@pytest.mark.parametrize("content, match", [
    (None, "cannot be read"),
    ("name = ", "not valid TOML"),
    ('name = "x"\n', "system"),
])
def test_certify_bad_input_exit_2_nothing_written(tmp_path, capsys, content, match):
    design = tmp_path / "d.toml"
    if content is not None:
        design.write_text(content)
    out = tmp_path / "c.json"
    assert main(["certify", str(design), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert match in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


@pytest.mark.parametrize("argv", [["certify"], ["certify", str(SCALAR), "--workers", "0"]])
def test_certify_usage_errors(argv):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2


def test_certify_reports_progress_per_claim(tmp_path, capsys):
    assert main(["certify", str(FLOOR), "-o", str(tmp_path / "c.json"), "--workers", "2"]) == 0
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.startswith("[")]
    assert len(lines) == 13
    assert lines[-1].startswith("[13/13] theorem_1_sampled_data: inconclusive")


@pytest.mark.parametrize("target", ["missing-dir/sub/c.json", "."])
def test_certify_unwritable_output_exit_2(tmp_path, monkeypatch, capsys, target):
    """An output that cannot be written is refused before any work (exit 2, one line)."""
    monkeypatch.chdir(tmp_path)
    blocker = tmp_path / "missing-dir"
    blocker.write_text("a file, not a directory")
    assert main(["certify", str(SCALAR), "-o", target]) == 2
    err = capsys.readouterr().err
    assert "-o" in err and len(err.strip().splitlines()) == 1


def test_certify_irrational_linearisation_is_unsupported_exit_2(tmp_path, capsys):
    """A Jacobian entry cos(1) cannot be a rational of the certificate: exit 2, named key."""
    text = (ROOT / "examples" / "double-integrator" / "double-integrator.toml").read_text()
    text = text.replace('f = ["v", "0"]', 'f = ["v", "sin(p) - sin(1)"]').replace(
        "A = [[0.0, 1.0], [0.0, 0.0]]\nB = [[0.0], [1.0]]",
        "linearize_at = { x = [1.0, 0.0], u = [0.0] }")
    design = tmp_path / "d.toml"
    design.write_text(text)
    out = tmp_path / "c.json"
    assert main(["certify", str(design), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "planning_model.linearize_at" in err and "cos(1)" in err
    assert not out.exists()
