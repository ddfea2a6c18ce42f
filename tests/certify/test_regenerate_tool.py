"""``tools/regenerate.py`` (outside the package) still regenerates a certificate as shipped."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TOOL = ROOT / "tools" / "regenerate.py"
DESIGN = "examples/scalar/scalar-unstable.toml"


def _untimed(x):
    """``x`` without the fields that differ between two runs (times, the creation date)."""
    if isinstance(x, dict):
        return {k: _untimed(v) for k, v in x.items() if k not in ("seconds", "created")}
    if isinstance(x, list):
        return [_untimed(v) for v in x]
    return x


def test_the_tool_is_not_in_the_package():
    assert TOOL.is_file()
    assert not (ROOT / "mrverify" / "certify" / "regenerate.py").exists()


def test_regenerating_one_design_reproduces_its_shipped_certificate(tmp_path, regenerate_tool):
    assert DESIGN in regenerate_tool.DESIGNS
    (tmp_path / DESIGN).parent.mkdir(parents=True)
    shutil.copy(ROOT / DESIGN, tmp_path / DESIGN)
    run = subprocess.run([sys.executable, str(TOOL), "--root", str(tmp_path), DESIGN],
                         capture_output=True, text=True, check=True, cwd=tmp_path)
    out = tmp_path / "certificates" / "scalar-unstable.json"
    assert run.stdout == f"{out}: theorem_1 failed\n"
    made = json.loads(out.read_text(encoding="utf-8"))
    shipped = json.loads((ROOT / "certificates" / "scalar-unstable.json").read_text(encoding="utf-8"))
    assert _untimed(made) == _untimed(shipped)
    assert ((tmp_path / "certificates" / "schema.json").read_text(encoding="utf-8")
            == (ROOT / "certificates" / "schema.json").read_text(encoding="utf-8"))
    assert not (tmp_path / "certificates" / "README.md").exists()    # only for the full run


def test_the_readme_it_writes_names_the_tool(regenerate_tool):
    text = regenerate_tool.render_readme([("scalar", "examples/scalar/scalar.toml",
                                           {"theorem_1": "failed"})])
    assert "    python tools/regenerate.py\n" in text
    assert "| `theorem_1` | failed |" in text
    shipped = (ROOT / "certificates" / "README.md").read_text(encoding="utf-8")
    assert shipped.startswith(regenerate_tool.HEADER)
