"""The certified operating envelope (issue 10 item 5 (ii)): the claim, its numbers, its checker."""

from __future__ import annotations

import copy
from fractions import Fraction

import pytest

from mrverify.certify.assumption2.bnb import Budget
from mrverify.certify.assumption2.condition import derive_condition
from mrverify.certify.assumption2.envelope import centre, scaled, scaled_box
from mrverify.certify.assumption2.envelope_claim import envelope_claim, resolve_scaled
from mrverify.check.assumption2.derive import derive
from mrverify.check.claims.assumption_2_envelope import check as _check
from mrverify.check.claims.assumption_2_envelope import scale
from mrverify.design import load_design
from mrverify.errors import UsageError

from .conftest import DESIGNS
from .outcome import outcome

check = outcome(_check)

#: A box budget that binds before the time budget: the bisection is the same on a loaded machine.
_BUDGET = {"budget": Budget(boxes=20_000, seconds=600), "seconds": 3600.0}


@pytest.fixture(scope="module")
def pendulum():
    design = load_design(DESIGNS / "pendulum-envelope.toml")
    return design, envelope_claim(design, **_BUDGET)


@pytest.fixture(scope="module")
def segway():
    design = load_design(DESIGNS.parent / "segway" / "example1.toml")
    return design, envelope_claim(design, **_BUDGET)


def test_pendulum_envelope_is_proved_for_theta_up_to_105_64_and_refuted_at_27_16(pendulum):
    design, claim = pendulum
    ev = claim["evidence"]
    assert claim["status"] == "proved" and claim["remaining"] is None
    assert ev["scaled"] == ["x_theta"] and ev["centre"] == ["0"]
    assert (Fraction(ev["s_proved"]), Fraction(ev["s_failed"])) == (Fraction(35, 64), Fraction(9, 16))
    assert ev["ranges"] == {"x_theta": ["-105/64", "105/64"]}          # 3 * 35/64
    assert ev["witness"]["kind"] == "point" and "refuted" not in ev        # the least refuted is s_failed
    assert abs(Fraction(ev["witness"]["z"][0])) <= Fraction(27, 16)     # inside D at s_failed
    assert [(st["s"], st["status"]) for st in ev["steps"]] == [
        ("0", "proved"), ("1", "failed"), ("1/2", "proved"), ("3/4", "failed"), ("5/8", "failed"),
        ("9/16", "failed"), ("17/32", "proved"), ("35/64", "proved")]
    assert "tree" in ev["proof"] and ev["proof"]["counts"]["open"] == 0
    assert ev["proof"]["box"][0] == ["-105/64", "105/64"]
    assert "x_theta in [-105/64, 105/64] (about [-1.641, 1.641]) (s = 35/64" in claim["statement"]["words"]
    ok, msg = check(claim, design)
    assert ok, msg
    assert msg.startswith(f"at s = 35/64: {sum(1 for n in ev['proof']['tree'] if 'leaf' in n)} leaves verified")
    assert msg.endswith("at s = 9/16: point witness verified (the QP is infeasible there)")


def test_segway_example1_has_no_envelope_the_at_rest_witness_is_verified(segway):
    design, claim = segway
    ev = claim["evidence"]
    assert claim["status"] == "failed"
    assert ev["scaled"] == ["x_v_x", "x_theta", "x_omega", "v_w"] and ev["s_proved"] is None
    assert ev["s_failed"] == "0" and ev["witness"]["kind"] == "segment" and "proof" not in ev
    names = ev["condition"]["variables"]
    for z in (ev["witness"]["z0"], ev["witness"]["z1"]):
        assert all(q == "0" for n, q in zip(names, z, strict=True) if n[0] in "xv")
        assert any(q != "0" for n, q in zip(names, z, strict=True) if n[0] == "e")
    assert [(st["s"], st["status"]) for st in ev["steps"]] == [("0", "failed")]
    assert check(claim, design) == (True, "at s = 0: segment witness verified (the QP is infeasible there)")


