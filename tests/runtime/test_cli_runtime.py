"""The loop runs the certified runtime: ``simulate --certificate``, ``check --simulate`` and
``check --falsify`` (whose JSON counts the monitor's refusals)."""

from __future__ import annotations

import json

import numpy as np

import mrverify.runtime.controller as controller
from mrverify.cli import main
from mrverify.runtime.monitor import Decision

from ._shipped import FLOOR_CERT, FLOOR_DESIGN, ROOT

SCALAR_CERT = ROOT / "certificates" / "scalar.json"


def test_simulate_certificate_runs_the_certified_runtime(tmp_path, capsys):
    out = tmp_path / "certified.csv"
    assert main(["-q", "simulate", str(FLOOR_DESIGN), "--certificate", str(FLOOR_CERT),
                 "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert text.startswith("certified runtime (2 Hz, N = 5): 5000 samples, 10 planner solves")
    assert "plan monitor: 10 plans checked, 0 refused" in text
    today = tmp_path / "today.csv"
    assert main(["-q", "simulate", str(FLOOR_DESIGN), "-o", str(today)]) == 0
    a = np.genfromtxt(out, delimiter=",", skip_header=1)
    b = np.genfromtxt(today, delimiter=",", skip_header=1)
    assert a.shape == b.shape and np.nanmax(np.abs(a - b)) < 1e-6


def test_check_simulate_runs_the_certified_runtime(tmp_path, capsys):
    report = tmp_path / "r.json"
    assert main(["-q", "check", str(FLOOR_CERT), "--simulate", "--json", str(report)]) == 0
    data = json.loads(report.read_text())
    assert data["runtime"] == {"built": True, "certificate": str(FLOOR_CERT)}
    sim = data["simulation"]
    assert sim["controller"] == "certified" and sim["passed"] is True
    assert sim["monitor"] == {"checked": 10, "refused": 0, "refusals": []}
    assert "plan monitor: 10 plans checked, 0 refused" in capsys.readouterr().out


def test_check_simulate_without_a_proved_theorem_runs_todays_controller(tmp_path, capsys):
    report = tmp_path / "r.json"
    code = main(["-q", "check", str(SCALAR_CERT), "--simulate", "--json", str(report)])
    out = capsys.readouterr().out
    assert code == 1
    assert "the certified runtime could not be built: theorem_1 is not proved" in out
    assert "closed-loop run (evidence, not proof)" in out and "plan monitor" not in out
    data = json.loads(report.read_text())
    assert data["runtime"]["built"] is False and "theorem_1" in data["runtime"]["reason"]
    assert data["simulation"]["controller"] == "proposed"


def test_falsification_json_counts_the_monitors_refusals(tmp_path, capsys, monkeypatch):
    real = controller.check_plan
    refused, calls = [], []

    def strict(table, x, v):            # refuse every third plan proposed
        calls.append(1)
        if len(calls) % 3 == 0:
            refused.append(1)
            return Decision(False, table.rows[0], float("inf"), table.rows[0].rhs, "test")
        return real(table, x, v)

    monkeypatch.setattr(controller, "check_plan", strict)
    fj = tmp_path / "f.json"
    code = main(["-q", "check", str(FLOOR_CERT), "--falsify", "4", "--falsify-duration", "1",
                 "--falsify-json", str(fj), "--counterexamples", str(tmp_path), "--engine", "python"])
    data = json.loads(fj.read_text())
    assert code in (0, 1)
    per_trial = [t["monitor_refused"] for t in data["trials"]]
    assert data["runtime"]["certificate"] == str(FLOOR_CERT)
    assert data["runtime"]["monitor_refused"] == sum(per_trial) == len(refused) > 0
    assert data["runtime"]["trials_with_refusals"] == sum(1 for r in per_trial if r)
    assert "certified runtime: the plan monitor refused" in capsys.readouterr().out


def test_falsification_json_of_todays_controller_has_no_runtime_keys(tmp_path):
    fj = tmp_path / "f.json"
    main(["-q", "check", str(SCALAR_CERT), "--falsify", "2", "--falsify-duration", "1",
          "--falsify-json", str(fj), "--counterexamples", str(tmp_path), "--engine", "python"])
    data = json.loads(fj.read_text())
    assert "runtime" not in data and all("monitor_refused" not in t for t in data["trials"])
