"""Shared fixtures: paths to the project's example designs and the reference data."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples" / "segway"
REFERENCE = ROOT.parent / "shared" / "reference"


@pytest.fixture(scope="session")
def examples_dir() -> Path:
    return EXAMPLES


@pytest.fixture(scope="session")
def ex1():
    """The paper's Example 1 design."""
    from mrverify.design import load_design

    return load_design(EXAMPLES / "example1.toml")


@pytest.fixture(scope="session")
def ex2():
    """The paper's Example 2 design."""
    from mrverify.design import load_design

    return load_design(EXAMPLES / "example2.toml")


@pytest.fixture(scope="session")
def reference_dir() -> Path:
    if not (REFERENCE / "published-code").is_dir():
        pytest.skip(f"reference data not found at {REFERENCE}")
    return REFERENCE


from hypothesis import settings  # noqa: E402

settings.register_profile("mrverify", deadline=None, derandomize=True, print_blob=True)
settings.load_profile("mrverify")
