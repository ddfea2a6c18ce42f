"""`mrverify report`: verdicts from the checker, rejected certificates, bad input, falsification.

The HTML is read with the standard library's parser (tests/report/_dom.py); the browser
test is tests/report/test_report_browser.py.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from mrverify.check import check_certificate
from mrverify.cli import main
from tests.check._certs import ROOT, find, shipped
from tests.report._dom import Dom

CERTS = ROOT / "certificates"
PROVED = CERTS / "scalar-floor.json"


def expected_verdicts(report) -> dict[str, str]:
    """What the page must say per claim, from the checker's Python API."""
    if report.rejected is None:
        return {r.id: r.verdict.status for r in report.results}
    return {r.id: ("withheld" if r.verdict.ok else "rejected") for r in report.results}


def write_edited(tmp: Path, name: str, edit) -> Path:
    """The shipped certificate ``name`` after ``edit(cert)``, with an absolute design path."""
    cert = shipped(name)
    edit(cert)
    cert["design"]["path"] = str(ROOT / cert["design"]["path"])
    path = tmp / f"{name}-edited.json"
    path.write_text(json.dumps(cert))
    return path


def report_of(tmp: Path, cert: Path, *extra: str) -> tuple[int, str]:
    out = tmp / "report.html"
    code = main(["-q", "report", str(cert), "-o", str(out), *extra])
    return code, out.read_text(encoding="utf-8") if out.exists() else ""


def without_checker_quotes(text: str) -> str:
    """The page with the checker's own messages (``<q class="checker">``) taken out."""
    return re.sub(r'<q class="checker">.*?</q>', "", text, flags=re.S)


