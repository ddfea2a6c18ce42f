"""The documentation site, built once per session with ``mkdocs build --strict``."""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@dataclass(frozen=True)
class Build:
    """The result of one ``mkdocs build --strict``: its exit code, its stderr, the site."""

    returncode: int
    stderr: str
    site: Path


@pytest.fixture(scope="session")
def site(tmp_path_factory) -> Build:
    import material  # noqa: F401  (the test extra installs mkdocs-material: no skip)
    import mkdocs  # noqa: F401
    out = tmp_path_factory.mktemp("site")
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1")
    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--config-file", str(ROOT / "mkdocs.yml"),
         "--site-dir", str(out)],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=300, check=False)
    return Build(proc.returncode, proc.stderr, out)


@pytest.fixture(scope="session")
def figures_tool():
    """``tools/figures.py`` as a module."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("mrverify_docs_figures_tool", ROOT / "tools" / "figures.py")
    tool = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = tool            # dataclasses look their module up
    spec.loader.exec_module(tool)
    return tool
