"""At run time too, checking a certificate loads nothing of the generator.

A subprocess blocks every module of the generator's floors (``mrverify.certify``,
``mrverify.tube``, ``mrverify.sets``, ``mrverify.control``, ``mrverify.loop``) and of the
solvers the generator proposes with (scipy, cvxpy, clarabel, osqp, cdd), then checks the
hand-made certificate: the verdict must be the same as unblocked.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from mrverify.format import write_certificate
from tests.check import _certs

ROOT = Path(__file__).resolve().parents[2]

SCRIPT = r"""
import importlib.abc, json, sys
BLOCKED = ("mrverify.certify", "mrverify.tube", "mrverify.sets", "mrverify.control",
           "mrverify.loop", "mrverify.falsify", "scipy", "cvxpy", "clarabel", "osqp", "cdd")

class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if any(name == b or name.startswith(b + ".") for b in BLOCKED):
            raise ImportError(f"blocked: {name}")
        return None

sys.meta_path.insert(0, Block())
from mrverify.check import check_certificate
report = check_certificate(sys.argv[1])
loaded = sorted(m for m in sys.modules if any(m == b or m.startswith(b + ".") for b in BLOCKED))
print(json.dumps({"exit": report.exit_code, "rejected": report.rejected, "loaded": loaded}))
"""


def test_check_runs_with_the_generator_and_its_solvers_blocked(tmp_path):
    design = _certs.copy_design(tmp_path)
    path = tmp_path / "c.json"
    write_certificate(path, _certs.integrator(design))
    out = subprocess.run([sys.executable, "-c", SCRIPT, str(path)], capture_output=True,
                         text=True, cwd=ROOT, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert result == {"exit": 1, "rejected": None, "loaded": []}


def test_emitted_segway_certificate_checks_with_the_generator_blocked(tmp_path):
    cert = json.loads((ROOT / "certificates" / "segway-example1.json").read_text())
    cert["design"]["path"] = str(ROOT / cert["design"]["path"])
    path = tmp_path / "c.json"
    path.write_text(json.dumps(cert))
    out = subprocess.run([sys.executable, "-c", SCRIPT, str(path)], capture_output=True,
                         text=True, cwd=ROOT, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert result["rejected"] is None and result["exit"] in (0, 1) and result["loaded"] == []
