"""Shared fixtures: the project's example designs.

Reference numbers of the published code are in ``tests/data`` (``tests.data.published``).
"""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples" / "segway"


@pytest.fixture(scope="session")
def examples_dir() -> Path:
    return EXAMPLES


@pytest.fixture(scope="session")
def regenerate_tool():
    """``tools/regenerate.py`` (a maintainers' script outside the package), as a module."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("regenerate", ROOT / "tools" / "regenerate.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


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


from hypothesis import settings  # noqa: E402

settings.register_profile("mrverify", deadline=None, derandomize=True, print_blob=True)
settings.load_profile("mrverify")
