"""`mrverify check CERT --falsify N` and `mrverify simulate DESIGN --replay CEX`."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from mrverify.cli import main

ROOT = Path(__file__).resolve().parents[2]
CERT = ROOT / "certificates" / "segway-published-example2.json"
EX2 = ROOT / "examples" / "segway" / "published-code" / "example2.toml"


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli")
    code = main(["-q", "check", str(CERT), "--falsify", "8", "--controller", "linear-mpc",
                 "--seed", "2", "--falsify-duration", "0.5", "--junit", str(out / "j.xml"),
                 "--falsify-json", str(out / "r.json"), "--json", str(out / "check.json"),
                 "--counterexamples", str(out)])
    return code, out


def test_check_falsify_writes_junit_report_and_counterexample(campaign):
    code, out = campaign
    assert code == 1
    data = json.loads((out / "r.json").read_text())
    assert data["trials_run"] == 8 and data["properties"]["property_3"]["violated"]
    assert json.loads((out / "check.json").read_text())["falsification"] == data
    suite = ET.parse(out / "j.xml").getroot().find("testsuite")
    names = [c.get("name") for c in suite.findall("testcase")]
    assert names == ["property_1", "property_3", "campaign"]
    assert suite.find("testcase[@name='property_3']/failure") is not None
    cex = Path(data["properties"]["property_3"]["counterexample"])
    assert cex.is_file() and json.loads(cex.read_text())["property"] == "property_3"


def test_simulate_replay_exit_1_and_writes_csv(campaign, tmp_path, capsys):
    _, out = campaign
    cex = next(out.glob("counterexample-*-property_3.json"))
    code = main(["-q", "simulate", str(EX2), "--replay", str(cex), "-o", str(tmp_path / "t.csv")])
    assert code == 1
    assert "still violated" in capsys.readouterr().out
    assert (tmp_path / "t.csv").read_text().startswith("t,p_x")


@pytest.mark.parametrize("argv, needle", [
    (["check", str(CERT), "--falsify", "0"], "positive integer"),
    (["simulate", str(EX2), "--replay", "no-such-counterexample.json"], "counterexample"),
    (["simulate", str(ROOT / "examples" / "segway" / "example2.toml"), "--replay", "CEX"],
     "design file"),
])
def test_bad_input_exit_2(argv, needle, campaign, capsys):
    _, out = campaign
    argv = [str(next(out.glob("counterexample-*.json"))) if a == "CEX" else a for a in argv]
    try:
        code = main(argv)
    except SystemExit as exc:         # argparse's own usage errors
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err