@pytest.fixture(scope="module")
def proved_page(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("proved")
    code, text = report_of(tmp, PROVED)
    return code, text, Dom(text), check_certificate(PROVED)


def test_proved_report_rows_are_the_checkers(proved_page):
    code, text, dom, report = proved_page
    assert code == 0 and report.exit_code == 0
    assert dom.claims() == expected_verdicts(report)
    assert dom.claims()["theorem_1"] == "proved"
    theorems = {r["data-claim"]: r["data-verdict"] for r in dom.rows if r["class"] == "theorem"}
    assert theorems == {c: expected_verdicts(report)[c]
                        for c in ("theorem_1", "theorem_1_sampled_data")}
    assert dom.headings[0] == report.summary()
    assert 'data-exit-code="0"' in text


def test_proved_report_is_self_contained(proved_page):
    _, text, dom, _ = proved_page
    assert "script" not in dom.tags and "<script" not in text.lower()
    assert not re.search(r"https?://", text)
    assert dom.images and all(i["src"].startswith("data:image/png;base64,") for i in dom.images)
    assert all(h.startswith("#") for h in dom.links)


def test_proved_report_draws_the_figures(proved_page):
    _, text, dom, _ = proved_page
    alts = [i["alt"] for i in dom.images]
    assert "claim graph" in alts and "tube supports over k" in alts
    assert any(a.startswith("state sets on") for a in alts)
    assert any(a.startswith("error sets on") for a in alts)
    tree = [n for n in find(shipped("scalar-floor"), "assumption_2")["evidence"]["tree"]
            if "leaf" in n]
    assert "Assumption 2 bisection tree: the leaves projected" in text
    assert f"{len(tree)} leaves drawn" in text


def test_large_tree_is_decimated_with_the_count_said(tmp_path, monkeypatch):
    from mrverify.report import sections

    monkeypatch.setattr(sections, "MAX_LEAVES", 50)
    code, text = report_of(tmp_path, PROVED)
    tree = [n for n in find(shipped("scalar-floor"), "assumption_2")["evidence"]["tree"]
            if "leaf" in n]
    assert code == 0 and len(tree) > 50
    assert f"50 of {len(tree)} leaves (decimated) drawn" in text


def _support(c):
    find(c, "tube")["evidence"]["directions"][0]["support"][2] = "1/1000"


def _inputs(c):
    find(c, "mpc_initial_feasibility")["evidence"]["inputs"][0][0] = "1000"


def _hash(c):
    c["design"]["sha256"] = "0" * 64


def _float(c):
    c["data"]["K"][0][0] = -0.1


def _status(c):
    find(c, "sampled_data").update(status="proved", remaining=None)


@pytest.mark.parametrize("edit, one_number", [
    (_support, True), (_inputs, True), (_hash, True), (_float, True), (_status, False)],
    ids=["tube support", "plan input", "design hash", "float for a rational", "forged status"])
def test_rejected_report_says_rejected_first_and_no_proved(tmp_path, edit, one_number):
    cert = write_edited(tmp_path, "scalar-floor", edit)
    report = check_certificate(cert)
    assert report.exit_code == 3 and report.rejected
    code, text = report_of(tmp_path, cert)
    assert code == 0
    dom = Dom(text)
    assert dom.title.startswith("Rejected certificate")
    assert dom.headings[0].startswith("Certificate rejected")
    body = "".join(dom.text).strip()
    assert body.startswith("Certificate rejected")
    assert 'data-outcome="rejected"' in text
    assert dom.claims() == expected_verdicts(report)
    assert "proved" not in without_checker_quotes(text).lower()
    if one_number:     # the checker's message itself does not use the word either
        assert "proved" not in text.lower()
    assert report.rejected in "".join(dom.text)
    assert not dom.images


def test_design_of_another_file_is_a_rejected_report(tmp_path):
    code, text = report_of(tmp_path, PROVED, "--design", str(ROOT / "examples/scalar/scalar.toml"))
    assert code == 0
    assert Dom(text).headings[0].startswith("Certificate rejected")
    assert "SHA-256" in text and "proved" not in text.lower()


def _a_directory(tmp: Path) -> Path:
    p = tmp / "design-dir"
    p.mkdir()
    return p


def _not_json(tmp: Path) -> Path:
    p = tmp / "cert.json"
    p.write_text("{not json")
    return p


def _falsify_report(tmp: Path, design: str, schema: str = "mrverify-falsify-report/1") -> Path:
    p = tmp / "falsify.json"
    p.write_text(json.dumps({"schema": schema, "design": design, "properties": {}}))
    return p


@pytest.mark.parametrize("args, named", [
    (lambda t: [str(t / "missing.json")], "missing.json"),
    (lambda t: [str(_not_json(t))], "cert.json"),
    (lambda t: [str(PROVED), "--design", str(t / "no-design.toml")], "no-design.toml"),
    (lambda t: [str(PROVED), "--design", str(_a_directory(t))], "design-dir"),
    (lambda t: [str(PROVED), "--falsification", str(t / "no-report.json")], "no-report.json"),
    (lambda t: [str(PROVED), "--falsification", str(_not_json(t))], "cert.json"),
    (lambda t: [str(PROVED), "--falsification",
                str(_falsify_report(t, str(ROOT / "examples/scalar/scalar-floor.toml"), "x/1"))],
     "falsify.json"),
    (lambda t: [str(PROVED), "--falsification",
                str(_falsify_report(t, str(ROOT / "examples/scalar/scalar.toml")))],
     "falsify.json"),
], ids=["missing certificate", "certificate not JSON", "design missing", "design a directory",
        "falsification missing", "falsification not JSON", "falsification schema",
        "falsification of another design"])
def test_bad_input_exit_2_names_the_file_and_writes_nothing(tmp_path, capsys, args, named):
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    code = main(["report", *args(tmp_path), "-o", str(out_dir / "r.html")])
    err = capsys.readouterr().err
    assert code == 2
    assert named in err and "Traceback" not in err
    assert list(out_dir.iterdir()) == []


def test_output_path_checked_first(tmp_path, capsys):
    code = main(["report", str(PROVED), "-o", str(tmp_path)])
    assert code == 2 and "-o" in capsys.readouterr().err


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    """A small campaign that finds a counterexample (as tests/falsify/test_cli_falsify.py)."""
    out = tmp_path_factory.mktemp("falsify")
    cert = CERTS / "segway-published-example2.json"
    code = main(["-q", "check", str(cert), "--falsify", "8", "--controller", "linear-mpc",
                 "--seed", "2", "--falsify-duration", "0.5", "--falsify-json",
                 str(out / "f.json"), "--counterexamples", str(out)])
    assert code == 1
    return cert, out


def test_falsification_section_shows_margins_and_counterexample(campaign, tmp_path):
    cert, out = campaign
    data = json.loads((out / "f.json").read_text())
    code, text = report_of(tmp_path, cert, "--falsification", str(out / "f.json"))
    assert code == 0
    dom = Dom(text)
    props = {r["data-property"]: r for r in dom.rows if r["class"] == "property"}
    assert set(props) == set(data["properties"])
    for p, r in data["properties"].items():
        assert props[p]["data-violated"] == ("true" if r["violated"] else "false")
        if isinstance(r["worst_margin"], float):
            assert float(props[p]["data-worst-margin"]) == r["worst_margin"]
    violated = [p for p, r in data["properties"].items() if r["counterexample"]]
    assert violated
    cex = json.loads(Path(data["properties"][violated[0]]["counterexample"]).read_text())
    alts = [i["alt"] for i in dom.images]
    assert f"{violated[0]} counterexample (trial {cex['trial']})" in alts
    assert f"violated constraint {cex['constraint']}" in "".join(dom.text)
    assert f"first crossing at t = {cex['time']:g} s" in "".join(dom.text)
    # the checker's verdicts are unchanged by the falsification section
    assert dom.claims() == expected_verdicts(check_certificate(cert))
