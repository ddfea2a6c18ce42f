"""The sampled-data claim: the zero-order-hold margin, proved where U is bounded, re-checked."""

from __future__ import annotations

import copy
from fractions import Fraction

import numpy as np
import pytest

from mrverify.certify.assumption2 import claims
from mrverify.check.claims.sampled_data import check as _check
from mrverify.design import load_design

from .conftest import DESIGNS
from .outcome import outcome

check = outcome(_check)


@pytest.fixture(scope="module")
def bounded():
    design = load_design(DESIGNS / "di-positive-bounded.toml")
    return design, claims(design)[1]


def test_margin_is_proved_with_bounded_u(bounded):
    design, claim = bounded
    assert claim["status"] == "proved" and claim["depends_on"] == ["assumption_2"]
    ev = claim["evidence"]
    dt = Fraction(ev["dt"])
    assert dt == Fraction(1, 1000)
    M = [Fraction(x) for x in ev["M"]]
    # |d/dt e_v| = |u| <= 5 and |d/dt e_p| = |e_v| <= 0.756 on the widened region
    assert M[1] >= 5 and M[0] >= Fraction(755929, 1000000)
    nu = Fraction(ev["nu"]["h_e"])
    L = [Fraction(x) for x in ev["L"]["h_e"]]
    assert nu >= dt * sum(li * mi for li, mi in zip(L, M, strict=True))
    assert 0 < nu < 1            # psi = 1 on L_g h_e = 0: the margin leaves room
    assert check(claim, design) == (True, f"margin verified on {ev['cells'] ** 2} cells; "
                                          f"{ev['counts']['u'] + ev['counts']['sign']} leaves verified")


@pytest.mark.parametrize(("key", "value", "match"), [
    ("nu", {"h_e": "1/1000"}, "nu\\[h_e\\] is below"),
    ("M", ["1/10", "5"], "M\\[0\\] is not proved"),
    ("dt", "1/10000", "not the design's low-level period"),
    ("u_max", "1", "u_max does not bound U"),
    ("delta", ["0", "0"], "delta of e_p is below"),
])
def test_tampered_margin_is_rejected(bounded, key, value, match):
    import re

    design, claim = bounded
    bad = copy.deepcopy(claim)
    bad["evidence"][key] = value
    ok, msg = check(bad, design)
    assert not ok and re.search(match, msg), msg


def test_unbounded_u_is_inconclusive_and_says_why():
    design = load_design(DESIGNS / "di-positive.toml")
    claim = claims(design)[1]
    assert claim["status"] == "inconclusive" and claim["evidence"] == {}
    assert "U is unbounded" in claim["remaining"]
    assert check(claim, design) == (True, "no evidence")
    assert check(dict(claim, status="proved"), design) == (False, "proved needs evidence")


def test_sampled_evidence_matches_the_schema(bounded):
    import json

    import jsonschema
    from referencing import Registry, Resource

    from mrverify.format import schema_files

    docs = {name: json.loads(text) for name, text in schema_files().items()}
    registry = Registry().with_resources((d["$id"], Resource.from_contents(d)) for d in docs.values())
    main = docs["mrverify-certificate-1.json"]
    validator = jsonschema.Draft202012Validator({"$ref": main["$id"] + "#/$defs/claim"}, registry=registry)
    validator.validate(json.loads(json.dumps(bounded[1])))
    bad = copy.deepcopy(bounded[1])
    del bad["evidence"]["M"]
    with pytest.raises(jsonschema.ValidationError):
        validator.validate(bad)


def test_pendulum_margin_is_too_conservative_and_says_so():
    design = load_design(DESIGNS / "pendulum-bounded.toml")
    a2, sd = claims(design)
    assert a2["status"] == "proved"
    nu = Fraction(sd["evidence"]["nu"]["h_e"])
    assert nu > 1                  # psi = 1 on L_g h_e = 0: no room left for the margin
    assert sd["status"] == "inconclusive" and "margin may be conservative" in sd["remaining"]
    assert check(sd, design)[0]


