"""What a claim takes on trust is the checker's list, not the certificate's.

The checker derives, per claim kind, design, status and evidence, what each claim takes on
trust (mrverify/check/claims/caveats.py); a certificate that omits an item (or a derived
claim that omits one of its closure's) is rejected naming the claim and ``trusted``; an
extra item is accepted and not printed; what ``check`` prints is the checker's list.
"""

from __future__ import annotations

import copy
import json
import re
import time
from pathlib import Path

import pytest

from mrverify.certify import certify
from mrverify.check import check_certificate
from mrverify.check.claims import caveats
from mrverify.cli import main
from mrverify.design import load_design
from mrverify.format import write_certificate

ROOT = Path(__file__).resolve().parents[2]
SCALAR = ROOT / "examples" / "scalar" / "scalar.toml"


@pytest.fixture(scope="module")
def scalar(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("caveats")
    cert = certify(load_design(SCALAR), design_path=str(SCALAR))
    path = tmp / "scalar.json"
    write_certificate(path, cert)
    return tmp, cert, path


def _write(tmp: Path, cert: dict, name: str) -> Path:
    path = tmp / f"{name}.json"
    path.write_text(json.dumps(cert))
    return path


def _items(cert: dict) -> list[tuple[str, str]]:
    return sorted({(c["id"], t) for c in cert["claims"] for t in c["trusted"]})


def test_the_certificate_is_accepted_as_generated(scalar):
    _, _, path = scalar
    report = check_certificate(path)
    assert report.rejected is None and report.exit_code == 1


def test_deleting_every_trusted_item_is_rejected(scalar):
    tmp, cert, _ = scalar
    bare = copy.deepcopy(cert)
    for c in bare["claims"]:
        c["trusted"] = []
    report = check_certificate(_write(tmp, bare, "bare"))
    assert report.exit_code == 3
    assert re.match(r"claim '\w+': trusted: omits ", report.rejected), report.rejected
    # the checker's list is still what it reports, not the (empty) certificate's
    listed = {r.id: r.trusted for r in report.results}
    assert caveats.PLANT in listed["assumption_1"]


def test_deleting_one_item_of_each_kind_is_rejected(scalar):
    tmp, cert, _ = scalar
    items = _items(cert)
    assert len({t for _, t in items}) >= 8
    for k, (cid, text) in enumerate(items):
        bad = copy.deepcopy(cert)
        c = next(c for c in bad["claims"] if c["id"] == cid)
        c["trusted"].remove(text)
        report = check_certificate(_write(tmp, bad, f"one{k}"))
        assert report.exit_code == 3, (cid, text)
        assert report.rejected.startswith(f"claim '{cid}': trusted: omits "), report.rejected


def test_an_extra_item_is_accepted_and_not_printed(scalar, capsys):
    tmp, cert, _ = scalar
    more = copy.deepcopy(cert)
    for c in more["claims"]:
        c["trusted"].append("the weather is fine")
    path = _write(tmp, more, "extra")
    assert main(["check", str(path)]) == 1
    assert "the weather is fine" not in capsys.readouterr().out


def _printed_trust(out: str) -> list[str]:
    lines = out.splitlines()
    start = lines.index("taken on trust (not checked):")
    items = []
    for line in lines[start + 1:]:
        if not line.startswith("  - "):
            break
        items.append(line[4:])
    return items


def test_printed_and_json_caveats_are_the_checkers(scalar, capsys, tmp_path):
    tmp, cert, _ = scalar
    # the certificate words its caveats with extras and in another order: the output is
    # the checker's list all the same
    shuffled = copy.deepcopy(cert)
    for c in shuffled["claims"]:
        c["trusted"] = list(reversed(c["trusted"])) + ["an extra caveat"]
    path = _write(tmp, shuffled, "shuffled")
    report_path = tmp_path / "r.json"
    assert main(["check", str(path), "--json", str(report_path)]) == 1
    out = capsys.readouterr().out
    report = check_certificate(path)
    expected = list(dict.fromkeys(t for r in report.results for t in r.trusted))
    assert _printed_trust(out) == expected
    # scalar: every closed leaf of assumption_2's tree is strict and c1 > 0 with no margin, so
    # the QP's regularity is proved, not taken on trust
    assert set(expected) == {
        caveats.PLANNER_ENFORCES, caveats.PLANT, caveats.LIPSCHITZ_DOMAIN, caveats.ARB,
        caveats.PLANNER_PROBLEM, caveats.RESET, caveats.TIGHTENING,
        caveats.HELD, caveats.STAYS_IN_D}
    data = json.loads(report_path.read_text())
    by_id = {c["id"]: c["trusted"] for c in data["claims"]}
    assert by_id["assumption_1"] == [caveats.PLANT, caveats.LIPSCHITZ_DOMAIN]
    assert by_id["constraint_sets"] == [] and by_id["S_e_outer"] == []
    # scalar: assumption_2 proves that I lies in D, so it does not take x staying in D on
    # trust; sampled_data has no evidence (U is unbounded: no margin), so it keeps the item
    assert caveats.STAYS_IN_D not in by_id["assumption_2"]
    assert caveats.STAYS_IN_D in by_id["sampled_data"]
    # one planner period's reach lies strictly inside D, so the theorems keep x in D
    assert set(by_id["theorem_1_sampled_data"]) == set(expected) - {caveats.STAYS_IN_D}


def test_too_many_items_are_rejected_quickly(scalar):
    tmp, cert, _ = scalar
    many = copy.deepcopy(cert)
    t1 = next(c for c in many["claims"] if c["id"] == "theorem_1")
    t1["trusted"] += [f"caveat {i}" for i in range(60_000)]
    start = time.perf_counter()
    report = check_certificate(_write(tmp, many, "many"))
    assert report.exit_code == 3
    assert "trusted: 60007 items, more than the 1000" in report.rejected or \
        "trusted" in report.rejected, report.rejected
    assert time.perf_counter() - start < 60


class _Ctx:
    _cache: dict = {}
    design = None


def test_status_and_evidence_change_the_lists():
    ctx = _Ctx()
    env = {"id": "assumption_2_envelope", "status": "proved", "evidence": {}}
    assert caveats.ENVELOPE_STAYS in caveats.required(env, ctx)
    assert caveats.ENVELOPE_STAYS not in caveats.required({**env, "status": "failed"}, ctx)
    a2 = {"id": "assumption_2", "status": "inconclusive", "evidence": {}}
    assert caveats.STAYS_IN_D in caveats.required(a2, ctx)           # not attempted: kept
    assert caveats.STAYS_IN_D not in caveats.required({**a2, "status": "failed"}, ctx)
    tube = {"id": "tube", "status": "proved", "evidence": {}}
    assert caveats.required(tube, ctx) == (caveats.PLANNER_ENFORCES,)
    assert caveats.required({**tube, "status": "inconclusive"}, ctx) == ()
    sd = {"id": "sampled_data", "status": "inconclusive", "evidence": {}}
    assert caveats.TIGHTENING in caveats.required(sd, ctx)
    derived = caveats.required({"id": "theorem_1", "status": "failed", "evidence": {}}, ctx,
                               ["tube", "assumption_1"],
                               {"tube": (caveats.PLANNER_ENFORCES,), "assumption_1": (caveats.PLANT,)})
    assert set(derived) == {caveats.PLANNER_ENFORCES, caveats.PLANT}


WORDS = re.compile(r"\b(issue|issues|item|items|session|sessions)\b", re.IGNORECASE)


def test_no_caveat_mentions_issues_items_or_sessions(scalar):
    _, cert, _ = scalar
    for c in cert["claims"]:
        for text in c["trusted"] + [c["method"], c["statement"]["words"], c["remaining"] or ""]:
            assert not WORDS.search(text), (c["id"], text)
    for name in caveats.__all__:
        value = getattr(caveats, name)
        if isinstance(value, str):
            assert not WORDS.search(value), name
