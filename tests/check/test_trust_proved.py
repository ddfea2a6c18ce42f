"""Items that leave ``trusted`` when the checker proves them or the design says who checks them.

* Regularity of the QP (``assumption_2``): a tree whose every closed leaf has every row strictly
  positive (``evidence.strict``, re-evaluated by the checker with ``> 0``), U with interior,
  c1 > 0 and the low level's margin exactly 0 (from the design) prove it; otherwise it stays.
* "The closed loop keeps x in D" for ``theorem_1`` where one planner period's reach from X
  under V, plus S_e, lies strictly inside D (``constraint_sets.evidence.x_in_D``, decided by
  the checker itself in arb); ``assumption_2`` and ``sampled_data`` (claims on I ∩ D) keep it.
* The planner's items under ``checked_at_run_time`` for a design with ``[runtime] monitor =
  true``; any other design has none, and a certificate whose list differs is rejected.

The certificates are generated here (scalar-floor takes about a second) into tmp dirs.
"""

from __future__ import annotations

import copy
import json
from fractions import Fraction
from pathlib import Path

import pytest

from mrverify.certify import certify
from mrverify.check import check_certificate
from mrverify.check.claims import caveats
from mrverify.design import load_design
from mrverify.format import write_certificate
from tests.check import _certs

ROOT = Path(__file__).resolve().parents[2]
FLOOR = ROOT / "examples" / "scalar" / "scalar-floor.toml"
RUN_TIME = {_certs.ENFORCES, _certs.PROBLEM, _certs.RESET}


def _design(tmp: Path, name: str, extra: str = "", old: str = "", new: str = "") -> Path:
    text = FLOOR.read_text()
    if old:
        assert old in text
        text = text.replace(old, new, 1)
    path = tmp / f"{name}.toml"
    path.write_text(text + extra)
    return path


def _cert(path: Path) -> dict:
    return json.loads(json.dumps(certify(load_design(path), design_path=str(path))))


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("trust")
    floor = _design(tmp, "floor")
    margin = _design(tmp, "margin", old="alpha_e = 10.0", new="alpha_e = 10.0\nsampled_data_margin = 0.001")
    monitor = _design(tmp, "monitor", extra="\n[runtime]\nmonitor = true\n")
    narrow = _design(tmp, "narrow", old="domain = { lower = [-2.0], upper = [2.0] }",
                     new="domain = { lower = [-1.08], upper = [1.08] }")
    return tmp, {"floor": (floor, _cert(floor)), "margin": (margin, _cert(margin)),
                 "monitor": (monitor, _cert(monitor)), "narrow": (narrow, _cert(narrow))}


def _check(tmp: Path, cert: dict, name: str):
    path = tmp / f"{name}.json"
    write_certificate(path, cert) if name.startswith("ok") else path.write_text(json.dumps(cert))
    return check_certificate(path)


def _claim(cert: dict, cid: str) -> dict:
    return next(c for c in cert["claims"] if c["id"] == cid)


def _result(report, cid: str):
    return next(r for r in report.results if r.id == cid)


# ------------------------------------------------------------------ regularity
def test_regularity_leaves_trusted_where_the_tree_is_strict(made):
    tmp, certs = made
    _, cert = certs["floor"]
    a2 = _claim(cert, "assumption_2")
    assert a2["status"] == "proved" and a2["evidence"]["strict"] is True
    assert _certs.REGULARITY not in a2["trusted"]
    assert "Hager 1979" in a2["method"] and "Morris, Powell and Ames 2013" in a2["method"]
    assert _certs.REGULARITY not in _claim(cert, "theorem_1")["trusted"]
    report = _check(tmp, cert, "ok-floor")
    assert report.rejected is None and report.exit_code == 0
    for cid in ("assumption_2", "theorem_1"):
        assert _certs.REGULARITY not in _result(report, cid).trusted
        assert _certs.ARB in _result(report, cid).trusted


def test_regularity_stays_where_the_low_level_margin_is_not_0(made):
    tmp, certs = made
    _, cert = certs["margin"]
    a2 = _claim(cert, "assumption_2")
    assert a2["status"] == "proved" and a2["evidence"]["strict"] is True   # strict, yet not the QP run
    assert _certs.REGULARITY in a2["trusted"] and "Hager" not in a2["method"]
    report = _check(tmp, cert, "ok-margin")
    assert report.rejected is None and _certs.REGULARITY in _result(report, "assumption_2").trusted
    forged = copy.deepcopy(cert)
    for c in forged["claims"]:
        c["trusted"] = [t for t in c["trusted"] if t != _certs.REGULARITY]
    report = _check(tmp, forged, "margin-dropped")
    assert report.exit_code == 3 and "'assumption_2'" in report.rejected and "trusted" in report.rejected


