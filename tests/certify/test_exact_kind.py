"""``S_e_outer.kind = "exact"`` certified: the ellipsoid form of ``tube`` and ``terminal_set_rpi``.

The paper's Example 2 with the ellipsoid in the tube: its certificate checks (exit 1: Assumption 2
is refuted, as with the box), with the terminal set, Assumption 3 and Property 3 proved, where the
box gives no terminal set (README, "Exact error set"). Supports stated below their true value are
rejected (exit 3, naming the claim).
"""

from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path

import pytest

from mrverify.cli import main
from mrverify.format import write_certificate

ROOT = Path(__file__).resolve().parents[2]
DESIGN = ROOT / "examples" / "segway" / "example2-exact.toml"


def _claims(cert: dict) -> dict:
    return {c["id"]: c for c in cert["claims"]}


@pytest.fixture(scope="module")
def certificate(tmp_path_factory):
    out = tmp_path_factory.mktemp("exact") / "cert.json"
    assert main(["-q", "certify", str(DESIGN), "-o", str(out)]) == 1    # theorem_1 failed (A2)
    return json.loads(out.read_text())


def _check(cert: dict, tmp_path: Path, capsys) -> tuple[int, str]:
    path = tmp_path / "c.json"
    write_certificate(path, cert)
    capsys.readouterr()
    code = main(["check", str(path), "--design", str(DESIGN)])
    out, err = capsys.readouterr()
    return code, out + err


def test_exact_certificate_checks_and_proves_the_terminal_set(certificate, tmp_path, capsys):
    code, _ = _check(certificate, tmp_path, capsys)
    assert code == 1                                    # valid; theorem_1 failed, not rejected
    got = {k: c["status"] for k, c in _claims(certificate).items()}
    assert {k: got[k] for k in ("tube", "terminal_set_rpi", "assumption_3", "property_3",
                                "mpc_initial_feasibility", "assumption_2", "theorem_1")} == {
        "tube": "proved", "terminal_set_rpi": "proved", "assumption_3": "proved",
        "property_3": "proved", "mpc_initial_feasibility": "proved", "assumption_2": "failed",
        "theorem_1": "failed"}
    assert len(certificate["data"]["X_F"]["b"]) == 30
    box = _claims(json.loads((ROOT / "certificates" / "segway-example2.json").read_text()))
    assert box["terminal_set_rpi"]["status"] == "failed"        # no RPI set with the box
    assert box["property_3"]["status"] != "proved"


def test_stated_supports_lie_between_the_exact_support_and_the_box(certificate):
    """s_N along theta: the ellipsoid's 0.37122 against the box certificate's 0.44013."""
    box = _claims(json.loads((ROOT / "certificates" / "segway-example2.json").read_text()))
    row = lambda cert, i: next(d for d in cert["evidence"]["directions"]  # noqa: E731
                               if d["source"] == {"set": "X", "row": i})
    for i in range(2):
        s_exact = [Fraction(v) for v in row(_claims(certificate)["tube"], i)["support"]]
        s_box = [Fraction(v) for v in row(box["tube"], i)["support"]]
        assert all(a <= b for a, b in zip(s_exact, s_box, strict=True))
        assert float(s_exact[-1]) == pytest.approx(0.37122, abs=5e-6)
        assert float(s_box[-1]) == pytest.approx(0.44013, abs=5e-6)


def _halve_ellipsoid_support(cert):
    d = _claims(cert)["tube"]["evidence"]["directions"][0]
    d["ellipsoid_support"][3] = str(Fraction(d["ellipsoid_support"][3]) / 2)


def _lower_a_support(cert):
    d = _claims(cert)["tube"]["evidence"]["directions"][1]
    d["support"][-1] = str(Fraction(d["support"][-1]) * Fraction(999, 1000))


def _lower_a_terminal_w(cert):
    f = _claims(cert)["terminal_set_rpi"]["evidence"]["facets"][2]
    f["w"] = str(Fraction(f["w"]) * Fraction(99, 100))


def _wrong_q_inverse(cert):
    ev = _claims(cert)["tube"]["evidence"]
    ev["Q_e_inverse"][0][0] = str(Fraction(ev["Q_e_inverse"][0][0]) / 4)


def _drop_q_inverse(cert):
    del _claims(cert)["terminal_set_rpi"]["evidence"]["Q_e_inverse"]


TAMPER = [(_halve_ellipsoid_support, "tube"), (_lower_a_support, "tube"),
          (_lower_a_terminal_w, "terminal_set_rpi"), (_wrong_q_inverse, "tube"),
          (_drop_q_inverse, "terminal_set_rpi")]


@pytest.mark.parametrize("tamper, named", TAMPER, ids=[t.__name__ for t, _ in TAMPER])
def test_tampered_exact_certificate_is_rejected(certificate, tmp_path, capsys, tamper, named):
    cert = json.loads(json.dumps(certificate))
    tamper(cert)
    code, text = _check(cert, tmp_path, capsys)
    assert code == 3
    assert named in text


def test_a_refutation_for_the_exact_kind_takes_its_points_in_S_e(tmp_path, capsys):
    """scalar-unstable with kind = "exact": W is T_r S_e + p itself, and a width refutation
    whose points lie in S_e refutes every terminal set (failed, verified); the same refutation
    with a point outside S_e is rejected."""
    design = tmp_path / "scalar-unstable-exact.toml"
    src = ROOT / "examples" / "scalar" / "scalar-unstable.toml"
    design.write_text(src.read_text().replace('kind = "box"', 'kind = "exact"'))
    out = tmp_path / "c.json"
    assert main(["-q", "certify", str(design), "-o", str(out)]) == 1
    cert = json.loads(out.read_text())
    mine = _claims(cert)
    assert mine["terminal_set_rpi"]["status"] == "failed"
    ref = mine["terminal_set_rpi"]["evidence"]["refutation"]
    assert main(["-q", "check", str(out), "--design", str(design)]) == 1
    key = "e_plus" if ref["kind"] == "width" else "w_plus"
    point = ref[key][0] if ref["kind"] == "width" else ref[key]
    point[0] = str(2 * Fraction(point[0]) + 1)          # now outside S_e = [-1/10, 1/10]
    write_certificate(out, cert)
    capsys.readouterr()
    assert main(["check", str(out), "--design", str(design)]) == 3
    got = capsys.readouterr()
    assert "terminal_set_rpi" in got.out + got.err
