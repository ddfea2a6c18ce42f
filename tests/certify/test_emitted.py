"""The emitted certificates are current (design hash) and pass the independent checker."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest

from mrverify.certify.regenerate import DESIGNS
from mrverify.cli import main

ROOT = Path(__file__).resolve().parents[2]
CERTS = sorted(p for p in (ROOT / "certificates").glob("*.json") if p.name != "schema.json")


def test_every_example_design_has_a_certificate():
    names = {json.loads(p.read_text())["design"]["path"] for p in CERTS}
    assert set(DESIGNS) <= names


@pytest.mark.parametrize("path", CERTS, ids=lambda p: p.stem)
def test_certificate_is_current(path):
    cert = json.loads(path.read_text())
    design = ROOT / cert["design"]["path"]
    assert hashlib.sha256(design.read_bytes()).hexdigest() == cert["design"]["sha256"], (
        f"{path.name} is stale: run python -m mrverify.certify.regenerate")


@pytest.mark.parametrize("path", CERTS, ids=lambda p: p.stem)
def test_certificate_passes_check(path):
    cert = json.loads(path.read_text())
    proved = next(c for c in cert["claims"] if c["id"] == "theorem_1")["status"] == "proved"
    assert main(["-q", "check", str(path), "--design", str(ROOT / cert["design"]["path"])]) == (
        0 if proved else 1)