def test_a_design_proved_outright_has_the_envelope_s_1():
    design = load_design(DESIGNS / "pendulum.toml")          # U = R: proved on |theta| <= 3
    claim = envelope_claim(design, **_BUDGET)
    ev = claim["evidence"]
    assert claim["status"] == "proved"
    assert (ev["s_proved"], ev["s_failed"], ev["witness"]) == ("1", None, None)
    assert ev["scaled"] == ["x_theta"] and ev["ranges"] == {"x_theta": ["-3", "3"]}
    assert [(st["s"], st["status"]) for st in ev["steps"]] == [("0", "proved"), ("1", "proved")]
    ok, msg = check(claim, design)
    assert ok, msg
    bad = copy.deepcopy(claim)
    bad["evidence"]["s_failed"] = "1"
    assert check(bad, design) == (False, "s_proved = 1 leaves no s_failed and no witness")


def _raise_s_and_ranges(ev):
    ev["s_proved"] = "9/16"
    ev["s_failed"] = "5/8"
    ev["ranges"] = {"x_theta": ["-27/16", "27/16"]}


def _raise_s_only(ev):
    ev["s_proved"] = "9/16"
    ev["s_failed"] = "5/8"


def _drop_leaf(ev):
    tree = ev["proof"]["tree"]
    del tree[next(i for i, n in enumerate(tree) if "leaf" in n)]


def _open_leaf(ev):
    leaf = next(n for n in ev["proof"]["tree"] if n.get("leaf") == "u")
    box = leaf["box"]
    leaf.clear()
    leaf.update({"leaf": "open", "box": box})


def _wrong_u(ev):
    next(n for n in ev["proof"]["tree"] if n.get("leaf") == "u")["u"] = ["-10"]


def _u_outside_U(ev):
    next(n for n in ev["proof"]["tree"] if n.get("leaf") == "u")["u"] = ["11"]


def _move_witness(ev):
    ev["witness"]["z"] = ["0", "0", "0"]               # e = 0: h_e = 1, u = 0 works


def _witness_out_of_scaled_domain(ev):
    ev["witness"]["z"][0] = "-3"                       # in D, not in D at s = 9/16


def _lower_s_failed(ev):
    ev["s_failed"] = "1/2"


def _move_centre(ev):
    ev["centre"] = ["1"]


def _scale_a_dropped_variable(ev):
    ev["scaled"] = ["x_omega"]


def _scale_an_error(ev):
    ev["scaled"] = ["e_theta"]


def _drop_proof(ev):
    del ev["proof"]


def _shrink_root(ev):
    ev["proof"]["box"][1] = ["-1/2", "1/2"]            # e_theta's side no longer holds S_e


def _change_row(ev):
    ev["condition"]["rows"][0]["psi"] += " + 1"


TAMPERS = [
    (_raise_s_and_ranges, "proof.box: the root box side of x_theta does not contain [-27/16, 27/16]"),
    (_raise_s_only, "ranges {'x_theta': ['-105/64', '105/64']} are not the ranges at s_proved = 9/16"),
    (_drop_leaf, "the leaf's box is not the box its place in the tree implies (the leaves do not cover"),
    (_open_leaf, "proof.tree: 1 leaves are open"),
    (_wrong_u, "psi + a u - mu h_e >= 0 is not proved on the box for u = -10"),
    (_u_outside_U, "(u): u is not in U"),
    (_move_witness, "witness (point) at s_failed = 9/16: the rows are not proved infeasible"),
    (_witness_out_of_scaled_domain, "witness (point) at s_failed = 9/16: the witness point is outside"),
    (_lower_s_failed, "s_failed must lie in (s_proved, 1]"),
    (_move_centre, "centre ['1'] is not the points nearest 0 of the ranges (['0'])"),
    (_scale_a_dropped_variable, "scaled: 'x_omega' is not an x or v variable of the condition"),
    (_scale_an_error, "scaled: 'e_theta' is not an x or v variable of the condition"),
    (_drop_proof, "proved needs 0 < s_proved <= 1 and its proof"),
    (_shrink_root, "proof.box: the root box side of e_theta does not contain S_e's range"),
    (_change_row, "condition.rows[h_e] is not the row the design gives"),
]


