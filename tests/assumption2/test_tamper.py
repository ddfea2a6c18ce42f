"""The checker rejects a tampered ``assumption_2`` claim, naming the claim and the item."""

from __future__ import annotations

import copy
import json
import re

import pytest

from mrverify.check.claims.assumption_2 import check as _check
from mrverify.check.claims.assumption_2 import verify

from .outcome import outcome

check = outcome(_check)


def _first(nodes, pred):
    return next(i for i, n in enumerate(nodes) if pred(n))


def _drop_leaf(c):
    del c["evidence"]["tree"][_first(c["evidence"]["tree"], lambda n: "leaf" in n)]


def _move_endpoint(c):
    leaf = c["evidence"]["tree"][_first(c["evidence"]["tree"], lambda n: "leaf" in n)]
    leaf["box"][0][1] = leaf["box"][0][1] + "1"          # a different rational upper end


def _move_split(c):
    node = c["evidence"]["tree"][_first(c["evidence"]["tree"], lambda n: "split" in n)]
    node["at"] = "1000"


def _big_u(c):
    leaf = c["evidence"]["tree"][_first(c["evidence"]["tree"], lambda n: n.get("leaf") == "u")]
    leaf["u"] = ["-1000000"]


def _flip_sign(c):
    leaf = c["evidence"]["tree"][_first(c["evidence"]["tree"], lambda n: n.get("leaf") == "sign")]
    leaf["sign"] = -leaf["sign"]


def _relabel_outside(c):
    leaf = c["evidence"]["tree"][_first(c["evidence"]["tree"], lambda n: n.get("leaf") == "sign")]
    del leaf["sign"]
    leaf["leaf"] = "outside_S_e"


def _shrink_root(c):
    c["evidence"]["condition"]["box"][0][1] = "1/10"


def _change_row(c):
    c["evidence"]["condition"]["rows"][0]["psi"] += " + 1"


def _bounded_u(c):
    c["evidence"]["condition"]["U"] = [["-1", "1"]]


def _extra_node(c):
    c["evidence"]["tree"].append(copy.deepcopy(c["evidence"]["tree"][-1]))


PROVED_TAMPERS = [
    (_drop_leaf, "not the box its place|not covered"),
    (_move_endpoint, "leaves do not cover"),
    (_move_split, "not inside its box"),
    (_big_u, "psi \\+ a u - mu h_e >= 0 is not proved"),
    (_flip_sign, "sign of a row's L_g h is not fixed"),
    (_relabel_outside, "h_e < 0 is not proved"),
    (_shrink_root, "does not contain"),
    (_change_row, "not the row the design gives"),
    (_bounded_u, "condition.U differs"),
    (_extra_node, "extra nodes"),
]


@pytest.mark.parametrize(("tamper", "match"), PROVED_TAMPERS, ids=[t.__name__ for t, _ in PROVED_TAMPERS])
def test_tampered_proof_is_rejected(di, tamper, match):
    design, claim = di("di-positive")
    assert check(claim, design)[0]
    bad = copy.deepcopy(claim)
    del bad["evidence"]["sos"]               # the tree alone must carry the proof
    tamper(bad)
    ok, msg = check(bad, design)
    assert not ok
    assert re.search(match, msg), msg


def _move_point(c):
    c["evidence"]["witness"]["z"] = ["0", "0"]          # h_e = 1, psi = 1: u = 0 works


def _move_segment(c):
    w = c["evidence"]["witness"]
    w["z0"], w["z1"] = ["0", "1/10"], ["0", "-1/10"]    # near e = 0, psi > 0


def _point_out_of_domain(c):
    c["evidence"]["witness"]["z"] = ["5", "5"]


WITNESS_TAMPERS = [
    ("di-negative-bounded", _move_point, "not proved infeasible"),
    ("di-negative-bounded", _point_out_of_domain, "h_e >= 0"),
    ("di-negative", _move_segment, "psi < 0 is not proved"),
]


@pytest.mark.parametrize(("name", "tamper", "match"), WITNESS_TAMPERS,
                         ids=[t.__name__ for _, t, _ in WITNESS_TAMPERS])
def test_moved_witness_is_rejected(di, name, tamper, match):
    design, claim = di(name)
    bad = copy.deepcopy(claim)
    tamper(bad)
    ok, msg = check(bad, design)
    assert not ok and match in msg, msg