def test_dropping_strict_brings_regularity_back(made):
    tmp, certs = made
    cert = copy.deepcopy(certs["floor"][1])
    del _claim(cert, "assumption_2")["evidence"]["strict"]
    report = _check(tmp, cert, "no-strict")
    assert report.exit_code == 3 and "'assumption_2'" in report.rejected
    assert "regularity" in report.rejected
    for cid in ("assumption_2", "theorem_1", "property_3", "theorem_1_sampled_data"):
        c = _claim(cert, cid)
        if cid in ("assumption_2", "theorem_1", "theorem_1_sampled_data"):
            c["trusted"].append(_certs.REGULARITY)
    report = _check(tmp, cert, "no-strict-listed")
    assert report.rejected is None and report.exit_code == 0
    assert _certs.REGULARITY in _result(report, "theorem_1").trusted


def test_strictness_the_numbers_do_not_have_is_rejected(made):
    """h_x = 0 (S_x = R): its row is 0 + 0 u, >= 0 on every leaf but never > 0, so no u
    satisfies it strictly (no Slater point); the generator does not claim strictness."""
    tmp, _ = made
    design = _design(tmp, "zero", old='h_x = "x + 1.5"', new='h_x = "0"')
    cert = _cert(design)
    a2 = _claim(cert, "assumption_2")
    assert a2["status"] == "proved" and "tree" in a2["evidence"] and "strict" not in a2["evidence"]
    assert _certs.REGULARITY in a2["trusted"]
    assert _check(tmp, cert, "ok-zero").rejected is None
    forged = copy.deepcopy(cert)
    _claim(forged, "assumption_2")["evidence"]["strict"] = True
    report = _check(tmp, forged, "forged-strict")          # strictness stated, regularity still listed
    assert report.exit_code == 3 and "'assumption_2'" in report.rejected
    assert "> 0 is not proved" in report.rejected
    for c in forged["claims"]:                              # and with regularity dropped as well
        c["trusted"] = [t for t in c["trusted"] if t != _certs.REGULARITY]
    report = _check(tmp, forged, "forged-strict-dropped")
    assert report.exit_code == 3 and "'assumption_2'" in report.rejected


def test_a_zero_margin_is_not_strict():
    """The leaf check itself: the exact enclosure 0 passes ``>= 0`` and fails ``> 0``."""
    from flint import arb

    from mrverify.check.assumption2.leaves import _holds

    assert _holds(arb(0), strict=False) and not _holds(arb(0), strict=True)
    assert _holds(arb(1), strict=True) and not _holds(arb("-1e-30"), strict=False)


def test_the_checker_derives_regularity_from_the_design_not_the_method(made):
    tmp, certs = made
    _, cert = certs["margin"]
    a2 = copy.deepcopy(_claim(cert, "assumption_2"))
    a2["method"] += certs["floor"][1]["claims"][0]["method"] + " (Hager 1979)"

    class Ctx:                                           # the margin design, as the checker sees it
        design = load_design(certs["margin"][0])
        _cache: dict = {}

    assert not caveats.regularity_proved(a2, Ctx())
    Ctx.design = load_design(certs["floor"][0])
    Ctx._cache = {}
    assert caveats.regularity_proved(a2, Ctx())
    a2["status"] = "inconclusive"
    assert not caveats.regularity_proved(a2, Ctx())


# ------------------------------------------------------------------ checked at run time
def test_the_runtime_design_lists_the_planner_items_as_checked_at_run_time(made):
    tmp, certs = made
    _, cert = certs["monitor"]
    for c in cert["claims"]:
        assert not RUN_TIME & set(c["trusted"]), c["id"]
    assert set(_claim(cert, "theorem_1")["checked_at_run_time"]) == RUN_TIME
    assert _claim(cert, "tube")["checked_at_run_time"] == [_certs.ENFORCES]
    assert _claim(cert, "property_4")["checked_at_run_time"] == [_certs.RESET]
    assert _claim(cert, "mpc_initial_feasibility")["checked_at_run_time"] == [_certs.PROBLEM]
    assert "checked_at_run_time" not in _claim(cert, "assumption_2")
    report = _check(tmp, cert, "ok-monitor")
    assert report.rejected is None and report.exit_code == 0
    t1 = _result(report, "theorem_1")
    assert set(t1.checked_at_run_time) == RUN_TIME and not RUN_TIME & set(t1.trusted)
    assert set(report.to_dict()["claims"][0]) >= {"trusted", "checked_at_run_time"}
    assert "checked at run time by the certified runtime" in report.table()


