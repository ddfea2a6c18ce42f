"""Every claim kind proved where it holds and failed (or inconclusive, with the reason) where it
does not, on small designs with answers known by hand; the independent checker agrees."""

from __future__ import annotations

import json
import math
from fractions import Fraction
from pathlib import Path

import pytest

from mrverify.certify import certify
from mrverify.cli import main
from mrverify.design import load_design
from mrverify.exact import parse_q
from mrverify.format import write_certificate

ROOT = Path(__file__).resolve().parents[2]

P, F, INC = "proved", "failed", "inconclusive"
# claim -> expected status, per design. A bounded X_c without h_x refutes S_x ⊆ X_c
# (constraint_sets), so such a design's theorem_1 is failed at that hypothesis.
EXPECTED = {
    "scalar/scalar.toml": dict(S_e_outer=P, tube=P, terminal_set_rpi=P, assumption_1=P,
                               assumption_3=P, mpc_initial_feasibility=P, property_3=P,
                               property_4=P, constraint_sets=F, theorem_1=F),
    "scalar/scalar-floor.toml": dict(constraint_sets=P, S_e_outer=P, tube=P, terminal_set_rpi=P,
                                     assumption_1=P, assumption_2=P, assumption_3=P,
                                     mpc_initial_feasibility=P, property_3=P, property_4=P,
                                     theorem_1=P),
    "scalar/scalar-unstable.toml": dict(S_e_outer=P, tube=P, terminal_set_rpi=F, assumption_3=F,
                                        mpc_initial_feasibility=INC, property_3=F, theorem_1=F),
    "scalar/scalar-infeasible-start.toml": dict(terminal_set_rpi=P, mpc_initial_feasibility=F,
                                                property_3=F, theorem_1=F),
    "scalar/scalar-expression-error-set.toml": dict(S_e_outer=INC, tube=P, property_3=INC,
                                                    constraint_sets=F, theorem_1=F, property_4=P),
    "scalar/scalar-singular-dynamics.toml": dict(assumption_1=INC, property_4=INC, tube=P,
                                                 terminal_set_rpi=P, constraint_sets=F,
                                                 theorem_1=F),
    "double-integrator/double-integrator.toml": dict(S_e_outer=P, tube=P, terminal_set_rpi=P,
                                                     assumption_1=P, assumption_3=P,
                                                     mpc_initial_feasibility=P, property_3=P,
                                                     property_4=P, constraint_sets=F,
                                                     theorem_1=F),
    "double-integrator/double-integrator-no-position-feedback.toml": dict(terminal_set_rpi=F,
                                                                 assumption_3=F, theorem_1=F),
    "double-integrator/double-integrator-outside-start.toml": dict(mpc_initial_feasibility=F,
                                                                   theorem_1=F),
}


@pytest.fixture(scope="module")
def certs() -> dict:
    return {rel: certify(load_design(ROOT / "examples" / rel)) for rel in EXPECTED}


def _status(cert: dict) -> dict:
    return {c["id"]: c["status"] for c in cert["claims"]}


@pytest.mark.parametrize("rel", sorted(EXPECTED))
def test_claim_statuses(certs, rel):
    got = _status(certs[rel])
    for cid, want in EXPECTED[rel].items():
        assert got[cid] == want, (rel, cid, got[cid])
    for c in certs[rel]["claims"]:
        assert (c["remaining"] is None) == (c["status"] != "inconclusive"), c["id"]


def test_scalar_proves_theorem_1(certs):
    got = _status(certs["scalar/scalar-floor.toml"])
    assert got["assumption_2"] == P and got["constraint_sets"] == P and got["theorem_1"] == P
    refuted = _status(certs["scalar/scalar.toml"])      # the same system without h_x
    assert refuted["assumption_2"] == P and refuted["constraint_sets"] == F
    assert refuted["theorem_1"] == F


@pytest.mark.parametrize("rel", sorted(EXPECTED))
def test_checker_agrees(certs, rel, tmp_path):
    cert = certs[rel]
    out = tmp_path / "c.json"
    write_certificate(out, cert)
    want = 0 if _status(cert)["theorem_1"] == P else 1
    assert main(["-q", "check", str(out), "--design", str(ROOT / "examples" / rel)]) == want


def test_scalar_tube_supports_known_by_hand(certs):
    """h(E_k, ±1) = (1/10)(1 - a^k)/(1 - a), a = A_K: the stated supports bound it tightly."""
    cert = certs["scalar/scalar.toml"]
    tube = next(c for c in cert["claims"] if c["id"] == "tube")
    a = math.exp(-0.5) - (1 - math.exp(-0.5)) / 10
    for d in tube["evidence"]["directions"]:
        if d["source"]["set"] != "X":
            continue
        for k, s in enumerate(d["support"]):
            true = 0.1 * (1 - a**k) / (1 - a)
            assert float(parse_q(s)) >= true - 1e-15
            assert float(parse_q(s)) - true < 1e-9


def test_scalar_enclosure_contains_the_true_A_K(certs):
    data = certs["scalar/scalar.toml"]["data"]
    c = parse_q(data["A_K"]["center"][0][0])
    r = parse_q(data["A_K"]["radius"][0][0])
    e = Fraction("0.606530659712633423603799534991")      # e^{-1/2} to 30 digits
    true = e - (1 - e) / 10
    assert c - r <= true <= c + r
    assert 0 < r < Fraction(1, 10**15)