@pytest.mark.parametrize(("tamper", "match"), TAMPERS, ids=[t.__name__ for t, _ in TAMPERS])
def test_tampered_envelope_is_rejected(pendulum, tamper, match):
    design, claim = pendulum
    bad = copy.deepcopy(claim)
    tamper(bad["evidence"])
    ok, msg = check(bad, design)
    assert not ok
    assert match in msg, msg


def test_a_proved_envelope_must_take_staying_in_d_s_on_trust(pendulum):
    design, claim = pendulum
    bad = copy.deepcopy(claim)
    bad["trusted"] = [t for t in bad["trusted"] if "D_s" not in t]
    assert check(bad, design) == (False, "a proved envelope must list under trusted that the loop stays in "
                                  "D_s and V_s")


STATUS_TAMPERS = [
    ("proved", "failed", "a failed claim carries no s_proved, ranges or proof"),
    ("proved", "inconclusive", "a inconclusive claim carries no s_proved, ranges or proof"),
    ("segway", "proved", "proved needs 0 < s_proved <= 1 and its proof"),
    ("segway", "inconclusive", "a witness of an inconclusive claim must be at 0 < s_failed <= 1"),
]


@pytest.mark.parametrize(("which", "status", "match"), STATUS_TAMPERS)
def test_the_status_must_match_the_evidence(pendulum, segway, which, status, match):
    design, claim = pendulum if which == "proved" else segway
    bad = copy.deepcopy(claim)
    bad["status"] = status
    bad["remaining"] = "something" if status == "inconclusive" else None
    assert check(bad, design) == (False, match)


def test_segway_witness_moved_off_rest_is_rejected(segway):
    design, claim = segway
    bad = copy.deepcopy(claim)
    names = bad["evidence"]["condition"]["variables"]
    bad["evidence"]["witness"]["z0"][names.index("v_w")] = "1/10"
    ok, msg = check(bad, design)
    assert not ok and msg == "witness (segment) at s_failed = 0: a segment end is outside the domain and V", msg


def test_an_inconclusive_envelope_without_evidence_needs_its_remaining_text():
    design = load_design(DESIGNS / "pendulum-envelope.toml")
    claim = {"status": "inconclusive", "evidence": {}, "remaining": "not computed"}
    assert check(claim, design)[0]
    assert not check({**claim, "remaining": None}, design)[0]


RESOLVE = [
    ("pendulum-envelope", "all", ("x_theta",)),
    ("pendulum-envelope", "D", ("x_theta",)),
    ("pendulum-envelope", "x_theta", ("x_theta",)),
    ("segway", "all", ("x_v_x", "x_theta", "x_omega", "v_w")),
    ("segway", "V", ("v_w",)),
    ("segway", "D", ("x_v_x", "x_theta", "x_omega")),
    ("segway", "x_theta, v_w", ("x_theta", "v_w")),
]


def _cond(name):
    path = DESIGNS.parent / "segway" / "example1.toml" if name == "segway" else DESIGNS / f"{name}.toml"
    return derive_condition(load_design(path))


@pytest.mark.parametrize(("name", "what", "names"), RESOLVE)
def test_resolve_scaled(name, what, names):
    assert resolve_scaled(_cond(name), what) == names


def test_nothing_to_scale_when_the_condition_keeps_no_x_or_v():
    with pytest.raises(UsageError, match="kept: none"):           # the double integrator keeps e only
        resolve_scaled(_cond("di-positive"), "all")


BAD_RESOLVE = [
    ("V", "the condition depends on none of these variables"),        # v cancels (g = B)
    ("x_omega", "x_omega"),                                           # dropped
    ("e_theta", "e_theta"),                                           # an error is not scaled
    ("x_theta,x_theta", "a name repeats"),
    ("", "the condition depends on none of these variables"),
]


