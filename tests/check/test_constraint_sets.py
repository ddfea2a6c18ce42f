"""``constraint_sets``: X_d ⊆ X_c, S_x ⊆ X_c and x(0) ∈ S_x ∩ X_d, on both sides.

Theorem 1 concludes x(t) ∈ X_c, so a design edited to put x(0) outside X_c (or X_d outside
X_c) must not keep ``theorem_1: proved``: the checker rejects the old certificate (exit 3,
naming ``constraint_sets``) and ``certify`` of the edited design does not prove it (exit 1).
The designs: the shipped ``examples/scalar/scalar.toml`` (X_c = [-2, 2] bounded and no h_x,
so S_x = R is not inside X_c: refuted, with a point), and a copy of it with X_c = {x >= -2}
and h_x = x + 1.5 (S_x = {x >= -1.5} ⊆ X_c along its normal), whose theorem_1 is proved.
"""

from __future__ import annotations

import copy
import hashlib
import json
from pathlib import Path

import pytest

from mrverify.certify import certify
from mrverify.check import check_certificate
from mrverify.cli import main
from mrverify.design import load_design
from mrverify.format import write_certificate

ROOT = Path(__file__).resolve().parents[2]
SCALAR = ROOT / "examples" / "scalar" / "scalar.toml"
X_C = "X_c = { lower = [-2.0], upper = [2.0] }"
HALF = 'X_c = { A = [[-1.0]], b = [2.0] }\nh_x = "x + 1.5"'
X0 = "initial_state = [0.5]"


def _design(tmp: Path, name: str, *edits: tuple[str, str]) -> Path:
    text = SCALAR.read_text()
    for old, new in edits:
        assert old in text
        text = text.replace(old, new)
    path = tmp / f"{name}.toml"
    path.write_text(text)
    return path


def _certify(design: Path, out: Path) -> dict:
    cert = certify(load_design(design), design_path=str(design))
    write_certificate(out, cert)
    return cert


def _claim(cert: dict, cid: str) -> dict:
    return next(c for c in cert["claims"] if c["id"] == cid)


def _check(path: Path) -> int:
    return main(["check", str(path)])


@pytest.fixture(scope="module")
def half(tmp_path_factory):
    """(design, certificate) of the half-space variant: theorem_1 proved."""
    tmp = tmp_path_factory.mktemp("half")
    design = _design(tmp, "half", (X_C, HALF))
    cert = _certify(design, tmp / "half.json")
    return tmp, design, cert


