"""Assumption 2 on the paper's Segway designs: refuted, with witnesses the checker proves."""

from __future__ import annotations

from fractions import Fraction

import pytest

from mrverify.certify.assumption2.claims import assumption_2_claim
from mrverify.certify.assumption2.condition import derive_condition
from mrverify.certify.assumption2.envelope import equilibrium_witness, linear_margin
from mrverify.check.claims.assumption_2 import check as _check
from mrverify.design import load_design

from .conftest import DESIGNS
from .outcome import outcome

check = outcome(_check)

SEGWAY = DESIGNS.parent / "segway"
PATHS = ["example1.toml", "example2.toml", "published-code/example1.toml", "published-code/example2.toml"]


@pytest.fixture(scope="module", params=PATHS)
def segway(request):
    design = load_design(SEGWAY / request.param)
    return request.param, design, assumption_2_claim(design)


def test_segway_assumption_2_is_refuted_and_the_checker_agrees(segway):
    _, design, claim = segway
    assert claim["status"] == "failed"
    w = claim["evidence"]["witness"]
    assert w["kind"] == "segment" and w["row"] == "h_e"
    assert check(claim, design) == (True, "segment witness verified: the QP is infeasible there"
                                     "; also at rest (x = 0, v = 0), so no scaled envelope of D and V exists")
    # the witness lies in the verification domain and V (|theta| <= 0.78, |v| <= v_max)
    names = claim["evidence"]["condition"]["variables"]
    z = dict(zip(names, (Fraction(q) for q in w["z0"]), strict=True))
    assert abs(z["x_theta"]) <= Fraction(39, 50) and abs(z["v_w"]) <= 25


@pytest.mark.parametrize(("path", "margin"), [("example1.toml", 0.99898), ("published-code/example1.toml", 2.75107)])
def test_segway_fails_even_at_rest(path, margin):
    """At x = 0, v = 0 the linear error dynamics leave S_e where L_g h_e = 0: no envelope exists."""
    design = load_design(SEGWAY / path)
    assert linear_margin(design) == pytest.approx(margin, rel=1e-4)
    cond = derive_condition(design)
    w = equilibrium_witness(cond)
    assert w is not None and w.kind == "segment"
    assert len(w.z) == 4            # x = 0 and v = 0 substituted: the witness is an error on S_e


def test_at_rest_witness_is_in_the_certificate_and_checked(segway):
    import copy

    _, design, claim = segway
    rest = claim["evidence"]["at_rest_witness"]
    names = claim["evidence"]["condition"]["variables"]
    assert all(q == "0" for n, q in zip(names, rest["z0"], strict=True) if n[0] in "xv")
    bad = copy.deepcopy(claim)
    bad["evidence"]["at_rest_witness"]["z0"][0] = "1/1000"       # x_v_x moved off rest
    bad["evidence"]["at_rest_witness"]["z1"][0] = "1/1000"
    ok, msg = check(bad, design)
    assert not ok and msg.startswith("at_rest_witness (segment): "), msg