@pytest.mark.parametrize(("what", "match"), BAD_RESOLVE)
def test_resolve_scaled_rejects(what, match):
    with pytest.raises(UsageError, match="--envelope-scale") as info:
        resolve_scaled(_cond("pendulum-envelope"), what)
    assert match in str(info.value)


SCALINGS = [
    ((-3, 3, Fraction(1, 2)), (Fraction(-3, 2), Fraction(3, 2))),
    ((1, 3, Fraction(1, 2)), (Fraction(1), Fraction(2))),           # 0 outside: shrinks towards 1
    ((-3, -1, Fraction(1, 4)), (Fraction(-3, 2), Fraction(-1))),
    ((-2, 6, Fraction(0)), (Fraction(0), Fraction(0))),
]


@pytest.mark.parametrize(("args", "box"), SCALINGS)
def test_scaled_box_shrinks_towards_the_point_nearest_0(args, box):
    lo, hi, s = (Fraction(a) for a in args)
    assert scaled_box(lo, hi, s) == box
    assert centre(lo, hi) == box[0] == box[1] or s > 0


def test_generator_and_checker_scale_alike():
    design = load_design(DESIGNS.parent / "segway" / "example1.toml")
    cond, der = derive_condition(design), derive(design)
    names = ["x_theta", "v_w"]
    for s in (Fraction(1, 3), Fraction(35, 64), Fraction(1)):
        a, b = scaled(cond, s, names=names), scale(der, names, s)
        for n in cond.names:
            if n[0] in "xv":
                i, j = cond.names.index(n), der.names.index(n)
                assert (a.lower[i], a.upper[i]) == (b.lower[j], b.upper[j])
    at_rest = scaled(cond, Fraction(0), names=names)
    assert "x_theta" not in at_rest.names and "x_theta=0" in at_rest.dropped


def test_workers_and_dask_reach_branch_and_bound(monkeypatch):
    import mrverify.certify.assumption2.envelope as env

    seen = []
    real = env.branch_and_bound

    def spy(cond, budget, *, workers=1, dask=None):
        seen.append((workers, dask))
        return real(cond, budget)

    monkeypatch.setattr(env, "branch_and_bound", spy)
    design = load_design(DESIGNS / "pendulum-envelope.toml")
    claim = envelope_claim(design, steps=1, workers=3, dask=None, **_BUDGET)
    assert claim["evidence"]["s_proved"] == "1/2"
    assert seen and all(w == (3, None) for w in seen)


@pytest.fixture(scope="module")
def repaired():
    """Segway Example 1 with the repaired S_e (Finsler LMI): proved at rest, refuted beyond."""
    from mrverify.certify.assumption2.repair import repair_error_set, repaired_toml
    from mrverify.design import load_design_bytes

    path = DESIGNS.parent / "segway" / "example1.toml"
    text = repaired_toml(path.read_text(), repair_error_set(load_design(path)), name="segway-example1-repaired")
    design = load_design_bytes(text.encode(), "segway-example1-repaired.toml")
    return design, envelope_claim(design, steps=4, budget=Budget(boxes=2_000, seconds=600), seconds=3600.0)


def test_repaired_segway_envelope_is_inconclusive_refuted_at_one_eighth(repaired):
    design, claim = repaired
    ev = claim["evidence"]
    assert claim["status"] == "inconclusive"
    assert [(st["s"], st["status"]) for st in ev["steps"]] == [
        ("0", "proved"), ("1", "failed"), ("1/2", "failed"), ("1/4", "failed"), ("1/8", "failed"),
        ("1/16", "inconclusive")]
    assert (ev["s_proved"], ev["s_failed"], ev["witness"]) == (None, "1/16", None)
    assert ev["refuted"]["s"] == "1/8" and ev["refuted"]["witness"]["kind"] == "segment"
    assert claim["remaining"].startswith("Assumption 2 is proved at s = 0 only; at s = 1/16")
    assert claim["remaining"].endswith("it is refuted at s = 1/8 (segment witness)")
    ok, msg = check(claim, design)
    assert ok and msg.startswith("at s = 1/8: segment witness verified; not proved: "), msg