@pytest.fixture(scope="module")
def shipped(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("shipped")
    design = _design(tmp, "scalar")
    return tmp, design, _certify(design, tmp / "scalar.json")


def test_half_space_variant_proves_theorem_1(half, capsys):
    tmp, _, cert = half
    cs = _claim(cert, "constraint_sets")
    assert cs["status"] == "proved", cs
    ev = cs["evidence"]
    assert ev["S_x_in_X_c"]["form"] == "affine"
    # the one X_c row -x <= 2 over S_x = {-x <= 3/2}: multiplier 1, value 3/2
    assert ev["S_x_in_X_c"]["bounds"] == [{"value": "3/2", "multipliers": ["1"]}]
    assert _claim(cert, "theorem_1")["status"] == "proved"
    assert "constraint_sets" in _claim(cert, "theorem_1")["depends_on"]
    assert _check(tmp / "half.json") == 0


def test_shipped_scalar_is_refuted_with_a_point_of_S_x(shipped):
    tmp, _, cert = shipped
    cs = _claim(cert, "constraint_sets")
    assert cs["status"] == "failed"
    ev = cs["evidence"]
    assert ev["X_d_in_X_c"]["status"] == "proved" and ev["initial_state"]["status"] == "proved"
    assert ev["S_x_in_X_c"] == {"form": "all", "status": "failed", "bounds": [],
                                "witness": {"point": ["3"], "row": 0}}
    assert _claim(cert, "theorem_1")["status"] == "failed"
    report = check_certificate(tmp / "scalar.json")
    assert report.exit_code == 1 and report.rejected is None


EDITS = {
    # x(0) = -3 is outside X_c (and X_d and S_x): the certificate's data.initial_state is
    # edited too, so that the data check passes and the claims decide
    "x0_outside": ((X0, "initial_state = [-3.0]"),),
    # X_c = {x >= -0.9} (half) / [-0.9, 0.9] (shipped): X_d = [-1, 1] is not inside it
    "X_d_outside": None,
}


def _edits(kind: str, variant: str) -> tuple:
    if kind == "x0_outside":
        return EDITS[kind]
    return (("b = [2.0]", "b = [0.9]"),) if variant == "half" else (
        (X_C, "X_c = { lower = [-0.9], upper = [0.9] }"),)


def _old_on_edited(tmp: Path, cert: dict, design: Path, name: str) -> Path:
    old = copy.deepcopy(cert)
    old["design"]["sha256"] = hashlib.sha256(design.read_bytes()).hexdigest()
    old["design"]["path"] = str(design)
    loaded = load_design(design)
    old["data"]["initial_state"] = [str(v) for v in loaded.exact["simulation.initial_state"]]
    path = tmp / f"{name}.old.json"
    path.write_text(json.dumps(old))
    return path


@pytest.mark.parametrize("variant", ["half", "shipped"])
@pytest.mark.parametrize("kind", ["x0_outside", "X_d_outside"])
def test_edited_design_rejects_the_old_certificate(variant, kind, half, shipped, capsys):
    tmp, _, cert = half if variant == "half" else shipped
    base = (X_C, HALF) if variant == "half" else (X_C, X_C)
    design = _design(tmp, f"{variant}-{kind}", base, *_edits(kind, variant))
    path = _old_on_edited(tmp, cert, design, f"{variant}-{kind}")
    report = check_certificate(path)
    assert report.exit_code == 3
    verdict = next(r for r in report.results if r.id == "constraint_sets").verdict
    assert not verdict.ok
    key = "evidence.initial_state" if kind == "x0_outside" else "evidence.X_d_in_X_c"
    assert key in verdict.message, verdict.message
    assert _check(path) == 3
    out = capsys.readouterr().out
    assert "REJECTED" in out


@pytest.mark.parametrize("variant", ["half", "shipped"])
@pytest.mark.parametrize("kind", ["x0_outside", "X_d_outside"])
def test_certify_of_the_edited_design_does_not_prove_theorem_1(variant, kind, half, shipped,
                                                               capsys):
    tmp = (half if variant == "half" else shipped)[0]
    base = (X_C, HALF) if variant == "half" else (X_C, X_C)
    design = _design(tmp, f"{variant}-{kind}-new", base, *_edits(kind, variant))
    out = tmp / f"{variant}-{kind}-new.json"
    code = main(["certify", str(design), "-o", str(out)])
    capsys.readouterr()
    cert = json.loads(out.read_text())
    cs = _claim(cert, "constraint_sets")
    assert cs["status"] == "failed", cs
    part = "initial_state" if kind == "x0_outside" else "X_d_in_X_c"
    assert cs["evidence"][part]["status"] == "failed"
    assert _claim(cert, "theorem_1")["status"] != "proved"
    assert code == 1
    assert _check(out) == 1


def _with(cert: dict, part: str, value: dict, status: str | None = None) -> dict:
    out = copy.deepcopy(cert)
    cs = _claim(out, "constraint_sets")
    cs["evidence"][part] = value
    if status is not None:
        cs["status"] = status
    return out


def _verdict(tmp: Path, cert: dict, name: str):
    path = tmp / f"{name}.json"
    path.write_text(json.dumps(cert))
    report = check_certificate(path)
    return report, next(r for r in report.results if r.id == "constraint_sets").verdict


def test_checker_rejects_wrong_multipliers_and_false_witnesses(half):
    tmp, _, cert = half
    cs = _claim(cert, "constraint_sets")
    bad = _with(cert, "S_x_in_X_c", {**cs["evidence"]["S_x_in_X_c"],
                                     "bounds": [{"value": "3/2", "multipliers": ["2"]}]})
    report, v = _verdict(tmp, bad, "mult")
    assert report.exit_code == 3 and "evidence.S_x_in_X_c.bounds[0]" in v.message
    # a "witness" of X_d outside X_c that lies inside X_c
    bad = _with(cert, "X_d_in_X_c", {"status": "failed", "bounds": [],
                                     "witness": {"point": ["0"], "row": 0}}, "failed")
    report, v = _verdict(tmp, bad, "witness")
    assert report.exit_code == 3 and "satisfies row 0 of X_c" in v.message
    # the form must be the checker's
    bad = _with(cert, "S_x_in_X_c", {**cs["evidence"]["S_x_in_X_c"], "form": "all"})
    report, v = _verdict(tmp, bad, "form")
    assert report.exit_code == 3 and "evidence.S_x_in_X_c.form" in v.message
    # status must combine the parts'
    bad = copy.deepcopy(cert)
    _claim(bad, "constraint_sets")["evidence"]["initial_state"] = {"status": "inconclusive",
                                                                   "violates": None}
    report, v = _verdict(tmp, bad, "combine")
    assert report.exit_code == 3 and "its parts give 'inconclusive'" in v.message


def test_a_certificate_without_the_claim_or_the_dependency_is_rejected(half):
    tmp, _, cert = half
    bad = copy.deepcopy(cert)
    bad["claims"] = [c for c in bad["claims"] if c["id"] != "constraint_sets"]
    for c in bad["claims"]:
        c["depends_on"] = [d for d in c["depends_on"] if d != "constraint_sets"]
    path = tmp / "missing.json"
    path.write_text(json.dumps(bad))
    report = check_certificate(path)
    assert report.exit_code == 3 and "constraint_sets" in report.rejected
    bad = copy.deepcopy(cert)
    _claim(bad, "theorem_1")["depends_on"].remove("constraint_sets")
    path.write_text(json.dumps(bad))
    report = check_certificate(path)
    assert report.exit_code == 3
    assert "claim 'theorem_1': depends_on must list 'constraint_sets'" in report.rejected


def test_ellipsoidal_h_x_is_decided_exactly(tmp_path):
    """h_x = 4 - x^2: S_x = [-2, 2] ⊆ X_c = [-2, 2] (touching, exact); X_c = [-1.9, 2]: a
    rational point of S_x below -1.9 refutes it, and the checker re-verifies the point."""
    design = _design(tmp_path, "ell", (X_C, X_C + '\nh_x = "4 - x**2"'))
    from mrverify.certify.constraint_sets import claim_constraint_sets
    from mrverify.certify.context import build_context

    cs = claim_constraint_sets(build_context(load_design(design)))
    assert cs["evidence"]["S_x_in_X_c"]["form"] == "ellipsoid"
    assert cs["evidence"]["S_x_in_X_c"]["status"] == "proved"
    design = _design(tmp_path, "ell2", (X_C, 'X_c = { lower = [-1.9], upper = [2.0] }\n'
                                              'h_x = "4 - x**2"'))
    cs = claim_constraint_sets(build_context(load_design(design)))
    part = cs["evidence"]["S_x_in_X_c"]
    assert part["status"] == "failed"
    from fractions import Fraction

    x = Fraction(part["witness"]["point"][0])
    assert x < Fraction(-19, 10) and 4 - x * x >= 0
    from mrverify.check.claims.constraint_sets import _s_x, design_sets

    sets = design_sets(load_design(design))
    assert "row 1 of X_c" in _s_x(part, sets, 1)
