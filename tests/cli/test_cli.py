"""The command-line contract of docs/cli.md: exit codes, messages, JSON keys, files."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mrverify.cli import main

ROOT = Path(__file__).resolve().parents[2]
EX1 = ROOT / "examples" / "segway" / "example1.toml"
PUB1 = ROOT / "examples" / "segway" / "published-code" / "example1.toml"


def test_console_script_help():
    out = subprocess.run([sys.executable, "-m", "mrverify.cli", "--help"], capture_output=True,
                         text=True, check=True)
    for command in ("sets", "simulate", "demo"):
        assert command in out.stdout


@pytest.mark.parametrize("command", ["sets", "simulate", "demo"])
def test_subcommand_help(command, capsys):
    with pytest.raises(SystemExit) as info:
        main([command, "--help"])
    assert info.value.code == 0
    assert "usage: mrverify" in capsys.readouterr().out


def _bad_design(tmp_path: Path) -> Path:
    bad = tmp_path / "bad.toml"
    bad.write_text(EX1.read_text().replace("horizon = 10", "horizon = -3"))
    return bad


BAD_CALLS = [
    (["sets", "{bad}", "--format", "json", "-o", "{out}"], "key 'planner.horizon'"),
    (["simulate", "{bad}", "-o", "{out}"], "key 'planner.horizon'"),
    (["sets", "{missing}", "-o", "{out}"], "cannot be read"),
    (["sets", str(EX1), "--format", "yaml", "-o", "{out}"], "invalid choice"),
    (["simulate", str(EX1), "--duration", "-1", "-o", "{out}"], "positive number"),
    (["simulate", str(EX1), "--planner-rate", "3", "-o", "{out}.csv"], "whole multiple"),
    (["simulate", str(EX1), "-o", "{out}"], "expected the extension .csv or .npz, got '.file'"),
    (["simulate", str(EX1), "--controller", "pid", "-o", "{out}"], "invalid choice"),
]


def _run(argv: list[str]) -> int:
    """main()'s exit code, whether it returns it or argparse exits."""
    try:
        return main(argv)
    except SystemExit as exc:
        return int(exc.code)


@pytest.mark.parametrize(("argv", "message"), BAD_CALLS,
                         ids=[" ".join(c[0][:2]) + ":" + c[1] for c in BAD_CALLS])
def test_bad_input_exits_2_without_output(tmp_path, capsys, argv, message):
    out = tmp_path / "out.file"
    fill = {"bad": str(_bad_design(tmp_path)), "out": str(out), "missing": str(tmp_path / "nope.toml")}
    assert _run([a.format(**fill) for a in argv]) == 2
    err = capsys.readouterr().err
    assert message in err
    assert "Traceback" not in err
    assert not out.exists()
    assert list(tmp_path.glob(".out.file*")) == []


def test_cli_process_exit_code_and_no_traceback(tmp_path):
    res = subprocess.run([sys.executable, "-m", "mrverify.cli", "sets", str(_bad_design(tmp_path))],
                         capture_output=True, text=True)
    assert res.returncode == 2
    assert "bad.toml: key 'planner.horizon'" in res.stderr
    assert "Traceback" not in res.stderr and res.stdout == ""


@pytest.fixture(scope="module")
def sets_ex1(tmp_path_factory):
    out = tmp_path_factory.mktemp("sets") / "ex1.json"
    assert main(["-q", "sets", str(EX1), "--format", "json", "-o", str(out)]) == 0
    return json.loads(out.read_text())


def test_sets_json_interface_keys(sets_ex1):
    for key in ("A_bar", "B_bar", "K", "A_K", "spectral_radius", "S_e_outer", "tube", "X_F"):
        assert key in sets_ex1
    A_bar, B_bar, K = (np.array(sets_ex1[k]) for k in ("A_bar", "B_bar", "K"))
    np.testing.assert_allclose(np.array(sets_ex1["A_K"]), A_bar + B_bar @ K, atol=1e-12)
    assert sets_ex1["spectral_radius"] == pytest.approx(1.0, abs=1e-9)
    tube = sets_ex1["tube"]
    assert tube["N"] == 10
    assert np.shape(tube["state_support_pos"]) == (11, 4)
    assert np.shape(tube["input_support"]) == (11, 1)
    # E_1 = W = S_e_bar, the box of the paper's ellipsoid semi-axes
    np.testing.assert_allclose(tube["state_support_pos"][1], [0.2, 0.1, 0.05, 0.01], rtol=1e-9)
    assert tube["state_support_pos"][0] == [0.0] * 4


def test_sets_json_unbounded_terminal_set(sets_ex1):
    X_F = sets_ex1["X_F"]
    assert X_F is not None and X_F["bounded"] is False
    A, b = np.array(X_F["A"]), np.array(X_F["b"])
    assert np.all(A[:, 0] == 0)  # the cylinder along p_x
    assert np.all(A @ np.zeros(4) <= b)


def test_sets_json_published_terminal_set_empty(tmp_path):
    out = tmp_path / "pub1.json"
    assert main(["-q", "sets", str(PUB1), "--format", "json", "-o", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["X_F"] is None
    assert "λ = 1" in data["X_F_reason"] and "p_x" in data["X_F_reason"]


def test_sets_table(capsys):
    assert main(["-q", "sets", str(EX1)]) == 0
    text = capsys.readouterr().out
    assert "spectral radius of A_K = 1" in text
    assert "terminal set X_F: converged" in text


def test_simulate_writes_csv_and_plots(tmp_path, capsys):
    csv, plots = tmp_path / "traj.csv", tmp_path / "plots"
    code = main(["-q", "simulate", str(PUB1), "--duration", "1", "-o", str(csv), "--plot", str(plots)])
    assert code == 0
    header = csv.read_text().splitlines()[0].split(",")
    assert header == ["t", "p_x", "v_x", "theta", "omega", "xbar_p_x", "xbar_v_x", "xbar_theta",
                      "xbar_omega", "u", "v", "w", "h_e"]
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert data.shape == (1000, 13)
    np.testing.assert_allclose(data[:, 11], data[:, 9] + data[:, 10])
    assert sorted(p.name for p in plots.glob("*.png")) == [
        "segway-published-example1_proposed_h_e.png", "segway-published-example1_proposed_inputs.png",
        "segway-published-example1_proposed_states.png"]
    out = capsys.readouterr().out
    assert "Property 2 (low-level tracking): ok" in out and "evidence, not a proof" in out


def test_simulate_exit_1_when_a_property_is_violated(tmp_path, capsys):
    pub2 = ROOT / "examples" / "segway" / "published-code" / "example2.toml"
    code = main(["-q", "simulate", str(pub2), "--controller", "linear-mpc", "--duration", "0.5",
                 "--plot", str(tmp_path)])
    assert code == 1
    # theta comes within 10 % of |theta| <= 0.78: a zoom on that constraint is drawn
    assert (tmp_path / "segway-published-example2_linear-mpc_theta.png").is_file()
    out = capsys.readouterr().out
    assert ("Property 3 (high-level safety): VIOLATED, first at t = 0.300 s: theta <= 0.78"
            in out and "event planner_failure" in out)


def test_demo_writes_everything_it_lists(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["-q", "demo", "--out", str(out), "--duration", "1"]) == 0
    text = capsys.readouterr().out
    listed = [line.strip() for line in text.split("files written:")[1].splitlines()
              if line.startswith("  ")]
    assert len(listed) >= 5
    for path in listed:
        assert Path(path).is_file(), path
    sets = json.loads((out / "sets.json").read_text())
    assert sets["design"]["name"] == "segway-example1"
    assert "not a proof" in text