def test_double_integrator_model_is_exact(certs):
    """A nilpotent: e^{AT} = I + A T exactly; the data are the design's rationals."""
    data = certs["double-integrator/double-integrator.toml"]["data"]
    assert data["A"] == [["0", "1"], ["0", "0"]] and data["period"] == "1/2"
    assert data["K"] == [["-1", "-3/2"]]
    centre = [[parse_q(v) for v in row] for row in data["A_K"]["center"]]
    want = [[Fraction(7, 8), Fraction(5, 16)], [Fraction(-1, 2), Fraction(1, 4)]]
    rad = [[parse_q(v) for v in row] for row in data["A_K"]["radius"]]
    for i in range(2):
        for j in range(2):
            assert abs(centre[i][j] - want[i][j]) <= rad[i][j] < Fraction(1, 10**15)


def test_width_refutation_needs_enough_steps(certs):
    """No position feedback: about 24 steps of E_k are wider than C along l = (1, 39/4)."""
    rpi = next(c for c in certs["double-integrator/double-integrator-no-position-feedback.toml"]["claims"]
               if c["id"] == "terminal_set_rpi")
    ref = rpi["evidence"]["refutation"]
    assert ref["kind"] == "width"
    assert 15 <= ref["k"] <= 40 and len(ref["e_plus"]) == ref["k"]


def test_infeasible_start_names_the_row(certs):
    c = next(c for c in certs["scalar/scalar-infeasible-start.toml"]["claims"]
             if c["id"] == "mpc_initial_feasibility")
    assert c["evidence"]["refutation"] == {"kind": "initial_state",
                                          "violates": {"set": "X", "row": 0}}


def test_same_certificate_for_any_worker_count():
    design = load_design(ROOT / "examples" / "scalar" / "scalar.toml")

    def strip(cert):
        cert = json.loads(json.dumps(cert))
        cert.pop("created")
        for c in cert["claims"]:
            c.pop("seconds")
        return cert

    assert strip(certify(design, workers=1)) == strip(certify(design, workers=2))


DI = (ROOT / "examples" / "double-integrator" / "double-integrator.toml").read_text()
VARIANTS = {   # features of the design format the certificate must carry exactly
    "lqr-gain": DI.replace('gain = [[-1.0, -1.5]]\nconvention = "plus"',
                           'lqr = { Q = [1.0, 1.0], R = [1.0] }'),
    "affine-reset": DI.replace("[sets]", "[reset]\nT = [[0.9, 0.0], [0.0, 0.9]]\n"
                                         "p = [0.01, 0.0]\n\n[sets]"),
    "affine-h_x": DI.replace("V = { lower", 'h_x = "4 - p - v"\nV = { lower'),
    "ellipsoid-Q": DI.replace("ellipsoid = { semi_axes = [0.05, 0.1] }",
                              "ellipsoid = { Q = [[400.0, 10.0], [10.0, 100.0]] }"),
    "minus-gain": DI.replace('gain = [[-1.0, -1.5]]\nconvention = "plus"',
                             'gain = [[1.0, 1.5]]\nconvention = "minus"'),
}


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_design_features_proved_and_checked(name, tmp_path):
    design_file = tmp_path / f"{name}.toml"
    design_file.write_text(VARIANTS[name])
    cert = certify(load_design(design_file), assumption2=False)
    got = _status(cert)
    for cid in ("S_e_outer", "tube", "terminal_set_rpi", "assumption_1", "assumption_3",
                "mpc_initial_feasibility", "property_3", "property_4"):
        assert got[cid] == P, (name, cid, got[cid])
    # the double integrator's X_c is bounded: S_x (all of R^2, or a half-space) is not inside it
    assert got["assumption_2"] == INC and got["constraint_sets"] == F and got["theorem_1"] == F
    out = tmp_path / "c.json"
    write_certificate(out, cert)
    assert main(["-q", "check", str(out), "--design", str(design_file)]) == 1


def test_nonlinear_h_x_is_inconclusive_not_an_error(tmp_path):
    """The tube floor refuses a non-affine S_x; the certificate says so instead of failing."""
    design_file = tmp_path / "hx.toml"
    design_file.write_text(DI.replace("V = { lower", 'h_x = "16 - p**2 - v**2"\nV = { lower'))
    cert = certify(load_design(design_file), assumption2=False)
    got = _status(cert)
    assert got["S_e_outer"] == P and got["assumption_1"] == P
    for cid in ("tube", "terminal_set_rpi", "assumption_3", "mpc_initial_feasibility"):
        assert got[cid] == INC, cid
    # S_x = {p^2 + v^2 <= 16} reaches v = 4, outside X_c's |v| <= 3: the hypothesis is refuted
    assert got["constraint_sets"] == F and got["theorem_1"] == F
    out = tmp_path / "c.json"
    write_certificate(out, cert)
    assert main(["-q", "check", str(out), "--design", str(design_file)]) == 1


def test_mode_refutation_when_the_width_needs_too_many_steps(tmp_path):
    """|p| <= 5000: E_k outgrows C only after ~5000 steps; the eigenvalue-1 argument is used."""
    text = (ROOT / "examples" / "double-integrator"
            / "double-integrator-no-position-feedback.toml").read_text()
    design_file = tmp_path / "wide.toml"
    design_file.write_text(text.replace("X_d = { lower = [-5.0, -2.0], upper = [5.0, 2.0] }",
                                        "X_d = { lower = [-5000.0, -2.0], upper = [5000.0, 2.0] }"))
    cert = certify(load_design(design_file), assumption2=False)
    rpi = next(c for c in cert["claims"] if c["id"] == "terminal_set_rpi")
    assert rpi["status"] == F and rpi["evidence"]["refutation"]["kind"] == "mode"
    assert rpi["evidence"]["refutation"]["lambda"] == "1"
    out = tmp_path / "c.json"
    write_certificate(out, cert)
    assert main(["-q", "check", str(out), "--design", str(design_file)]) == 1
