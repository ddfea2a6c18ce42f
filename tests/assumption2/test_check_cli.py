"""``mrverify check`` exits 3 naming ``assumption_2`` on tampered certificates of the examples."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mrverify.cli import main
from mrverify.format import write_certificate

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def certs(tmp_path_factory):
    """``name -> certificate dict`` written by ``mrverify certify`` (once per module)."""
    out = tmp_path_factory.mktemp("certs")
    made = {}
    for name in ("di-positive", "di-zero", "di-negative", "di-negative-bounded", "di-positive-bounded"):
        path = out / f"{name}.json"
        code = main(["certify", str(ROOT / "examples" / "assumption2" / f"{name}.toml"), "-o", str(path)])
        assert code in (0, 1)
        made[name] = json.loads(path.read_text())
    return made


def _a2(cert):
    return next(c for c in cert["claims"] if c["id"] == "assumption_2")


def _leaf_removed(ev):
    del ev["sos"]
    del ev["tree"][next(i for i, n in enumerate(ev["tree"]) if n.get("leaf") == "sign")]


def _endpoint_moved(ev):
    del ev["sos"]
    leaf = ev["tree"][next(i for i, n in enumerate(ev["tree"]) if n.get("leaf") == "u")]
    leaf["box"][0][0] = "-1000"


def _gram_indefinite(ev):
    ev["sos"]["rows"][0]["sigma0"]["gram"][2][2] = "-1"


def _coefficient_changed(ev):
    ev["sos"]["u"][0][1] = "-3"


def _segment_moved(ev):
    ev["witness"]["z0"] = ev["witness"]["z1"]          # no sign change of L_g h on a point


def _point_moved(ev):
    ev["witness"]["z"] = ["0", "0"]                    # h_e = 1 and psi = 1: u = 0 works


CASES = [("di-positive", _leaf_removed), ("di-positive", _endpoint_moved), ("di-zero", _gram_indefinite),
         ("di-zero", _coefficient_changed), ("di-negative", _segment_moved), ("di-negative-bounded", _point_moved)]


def test_untampered_certificates_pass(certs, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    for name, cert in certs.items():
        path = tmp_path / f"{name}.json"
        write_certificate(path, cert)
        assert main(["check", str(path)]) in (0, 1), name
        assert "assumption_2" in capsys.readouterr().out


@pytest.mark.parametrize(("name", "tamper"), CASES, ids=[f"{n}-{t.__name__}" for n, t in CASES])
def test_tampered_assumption_2_exits_3(certs, tmp_path, capsys, monkeypatch, name, tamper):
    cert = json.loads(json.dumps(certs[name]))
    tamper(_a2(cert)["evidence"])
    path = tmp_path / "cert.json"
    write_certificate(path, cert)
    monkeypatch.chdir(ROOT)
    code = main(["check", str(path)])
    out, err = capsys.readouterr()
    assert code == 3
    assert "claim 'assumption_2'" in out + err, out + err


def test_sampled_data_is_verified_and_a_tampered_margin_exits_3(certs, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    cert = json.loads(json.dumps(certs["di-positive-bounded"]))
    sd = next(c for c in cert["claims"] if c["id"] == "sampled_data")
    assert sd["status"] == "proved"
    path = tmp_path / "ok.json"
    write_certificate(path, cert)
    report = tmp_path / "report.json"
    assert main(["check", str(path), "--json", str(report)]) in (0, 1)
    verdicts = {c["id"]: (c["status"], c["verdict"]) for c in json.loads(report.read_text())["claims"]}
    assert verdicts["sampled_data"] == ("proved", "verified")
    capsys.readouterr()
    sd["evidence"]["nu"]["h_e"] = "1/1000000"
    write_certificate(path, cert)
    assert main(["check", str(path)]) == 3
    out, err = capsys.readouterr()
    assert "claim 'sampled_data'" in out + err


def test_design_margin_proves_sampled_data_and_a_lowered_margin_exits_3(tmp_path, capsys, monkeypatch):
    """With low_level.sampled_data_margin = 0.2 >= nu the tightening is checked, not trusted."""
    monkeypatch.chdir(ROOT)
    path = tmp_path / "margin.json"
    assert main(["certify", str(ROOT / "examples" / "assumption2" / "di-positive-bounded-margin.toml"),
                 "-o", str(path)]) in (0, 1)
    cert = json.loads(path.read_text())
    sd = next(c for c in cert["claims"] if c["id"] == "sampled_data")
    assert sd["status"] == "proved" and sd["evidence"]["low_level_margin"] == "1/5"
    assert not any("low_level.sampled_data_margin" in t for t in sd["trusted"])
    report = tmp_path / "report.json"
    assert main(["check", str(path), "--json", str(report)]) in (0, 1)
    verdicts = {c["id"]: (c["status"], c["verdict"]) for c in json.loads(report.read_text())["claims"]}
    assert verdicts["sampled_data"] == ("proved", "verified")
    capsys.readouterr()
    sd["evidence"]["low_level_margin"] = "1/10"          # below nu = 0.1742...
    write_certificate(path, cert)
    assert main(["check", str(path)]) == 3
    out, err = capsys.readouterr()
    assert "claim 'sampled_data'" in out + err
