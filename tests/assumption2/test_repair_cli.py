"""``mrverify repair``: the repaired design and its certificate; bad input exits 2, nothing written."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mrverify.cli import main
from mrverify.design import load_design

ROOT = Path(__file__).resolve().parents[2]


def test_repair_writes_design_and_certificate(tmp_path, capsys):
    out = tmp_path / "ex1-repaired.toml"
    code = main(["repair", str(ROOT / "examples" / "segway" / "example1.toml"), "-o", str(out)])
    stdout = capsys.readouterr().out
    assert code == 1                                   # the full domain is still refuted
    assert "0.999 -> -0.2" in stdout
    repaired = load_design(out)
    assert repaired.name == "segway-example1-repaired" and repaired.S_e.Q_e[0, 1] == pytest.approx(155.573)
    cert = json.loads(out.with_suffix(".json").read_text())
    assert cert["design"]["name"] == "segway-example1-repaired"
    a2 = next(c for c in cert["claims"] if c["id"] == "assumption_2")
    assert a2["status"] == "failed" and a2["evidence"]["witness"]["kind"] == "segment"


@pytest.mark.parametrize(("args", "match"), [
    (["examples/scalar/scalar-expression-error-set.toml"], "S_e"),
    (["examples/segway/missing.toml"], "missing.toml"),
])
def test_repair_bad_input_exits_2_and_writes_nothing(tmp_path, capsys, monkeypatch, args, match):
    monkeypatch.chdir(ROOT)
    out = tmp_path / "r.toml"
    code = main(["repair", *args, "-o", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and match in err and "Traceback" not in err
    assert not out.exists() and not out.with_suffix(".json").exists()