REFUTED_TAMPERS = [
    (lambda r: r.update(s="1/32"), "refuted.s must lie above s_proved and s_failed, at most 1"),
    (lambda r: r.update(s="2"), "refuted.s must lie above s_proved and s_failed, at most 1"),
    (lambda r: r["witness"].update(z1=r["witness"]["z0"]), "L_g h does not change sign"),
    (lambda r: r["witness"]["z0"].__setitem__(0, "5"), "a segment end is outside the domain and V"),
]


@pytest.mark.parametrize(("tamper", "match"), REFUTED_TAMPERS)
def test_tampered_refutation_is_rejected(repaired, tamper, match):
    design, claim = repaired
    bad = copy.deepcopy(claim)
    tamper(bad["evidence"]["refuted"])
    ok, msg = check(bad, design)
    assert not ok and match in msg, msg


def test_segway_scaling_v_alone_is_refuted_at_v_0_with_d_full():
    design = load_design(DESIGNS.parent / "segway" / "example1.toml")
    claim = envelope_claim(design, scale="V", **_BUDGET)
    ev = claim["evidence"]
    assert claim["status"] == "failed" and ev["scaled"] == ["v_w"] and ev["s_failed"] == "0"
    names = ev["condition"]["variables"]
    w = ev["witness"]
    zs = [w["z"]] if w["kind"] == "point" else [w["z0"], w["z1"]]
    assert all(z[names.index("v_w")] == "0" for z in zs)
    assert check(claim, design) == (True, f"at s = 0: {w['kind']} witness verified (the QP is infeasible there)")
    bad = copy.deepcopy(claim)
    key = "z" if w["kind"] == "point" else "z0"
    bad["evidence"]["witness"][key][names.index("v_w")] = "1"  # v = 1 is in V, not in V scaled at 0
    ok, msg = check(bad, design)
    assert not ok and "outside the domain and V" in msg, msg


def test_checker_leaves_on_two_workers_give_the_same_verdicts(pendulum):
    design, claim = pendulum
    assert check(claim, design, workers=2) == check(claim, design)
    bad = copy.deepcopy(claim)
    _wrong_u(bad["evidence"])
    assert check(bad, design, workers=2) == check(bad, design)
    assert not check(bad, design, workers=2)[0]


def test_a_proved_assumption_2_is_the_envelope_s_1_without_bisecting(di):
    design, a2 = di("pendulum")
    assert a2["status"] == "proved"
    claim = envelope_claim(design, assumption_2=a2, **_BUDGET)
    ev = claim["evidence"]
    assert claim["status"] == "proved" and (ev["s_proved"], ev["s_failed"]) == ("1", None)
    assert ev["steps"] == [{"s": "1", "status": "proved", "method": "the assumption_2 claim's sum of squares",
                            "seconds": 0.0}]
    assert ev["proof"]["sos"] == a2["evidence"]["sos"] and ev["condition"] == a2["evidence"]["condition"]
    ok, msg = check(claim, design)
    assert ok and msg == "at s = 1: the SOS identity and Gram matrices verified exactly", msg
    tree_only = copy.deepcopy(a2)
    del tree_only["evidence"]["sos"]
    claim = envelope_claim(design, assumption_2=tree_only, **_BUDGET)
    assert claim["evidence"]["proof"]["tree"] == a2["evidence"]["tree"]
    assert check(claim, design)[0]
    not_proved = {**a2, "status": "inconclusive"}
    steps = envelope_claim(design, assumption_2=not_proved, **_BUDGET)["evidence"]["steps"]
    assert [st["s"] for st in steps] == ["0", "1"]                 # bisected (proved at 1 by its own SOS)