@pytest.mark.slow
def test_margin_against_the_closed_loop():
    """On a 5 s run the largest drop of psi + a u_k over one hold is far below nu."""
    import numpy as np
    import sympy

    from mrverify.certify.assumption2.condition import derive_condition
    from mrverify.control.registry import build_controller
    from mrverify.loop.hybrid import simulate

    design = load_design(DESIGNS / "pendulum-bounded.toml")
    planner, low, _ = build_controller(design, "proposed")
    run = simulate(design, planner, low, duration=5.0)
    cond = derive_condition(design)
    f = sympy.lambdify([cond.symbols], [cond.rows[0].psi, cond.rows[0].a[0]])
    e = run.x - run.xbar
    resets = set(run.plan_index.tolist())
    drops = []
    for k in range(len(run.t) - 1):
        if k + 1 in resets:
            continue
        (p0, a0), (p1, a1) = f([run.x[k, 0], *e[k]]), f([run.x[k + 1, 0], *e[k + 1]])
        drops.append((p0 + a0 * run.u[k, 0]) - (p1 + a1 * run.u[k, 0]))
    nu = float(Fraction(claims(design)[1]["evidence"]["nu"]["h_e"]))
    assert 0 < max(drops) < nu / 50
    assert np.min(run.h_e) > 0.9


@pytest.fixture(scope="module")
def margined():
    design = load_design(DESIGNS / "di-positive-bounded-margin.toml")
    return design, claims(design)[1]


def test_design_margin_above_nu_is_used_and_checked(margined, bounded):
    design, claim = margined
    ev = claim["evidence"]
    nu = Fraction(ev["nu"]["h_e"])
    assert ev["nu"] == bounded[1]["evidence"]["nu"]       # the same certified margin as without it
    assert Fraction(ev["low_level_margin"]) == Fraction(1, 5) == design.exact["low_level.sampled_data_margin"]
    assert nu < Fraction(1, 5) and claim["status"] == "proved"
    assert not any("low_level.sampled_data_margin" in t for t in claim["trusted"])
    assert any("low_level.sampled_data_margin" in t for t in bounded[1]["trusted"])
    assert check(claim, design)[0]


@pytest.mark.parametrize(("tamper", "match"), [
    (lambda c: c["evidence"].__setitem__("low_level_margin", "1/10"), "not the design's"),
    (lambda c: c["evidence"].__setitem__("low_level_margin", "1/4"), "not the design's"),
    (lambda c: c["evidence"]["nu"].__setitem__("h_e", "1/4"), "low_level_margin is below nu\\[h_e\\]"),
    (lambda c: c["evidence"].pop("low_level_margin"), "must be listed as trusted"),
])
def test_tampered_low_level_margin_is_rejected(margined, tamper, match):
    import re

    design, claim = margined
    bad = copy.deepcopy(claim)
    tamper(bad)
    ok, msg = check(bad, design)
    assert not ok and re.search(match, msg), msg


def test_design_margin_below_nu_keeps_the_tightening_trusted(margined):
    from mrverify.design import load_design_bytes

    text = (DESIGNS / "di-positive-bounded-margin.toml").read_text().replace("margin = 0.2", "margin = 0.1")
    design = load_design_bytes(text.encode(), "low.toml")
    claim = claims(design)[1]
    assert "low_level_margin" not in claim["evidence"]
    assert any("low_level.sampled_data_margin" in t for t in claim["trusted"])
    # the certificate of the 0.2 design does not check against the 0.1 design
    ok, msg = check(margined[1], design)
    assert not ok and "not the design's" in msg, msg


def test_auto_margin_is_the_certified_nu_rounded_up(bounded):
    from mrverify.certify.assumption2.sampled import auto_margin
    from mrverify.design import load_design_bytes
    from mrverify.studies import run_one

    nu = Fraction(bounded[1]["evidence"]["nu"]["h_e"])
    up = auto_margin(bounded[0])
    assert nu <= Fraction(up) < nu + Fraction(1, 10**12)
    text = (DESIGNS / "di-positive-bounded.toml").read_text().replace("c1 = 0.01", 'c1 = 0.01\nsampled_data_margin = "auto"')
    auto = load_design_bytes(text.encode(), "auto.toml")
    claim = claims(auto)[1]
    assert "low_level_margin" not in claim["evidence"] and check(claim, auto)[0]   # a float: still trusted
    traj, _ = run_one(auto, "proposed", duration=0.05)   # "auto" resolved by the caller
    assert len(traj.t) == 50 and float(traj.h_e.min()) > 0
    from mrverify.control.low_level.cbf_qp import CbfQp

    qp = CbfQp.from_design(auto, margin=up)
    plain = CbfQp.from_design(bounded[0])
    z = (np.array([1.0, 0.2]), np.array([0.9, 0.0]), np.array([0.5]))
    assert qp.margin == up and qp.data(*z).b_hard[0] == pytest.approx(plain.data(*z).b_hard[0] - up, abs=1e-12)
