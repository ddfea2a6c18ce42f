"""Fixtures of the Assumption 2 tests: the double-integrator designs and their claims."""

from __future__ import annotations

from pathlib import Path

import pytest

DESIGNS = Path(__file__).resolve().parents[2] / "examples" / "assumption2"


@pytest.fixture(scope="session")
def di():
    """``di(name) -> (design, assumption_2 claim)``, computed once per name."""
    from mrverify.certify.assumption2 import Budget
    from mrverify.certify.assumption2.claims import assumption_2_claim
    from mrverify.design import load_design

    cache: dict = {}

    def get(name: str):
        if name not in cache:
            design = load_design(DESIGNS / f"{name}.toml")
            cache[name] = (design, assumption_2_claim(design, budget=Budget(boxes=20_000, seconds=30)))
        return cache[name]

    return get