def test_status_must_match_the_evidence(di):
    design, claim = di("di-zero")
    bad = dict(claim, evidence={k: v for k, v in claim["evidence"].items() if k != "sos"})
    assert check(bad, design) == (False, "proved needs a complete tree with no open leaf or an SOS "
                                  "certificate, and no witness")
    root = claim["evidence"]["condition"]["box"]
    bad["evidence"] = dict(bad["evidence"], tree=[{"leaf": "open", "box": root}])
    assert check(bad, design) == (False, "proved needs a complete tree with no open leaf or an SOS "
                                  "certificate, and no witness")
    design, claim = di("di-negative")
    bad = copy.deepcopy(claim)
    bad["evidence"]["witness"] = None
    assert check(bad, design) == (False, "failed needs a witness")
    bad = dict(copy.deepcopy(claim), status="inconclusive", remaining="x")
    assert check(bad, design) == (False, "an inconclusive claim carries a witness or an SOS proof")


class _Ctx:
    def __init__(self, design):
        self.design = design


def test_verify_never_raises(di):
    design, claim = di("di-positive")
    v = verify(claim, _Ctx(design))
    assert v.ok and v.status == "proved" and v.message.startswith("20 leaves verified")
    bad = copy.deepcopy(claim)
    bad["evidence"]["tree"][0] = {"split": 0, "at": "not a number"}
    v = verify(bad, _Ctx(design))
    assert not v.ok and v.message.startswith("malformed evidence")


def test_evidence_matches_the_schema(di):
    """Every claim the generator writes validates against the certificate's claim schema."""
    import jsonschema
    from referencing import Registry, Resource

    from mrverify.format import schema_files

    docs = {name: json.loads(text) for name, text in schema_files().items()}
    registry = Registry().with_resources((d["$id"], Resource.from_contents(d)) for d in docs.values())
    main = docs["mrverify-certificate-1.json"]
    validator = jsonschema.Draft202012Validator({"$ref": main["$id"] + "#/$defs/claim"}, registry=registry)
    for name in ("di-positive", "di-negative", "di-negative-bounded", "di-zero"):
        validator.validate(json.loads(json.dumps(di(name)[1])))
    bad = copy.deepcopy(di("di-positive")[1])
    bad["evidence"]["tree"][0]["at"] = 0.5                       # a float where a rational must be
    with pytest.raises(jsonschema.ValidationError):
        validator.validate(bad)


def _indefinite_gram(c):
    g = c["evidence"]["sos"]["rows"][0]["sigma0"]["gram"]
    g[0][0] = "-1/1000"


def _asymmetric_gram(c):
    g = c["evidence"]["sos"]["rows"][0]["sigma0"]["gram"]
    g[0][1] = "1/7"


def _coefficient_changed(c):
    u = c["evidence"]["sos"]["u"]
    u[0][1] = u[0][1] + "1"


def _multiplier_renamed(c):
    c["evidence"]["sos"]["rows"][0]["multipliers"][0]["g"] = "box:x_p"


def _multiplier_indefinite(c):
    c["evidence"]["sos"]["rows"][0]["multipliers"][0]["gram"][0][0] = "-1"


SOS_TAMPERS = [
    (_indefinite_gram, "sigma0 is not positive semidefinite|identity fails"),
    (_asymmetric_gram, "sigma0 is not positive semidefinite"),
    (_coefficient_changed, "the identity fails at monomial"),
    (_multiplier_renamed, "unknown constraint"),
    (_multiplier_indefinite, "multiplier 0 \\(h_e\\) is not positive semidefinite"),
]


@pytest.mark.parametrize(("tamper", "match"), SOS_TAMPERS, ids=[t.__name__ for t, _ in SOS_TAMPERS])
def test_tampered_sos_is_rejected(di, tamper, match):
    design, claim = di("di-zero")
    bad = copy.deepcopy(claim)
    tamper(bad)
    ok, msg = check(bad, design)
    assert not ok and msg.startswith("sos: ") and re.search(match, msg), msg


def test_tampered_gain_and_mu_are_rejected(di):
    design, claim = di("pendulum")
    bad = copy.deepcopy(claim)
    del bad["evidence"]["sos"]
    tree = bad["evidence"]["tree"]
    leaf = tree[_first(tree, lambda n: n.get("leaf") == "gain")]
    leaf["gain"] = "0"
    ok, msg = check(bad, design)
    assert not ok and "is not proved on the box for k = 0" in msg, msg
    bad = copy.deepcopy(claim)
    del bad["evidence"]["sos"]
    tree = bad["evidence"]["tree"]
    leaf = tree[_first(tree, lambda n: n.get("leaf") == "u")]
    leaf["mu"] = "1000"
    ok, msg = check(bad, design)
    assert not ok and "psi + a u - mu h_e >= 0 is not proved" in msg, msg
