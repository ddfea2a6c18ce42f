"""Checks the checker makes itself, not only through the schema.

The schema is validated first in ``check``, but a soundness condition must not rest on it
alone: here the schema step is bypassed (the certificate read as plain JSON) and the tube's
weak-duality multipliers are made negative in a way that lowers every bound the claim
states while keeping G' lambda unchanged. Without the checker's own lambda >= 0 test that
tampered bound would pass the support comparison.
"""

from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path

import pytest

from mrverify.check import check_certificate
from mrverify.check import verify as verify_module
from mrverify.format import dumps

ROOT = Path(__file__).resolve().parents[2]


def _opposite_rows(G: list[list[str]]) -> tuple[int, int]:
    rows = [tuple(Fraction(t) for t in r) for r in G]
    for i, r in enumerate(rows):
        for j in range(i + 1, len(rows)):
            if all(a == -b for a, b in zip(r, rows[j], strict=True)):
                return i, j
    raise AssertionError("no pair of opposite rows in S_e_outer")


@pytest.mark.parametrize("name", ["segway-example1", "double-integrator"])
def test_negative_tube_multipliers_rejected_without_the_schema(tmp_path, monkeypatch, name):
    cert = json.loads((ROOT / "certificates" / f"{name}.json").read_text())
    tube = next(c for c in cert["claims"] if c["id"] == "tube")
    assert tube["status"] == "proved"
    G = cert["data"]["S_e_outer"]["A"]
    i, j = _opposite_rows(G)
    d = tube["evidence"]["directions"][0]
    for step in d["multipliers"]:          # lambda_i, lambda_j -= 1: G' lambda unchanged, lambda' g lower
        step[i] = str(Fraction(step[i]) - 1)
        step[j] = str(Fraction(step[j]) - 1)
    path = tmp_path / "c.json"
    path.write_text(dumps(cert))
    monkeypatch.setattr(verify_module, "read_certificate", lambda p: json.loads(Path(p).read_text()))
    report = check_certificate(path, ROOT / cert["design"]["path"])
    assert report.exit_code == 3
    bad = {r.id: r for r in report.results}["tube"]
    assert not bad.verdict.ok
    assert "multiplier [0][" in bad.verdict.message and "is negative" in bad.verdict.message
