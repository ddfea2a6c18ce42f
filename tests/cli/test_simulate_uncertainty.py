"""One ``simulate`` run is of the nominal plant, and says so when the design declares more."""

from __future__ import annotations

from pathlib import Path

import pytest

from mrverify.cli import main

ROOT = Path(__file__).resolve().parents[2]
NOTE = "the nominal plant: the design's [uncertainty] table is drawn only by falsification"


@pytest.mark.parametrize(("design", "said"), [
    ("examples/uncertainty/first-order-lag.toml", True),
    ("examples/scalar/scalar.toml", False),
])
def test_simulate_says_when_the_declared_uncertainty_is_not_drawn(design, said, capsys,
                                                                   tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code = main(["simulate", str(ROOT / design), "--duration", "1", "--engine", "python"])
    out = capsys.readouterr().out
    assert code in (0, 1)
    assert out.count(NOTE) == int(said)
