"""The certificate format: schema files, validation, reading and atomic writing."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

from mrverify.format import (
    SCHEMA_ID,
    CertificateInvalid,
    CertificateUnreadable,
    dumps,
    load_schema,
    read_certificate,
    schema_files,
    validate,
    write_certificate,
)

ROOT = Path(__file__).resolve().parents[2]
IDS = ["S_e_outer", "tube", "terminal_set_rpi", "assumption_1", "assumption_2", "assumption_3",
       "mpc_initial_feasibility", "property_3", "property_4", "sampled_data", "theorem_1",
       "theorem_1_sampled_data"]


def minimal() -> dict:
    claims = [{"id": i, "statement": {"words": "w", "symbols": "s"}, "status": "inconclusive",
               "method": "m", "depends_on": [], "trusted": [], "seconds": 0.0, "evidence": {},
               "remaining": "everything"} for i in IDS]
    return {
        "schema": SCHEMA_ID, "tool": {"name": "mrverify", "version": "0.1.0"}, "solvers": [],
        "design": {"name": "scalar", "sha256": "0" * 64, "path": "scalar.toml"},
        "created": "2026-12-16T00:00:00Z",
        "data": {"states": ["x"], "inputs": ["u"], "period": "1/2", "horizon": 2,
                 "A": [["0"]], "B": [["1"]], "reset": {"T": [["1"]], "p": ["0"]},
                 "Q_e": [["100"]], "K": [["-1"]],
                 "S_e_outer": {"A": [["1"], ["-1"]], "b": ["1/10", "1/10"]},
                 "X": {"A": [["1"], ["-1"]], "b": ["1", "1"]},
                 "V": {"A": [["1"], ["-1"]], "b": ["2", "2"]}, "X_F": None,
                 "initial_state": ["1/2"], "domain": {"lower": ["-1"], "upper": ["1"]},
                 "A_K": {"center": [["1/2"]], "radius": [["1/1000000"]]}},
        "claims": claims,
    }


def test_schema_copy_in_certificates_is_identical():
    shipped = schema_files()["mrverify-certificate-1.json"]
    assert (ROOT / "certificates" / "schema.json").read_text(encoding="utf-8") == shipped


def test_every_evidence_schema_is_referenced_and_shipped():
    files = schema_files()
    text = files["mrverify-certificate-1.json"]
    for name in files:
        if name.startswith("evidence/") and name != "evidence/refutation.json":
            assert f'"{name}"' in text, name
    assert load_schema()["properties"]["schema"]["const"] == SCHEMA_ID


def test_minimal_certificate_round_trips(tmp_path):
    cert = minimal()
    path = tmp_path / "sub" / "c.json"
    write_certificate(path, cert)
    assert read_certificate(path) == cert
    assert path.read_text(encoding="utf-8") == dumps(cert)
    assert [p.name for p in path.parent.iterdir()] == ["c.json"]  # no temporary left


def _set(d: dict, keys: list, value) -> dict:
    d = copy.deepcopy(d)
    target = d
    for k in keys[:-1]:
        target = target[k]
    target[keys[-1]] = value
    return d


@pytest.mark.parametrize("keys, value, match", [
    (["data", "period"], 0.5, r"\$\.data\.period"),
    (["data", "K", 0, 0], -1.0, r"\$\.data\.K\[0\]\[0\]"),
    (["data", "K", 0, 0], "-1.0", r"\$\.data\.K\[0\]\[0\]"),
    (["data", "A_K", "radius", 0, 0], "-1/10", r"\$\.data\.A_K\.radius"),
    (["data", "period"], "1/0", r"\$\.data\.period"),
    (["data", "extra"], "1", r"extra"),
    (["claims", 1, "evidence"], {"bogus": 1}, r"claim 'tube' \(\$\.claims\[1\]"),
    (["claims", 1, "status"], "maybe", r"claim 'tube'"),
    (["claims", 1, "confidence"], "high", r"claim 'tube'.*confidence"),
    (["claims", 3, "id"], "assumption_9", r"claims\[3\]\.id"),
    (["design", "sha256"], "xyz", r"\$\.design\.sha256"),
    (["tool"], {"name": "mrverify"}, r"\$\.tool"),
])
def test_schema_rejects(keys, value, match):
    with pytest.raises(CertificateInvalid, match=match):
        validate(_set(minimal(), keys, value), "c.json")


def test_writer_validates_and_writes_nothing(tmp_path):
    path = tmp_path / "c.json"
    with pytest.raises(CertificateInvalid):
        write_certificate(path, _set(minimal(), ["data", "period"], 0.5))
    assert not path.exists() and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("text, match", [
    ("{not json", r"is not valid JSON"),
    ('{"schema": "mrverify-certificate/2"}', r"\$\.schema: expected 'mrverify-certificate/1'"),
    ('{"a": NaN}', r"NaN is not a JSON number"),
    ("[1, 2]", r"expected a JSON object"),
    (b"\xff\xfe", r"UTF-8"),
])
def test_unreadable(tmp_path, text, match):
    path = tmp_path / "c.json"
    (path.write_bytes if isinstance(text, bytes) else path.write_text)(text)
    with pytest.raises(CertificateUnreadable, match=match):
        read_certificate(path)


def test_missing_file(tmp_path):
    with pytest.raises(CertificateUnreadable, match=r"cannot be read"):
        read_certificate(tmp_path / "nope.json")


def test_json_numbers_where_the_checker_does_not_rely_on_them():
    cert = minimal()
    json.dumps(cert)
    cert["claims"][0]["seconds"] = 1.25
    validate(cert)
