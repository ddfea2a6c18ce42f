"""theorem_1 takes on trust what its hypotheses do, and the checker holds it to that.

The scalar design with h_x = 4 - x^2 over D = [-2, 2]: S_x is D, so assumption_2 covers
all of I and neither it nor theorem_1 lists "x stays in D". With D = [-3, 3] and no h_x
(the x variable kept through f = -x^3) the trust is listed and reaches theorem_1.
"""

from __future__ import annotations

import copy
from pathlib import Path

import pytest

from mrverify.certify import certify
from mrverify.certify.claims import DERIVED
from mrverify.check import check_certificate
from mrverify.check.assumption2.domain import STAYS_PHRASE
from mrverify.design import load_design
from mrverify.format import dumps

SCALAR = (Path(__file__).resolve().parents[2] / "examples" / "scalar" / "scalar.toml").read_text()


def _design(tmp_path, h_x: str | None, f: str = "-x", domain: str = "[-2.0], upper = [2.0]"):
    text = SCALAR.replace('name = "scalar"', 'name = "scalar-domain"').replace('f = ["-x"]', f'f = ["{f}"]')
    if h_x is not None:
        text = text.replace("V = { lower = [-1.0], upper = [1.0] }",
                            f'V = {{ lower = [-1.0], upper = [1.0] }}\nh_x = "{h_x}"')
    text = text.replace("domain = { lower = [-2.0], upper = [2.0] }", f"domain = {{ lower = {domain} }}")
    path = tmp_path / "d.toml"
    path.write_text(text)
    return load_design(path)


def _by_id(cert: dict) -> dict:
    return {c["id"]: c for c in cert["claims"]}


@pytest.fixture(scope="module")
def certs(tmp_path_factory):
    out = {}
    for key, args in {"implied": ("4 - x**2",), "kept": (None, "-x**3", "[-3.0], upper = [3.0]")}.items():
        tmp = tmp_path_factory.mktemp(key)
        design = _design(tmp, *args)
        out[key] = (tmp, certify(design))
    return out


@pytest.mark.parametrize("key", ["implied", "kept"])
def test_derived_claims_carry_the_trust_of_their_closure(certs, key):
    _, cert = certs[key]
    by_id = _by_id(cert)
    a2 = by_id["assumption_2"]
    assert a2["status"] == "proved", a2["remaining"]
    listed = any(STAYS_PHRASE in t for t in a2["trusted"])
    assert listed is (key == "kept")
    assert a2["evidence"]["domain"]["holds"] == ("implied_by_S_x" if key == "implied" else "trusted")
    sd_listed = any(STAYS_PHRASE in t for t in by_id["sampled_data"]["trusted"])
    # X = V = [-1, 1], |e| <= 1/10, D = [-2, 2] or [-3, 3]: one planner period's reach lies
    # strictly inside D, so the theorems keep x in D (proved; constraint_sets.x_in_D)
    reach = by_id["constraint_sets"]["evidence"]["x_in_D"]["holds"]
    assert reach is True

    def stays(items):
        return {t for t in items if STAYS_PHRASE not in t}

    for cid in DERIVED:
        own = by_id[cid]["trusted"]
        assert set(own) >= stays(by_id["assumption_2"]["trusted"]) or cid == "property_3"
        # a derived claim carries the item where a claim of its closure does, unless the
        # theorem proves it
        expected = {"property_3": False, "theorem_1": listed and not reach,
                    "theorem_1_sampled_data": (listed or sd_listed) and not reach}[cid]
        assert any(STAYS_PHRASE in t for t in own) is expected, cid
    assert set(by_id["theorem_1_sampled_data"]["trusted"]) >= stays(by_id["sampled_data"]["trusted"])


@pytest.mark.parametrize("key", ["implied", "kept"])
def test_checker_accepts_then_rejects_a_theorem_that_drops_trust(certs, key):
    tmp, cert = certs[key]
    good = tmp / "good.json"
    good.write_text(dumps(cert))
    report = check_certificate(good)
    assert report.exit_code in (0, 1) and report.rejected is None, report.table()
    bad = copy.deepcopy(cert)
    t1 = _by_id(bad)["theorem_1"]
    dropped = t1["trusted"].pop(0)
    path = tmp / "bad.json"
    path.write_text(dumps(bad))
    report = check_certificate(path)
    assert report.exit_code == 3 and "'theorem_1'" in report.rejected, report.table()
    assert "trusted: omits" in report.rejected and dropped[:20] in report.rejected
