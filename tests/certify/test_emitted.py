"""The emitted certificates are current (design hash) and pass the independent checker."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest

from mrverify.cli import main

ROOT = Path(__file__).resolve().parents[2]
CERTS = sorted(p for p in (ROOT / "certificates").glob("*.json") if p.name != "schema.json")


def test_every_example_design_has_a_certificate(regenerate_tool):
    names = {json.loads(p.read_text())["design"]["path"] for p in CERTS}
    assert set(regenerate_tool.DESIGNS) <= names


def test_every_example_design_file_is_regenerated(regenerate_tool):
    designs = set(regenerate_tool.DESIGNS)
    files = {p.relative_to(ROOT).as_posix() for p in (ROOT / "examples").rglob("*.toml")}
    assert files == designs, f"not in regenerate.DESIGNS: {sorted(files - designs)}"


@pytest.mark.parametrize("path", CERTS, ids=lambda p: p.stem)
def test_certificate_is_current(path):
    cert = json.loads(path.read_text())
    design = ROOT / cert["design"]["path"]
    assert hashlib.sha256(design.read_bytes()).hexdigest() == cert["design"]["sha256"], (
        f"{path.name} is stale: run python tools/regenerate.py")


@pytest.mark.parametrize("path", CERTS, ids=lambda p: p.stem)
def test_certificate_passes_check(path):
    cert = json.loads(path.read_text())
    proved = next(c for c in cert["claims"] if c["id"] == "theorem_1")["status"] == "proved"
    assert main(["-q", "check", str(path), "--design", str(ROOT / cert["design"]["path"])]) == (
        0 if proved else 1)


def _statuses(name: str) -> dict:
    cert = json.loads((ROOT / "certificates" / f"{name}.json").read_text())
    return {c["id"]: c for c in cert["claims"]}


def test_readme_table_matches_the_certificates():
    """The README's table of claims per design (the front page) is the certificates' statuses."""
    text = (ROOT / "README.md").read_text()
    section = text[text.index("## Certificates"):]
    section = section[: section.index("\n## ", 3)]
    header = next(line for line in section.splitlines() if line.startswith("| design |"))
    short = {"sets": "constraint_sets", "X_F RPI": "terminal_set_rpi", "A1": "assumption_1", "A2": "assumption_2",
             "A3": "assumption_3", "MPC at x(0)": "mpc_initial_feasibility", "P3": "property_3",
             "P4": "property_4", "sampled data": "sampled_data"}
    cols = [short.get(c.strip(), c.strip()) for c in header.strip("|").split("|")[1:]]
    rows = [line for line in section.splitlines() if line.startswith("| `")]
    assert len(rows) >= 6
    assert "theorem_1" in cols and len(cols) == len(set(cols)) >= 12
    for line in rows:
        cells = [c.strip() for c in line.strip("|").split("|")]
        got = _statuses(cells[0].strip("`"))
        assert {cid: got[cid]["status"] for cid in cols} == dict(zip(cols, cells[1:], strict=True))


def test_findings_on_the_paper_examples():
    """What the README says: Example 1's tube floor is proved and Assumption 2 refuted; the
    other Segway designs have no terminal set, by a width refutation the checker accepted."""
    ex1 = _statuses("segway-example1")
    assert ex1["terminal_set_rpi"]["status"] == "proved"
    assert ex1["assumption_2"]["status"] == "failed"
    for name in ("segway-example2", "segway-published-example1", "segway-published-example2"):
        rpi = _statuses(name)["terminal_set_rpi"]
        assert rpi["status"] == "failed"
        assert rpi["evidence"]["refutation"]["kind"] == "width"


def test_example_2_has_a_terminal_set_with_a_finer_outer_bound(tmp_path):
    """README: with 16 facets instead of the box, Example 2's tube floor claims are proved."""
    from mrverify.certify import certify
    from mrverify.design import load_design
    from mrverify.format import write_certificate

    text = (ROOT / "examples" / "segway" / "example2.toml").read_text()
    design_file = tmp_path / "example2-16.toml"
    design_file.write_text(text.replace('kind = "box"', 'kind = "polytope"\nfacets = 16'))
    cert = certify(load_design(design_file), assumption2=False)
    got = {c["id"]: c["status"] for c in cert["claims"]}
    for cid in ("tube", "terminal_set_rpi", "assumption_3", "mpc_initial_feasibility"):
        assert got[cid] == "proved", cid
    out = tmp_path / "c.json"
    write_certificate(out, cert)
    assert main(["-q", "check", str(out), "--design", str(design_file)]) == 1