def test_without_the_runtime_nothing_is_checked_at_run_time(made):
    _, certs = made
    for name in ("floor", "margin"):
        cert = certs[name][1]
        assert all("checked_at_run_time" not in c for c in cert["claims"])
        assert RUN_TIME <= set(_claim(cert, "theorem_1")["trusted"])


def _move(cert: dict, items: set[str]) -> dict:
    out = copy.deepcopy(cert)
    for c in out["claims"]:
        moved = [t for t in c["trusted"] if t in items]
        if moved:
            c["trusted"] = [t for t in c["trusted"] if t not in items]
            c["checked_at_run_time"] = moved
    return out


def _strip(cert: dict) -> dict:
    out = copy.deepcopy(cert)
    for c in out["claims"]:
        c.pop("checked_at_run_time", None)
    return out


def _back(cert: dict) -> dict:
    out = copy.deepcopy(cert)
    for c in out["claims"]:
        c["trusted"] += c.pop("checked_at_run_time", [])
    return out


def _extra(cert: dict) -> dict:
    out = copy.deepcopy(cert)
    sd = _claim(out, "sampled_data")
    sd["trusted"] = [t for t in sd["trusted"] if t != _certs.HELD]
    sd["checked_at_run_time"] = [_certs.HELD]
    return out


def _twice(cert: dict) -> dict:
    out = copy.deepcopy(cert)
    _claim(out, "tube")["checked_at_run_time"] *= 2
    return out


HOSTILE = [
    # (name, which certificate, forgery, a claim id the rejection names, valid under the schema)
    ("moved_on_a_design_without_the_runtime", "floor", lambda c: _move(c, RUN_TIME), "'tube'", True),
    ("only_the_reset_moved_without_the_runtime", "floor", lambda c: _move(c, {_certs.RESET}),
     "'property_4'", True),
    ("runtime_design_with_no_list", "monitor", _strip, "'tube'", True),
    ("runtime_design_items_back_in_trusted", "monitor", _back, "'tube'", True),
    ("runtime_design_claims_the_hold_checked", "monitor", _extra, "'sampled_data'", True),
    ("runtime_design_item_twice", "monitor", _twice, "'tube'", False),
]


@pytest.mark.parametrize(("which", "forge", "names", "schema_ok"), [h[1:] for h in HOSTILE],
                         ids=[h[0] for h in HOSTILE])
def test_a_list_the_checker_does_not_derive_is_rejected(made, which, forge, names, schema_ok):
    tmp, certs = made
    report = _check(tmp, forge(certs[which][1]), "hostile")
    assert report.exit_code == 3, [(r.id, r.verdict.message) for r in report.results]
    assert names in report.rejected
    assert ("checked_at_run_time" in report.rejected) if schema_ok else True


# ------------------------------------------------------------------ x stays in D
def test_x_stays_in_d_leaves_the_theorems_where_the_reach_is_inside_d(made):
    tmp, certs = made
    _, cert = certs["floor"]        # X = [-1, 1], V = [-1, 1], |e| <= 1/10: reach [-1.1, 1.1] in (-2, 2)
    assert _claim(cert, "constraint_sets")["evidence"]["x_in_D"]["holds"] is True
    for cid in ("theorem_1", "theorem_1_sampled_data"):
        assert _certs.STAYS not in _claim(cert, cid)["trusted"], cid
    for cid in ("assumption_2", "sampled_data"):
        assert _certs.STAYS in _claim(cert, cid)["trusted"], cid
    report = _check(tmp, cert, "ok-floor-stays")
    assert report.rejected is None and report.exit_code == 0
    assert _certs.STAYS not in _result(report, "theorem_1").trusted
    assert _certs.STAYS in _result(report, "assumption_2").trusted


def test_x_stays_in_d_stays_trusted_where_the_reach_leaves_d(made):
    tmp, certs = made
    _, cert = certs["narrow"]       # D = [-1.08, 1.08]: the reach [-1.1, 1.1] is not inside
    assert _claim(cert, "constraint_sets")["evidence"]["x_in_D"]["holds"] is False
    assert _certs.STAYS in _claim(cert, "theorem_1")["trusted"]
    report = _check(tmp, cert, "ok-narrow")
    assert report.rejected is None and _certs.STAYS in _result(report, "theorem_1").trusted
    forged = copy.deepcopy(cert)
    for cid in ("theorem_1", "theorem_1_sampled_data"):
        c = _claim(forged, cid)
        c["trusted"] = [t for t in c["trusted"] if t != _certs.STAYS]
    report = _check(tmp, forged, "narrow-dropped")
    assert report.exit_code == 3 and "'theorem_1'" in report.rejected and "trusted" in report.rejected
    forged = copy.deepcopy(cert)
    forged_cs = _claim(forged, "constraint_sets")["evidence"]["x_in_D"]
    forged_cs["holds"] = True
    report = _check(tmp, forged, "narrow-claimed")
    assert report.exit_code == 3 and "'constraint_sets'" in report.rejected and "x_in_D" in report.rejected


def test_x_in_d_stated_false_where_the_checker_proves_it_claims_less(made):
    tmp, certs = made
    cert = copy.deepcopy(certs["floor"][1])
    _claim(cert, "constraint_sets")["evidence"]["x_in_D"]["holds"] = False
    report = _check(tmp, cert, "floor-modest")
    assert report.rejected is None and report.exit_code == 0
    assert _certs.STAYS not in _result(report, "theorem_1").trusted    # the checker's own decision


def test_the_reach_decision_is_the_arithmetic():
    """The checker's decision on hand-made data: x_dot = -x + w, T = 1/2, X = V = [-1, 1],
    |e| <= 1/10: the reach is [-1.1, 1.1]; D = [-1.11, 1.11] holds, [-1.09, 1.09] does not."""
    from mrverify.check.claims.stays_in_d import decide

    class Data:
        n, d, states = 1, 1, ("x",)
        T = Fraction(1, 2)
        A, B = ((Fraction(-1),),), ((Fraction(1),),)
        reset_T, reset_p = ((Fraction(1),),), (Fraction(0),)
        Q_e = ((Fraction(100),),)
        X_A, X_b = ((Fraction(1),), (Fraction(-1),)), (Fraction(1), Fraction(1))
        V_A, V_b = ((Fraction(1),), (Fraction(-1),)), (Fraction(1), Fraction(1))
        dom_lo, dom_hi = (Fraction(-111, 100),), (Fraction(111, 100),)

    assert decide(Data)[0] is True
    Data.dom_lo, Data.dom_hi = (Fraction(-109, 100),), (Fraction(109, 100),)
    assert decide(Data)[0] is False
    Data.dom_lo, Data.dom_hi = (Fraction(-111, 100),), (Fraction(111, 100),)
    Data.reset_p = (Fraction(1, 100),)
    assert decide(Data) == (False, "the reset is not the identity")
    Data.reset_p = (Fraction(0),)
    Data.X_A, Data.X_b = ((Fraction(1),),), (Fraction(1),)          # no lower bound of X
    assert decide(Data)[0] is False


def test_a_tree_with_open_boxes_proves_no_strict_margin(made):
    """Proved by SOS with a tree that has open boxes: ``strict`` covers only the closed leaves,
    so regularity stays trusted (the checker counts the open leaves itself)."""
    tmp, certs = made
    _, cert = certs["floor"]
    a2 = copy.deepcopy(_claim(cert, "assumption_2"))
    assert "sos" in a2["evidence"]

    class Ctx:
        design = load_design(certs["floor"][0])
        _cache: dict = {}

    assert caveats.regularity_proved(a2, Ctx())
    tree = a2["evidence"]["tree"]
    i = next(k for k, n in enumerate(tree) if n.get("leaf") == "u")
    tree[i] = {"leaf": "open", "box": tree[i]["box"]}
    assert not caveats.regularity_proved(a2, Ctx())
    forged = copy.deepcopy(cert)
    _claim(forged, "assumption_2")["evidence"]["tree"] = tree
    report = _check(tmp, forged, "open-leaf")              # SOS proves it; regularity not listed
    assert report.exit_code == 3 and "'assumption_2'" in report.rejected and "regularity" in report.rejected
