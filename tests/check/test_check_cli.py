"""``mrverify check`` on hand-made certificates: exit codes, tampering, bad input."""

from __future__ import annotations

import copy
import json

import pytest

from mrverify.cli import main
from mrverify.format import dumps, write_certificate
from tests.check import _certs


@pytest.fixture
def case(tmp_path):
    """(design path, certificate dict, certificate path) of the scalar integrator."""
    design = _certs.copy_design(tmp_path)
    cert = _certs.integrator(design)
    path = tmp_path / "cert.json"
    write_certificate(path, cert)
    return design, cert, path


def run(capsys, *args) -> tuple[int, str, str]:
    code = main(["check", *map(str, args)])
    out, err = capsys.readouterr()
    return code, out, err


def test_valid_certificate_exit_1_with_every_claim_verified(case, capsys, tmp_path):
    _, _, path = case
    report = tmp_path / "report.json"
    code, out, _ = run(capsys, path, "--json", report)
    assert code == 1
    data = json.loads(report.read_text())
    assert data["exit_code"] == 1 and data["rejected"] is None
    verdicts = {c["id"]: (c["status"], c["verdict"]) for c in data["claims"]}
    assert len(verdicts) == 13 and all(v == "verified" for _, v in verdicts.values())
    assert verdicts["tube"] == ("proved", "verified")
    assert verdicts["theorem_1"] == ("inconclusive", "verified")
    assert "theorem_1 is inconclusive" in out
    trusted = {c["id"]: c["trusted"] for c in data["claims"]}
    assert trusted["assumption_1"] == [_certs.PLANT, _certs.LIPSCHITZ]
    assert f"taken on trust (not checked):\n  - {_certs.ENFORCES}" in out


def test_all_proved_gives_exit_0(case, capsys, tmp_path, monkeypatch):
    """With Assumption 2 stood in by a verifier that accepts it, theorem_1 proved: exit 0."""
    from mrverify.check import claims as registry
    from mrverify.check.verdict import Verdict

    design, cert, path = case
    real = registry.verifier
    monkeypatch.setattr(registry, "verifier", lambda cid: (
        (lambda c, ctx: Verdict(True, c["status"], "stand-in", 0.0)) if cid == "assumption_2"
        else real(cid)))
    import mrverify.check.verify as verify_module
    monkeypatch.setattr(verify_module, "verifier", registry.verifier)
    a2 = _certs.find(cert, "assumption_2")
    a2["status"], a2["remaining"] = "proved", None
    t1 = _certs.find(cert, "theorem_1")
    t1["status"], t1["remaining"] = "proved", None
    write_certificate(path, cert)
    code, out, _ = run(capsys, path)
    assert code == 0, out
    assert "theorem_1: proved, and every claim it rests on verified" in out


# ------------------------------------------------------------------------------ tampering
def _claim(cert, cid):
    return _certs.find(cert, cid)


def flip_inconclusive_to_proved(cert):
    c = _claim(cert, "assumption_2")
    c["status"], c["remaining"] = "proved", None


def theorem_proved_with_open_dependency(cert):
    c = _claim(cert, "theorem_1")
    c["status"], c["remaining"] = "proved", None


def lower_a_support(cert):
    _claim(cert, "tube")["evidence"]["directions"][0]["support"][2] = "1/8"


def change_a_tube_multiplier(cert):
    _claim(cert, "tube")["evidence"]["directions"][0]["multipliers"][1] = ["1", "0"]


def change_a_terminal_multiplier(cert):
    _claim(cert, "terminal_set_rpi")["evidence"]["facets"][0]["mu"] = ["1", "0"]


def change_a_box_bound(cert):
    _claim(cert, "terminal_set_rpi")["evidence"]["X_F_box"]["upper"][0]["value"] = "1/4"


def break_q_inverse(cert):
    _claim(cert, "S_e_outer")["evidence"]["Q_e_inverse"] = [["1/99"]]


def break_assumption_3_bound(cert):
    _claim(cert, "assumption_3")["evidence"]["X"][0] = _certs.bound("1/2", ["1/2", "0"])


def infeasible_plan(cert):
    _claim(cert, "mpc_initial_feasibility")["evidence"]["inputs"] = [["0"], ["2"], ["0"]]


def wrong_jacobian(cert):
    _claim(cert, "assumption_1")["evidence"]["lipschitz_f"] = "0"
    _claim(cert, "assumption_1")["evidence"]["jacobian_f"] = [[["1", "2"]]]
    _claim(cert, "assumption_1")["evidence"]["splits"] = [1]
    _claim(cert, "assumption_1")["evidence"]["lipschitz_f"] = "1"


def wrong_h_e_at_zero(cert):
    _claim(cert, "property_4")["evidence"]["h_e_at_zero"] = "0"


def float_for_rational(cert):
    _claim(cert, "tube")["evidence"]["directions"][0]["support"][1] = 0.1


def unknown_field(cert):
    _claim(cert, "terminal_set_rpi")["confidence"] = "high"


def unknown_evidence_field(cert):
    _claim(cert, "S_e_outer")["evidence"]["note"] = "trust me"


def remove_claim(cert):
    cert["claims"] = [c for c in cert["claims"] if c["id"] != "assumption_3"]


def duplicate_claim(cert):
    cert["claims"].append(copy.deepcopy(_claim(cert, "tube")))


def drop_required_dependency(cert):
    _claim(cert, "theorem_1")["depends_on"].remove("assumption_2")


def add_cycle(cert):
    _claim(cert, "terminal_set_rpi")["depends_on"] = ["assumption_3"]


def tamper_K(cert):
    cert["data"]["K"] = [["-1/2"]]


def tamper_A_K_enclosure(cert):
    cert["data"]["A_K"]["center"] = [["51/100"]]


def tamper_constraint(cert):
    cert["data"]["X"]["b"] = ["2", "1"]


def proved_without_remaining_null(cert):
    _claim(cert, "tube")["remaining"] = "nothing"


def inconclusive_without_remaining(cert):
    _claim(cert, "sampled_data")["remaining"] = None


TAMPER = [
    (flip_inconclusive_to_proved, "assumption_2"),
    (theorem_proved_with_open_dependency, "theorem_1"),
    (lower_a_support, "tube"),
    (change_a_tube_multiplier, "tube"),
    (change_a_terminal_multiplier, "terminal_set_rpi"),
    (change_a_box_bound, "terminal_set_rpi"),
    (break_q_inverse, "S_e_outer"),
    (break_assumption_3_bound, "assumption_3"),
    (infeasible_plan, "mpc_initial_feasibility"),
    (wrong_jacobian, "assumption_1"),
    (wrong_h_e_at_zero, "property_4"),
    (float_for_rational, "tube"),
    (unknown_field, "terminal_set_rpi"),
    (unknown_evidence_field, "S_e_outer"),
    (remove_claim, "assumption_3"),
    (duplicate_claim, "tube"),
    (drop_required_dependency, "theorem_1"),
    (add_cycle, "terminal_set_rpi"),
    (tamper_K, "data.K"),
    (tamper_A_K_enclosure, "data.A_K"),
    (tamper_constraint, "data.X"),
    (proved_without_remaining_null, "tube"),
    (inconclusive_without_remaining, "sampled_data"),
]


@pytest.mark.parametrize("tamper, named", TAMPER, ids=[t.__name__ for t, _ in TAMPER])
def test_tampering_is_rejected_naming_the_claim(case, capsys, tmp_path, tamper, named):
    _, cert, path = case
    bad = copy.deepcopy(cert)
    tamper(bad)
    path.write_text(dumps(bad))  # bypass the writer's validation on purpose
    report = tmp_path / "report.json"
    code, out, _ = run(capsys, path, "--json", report)
    assert code == 3, out
    rejected = json.loads(report.read_text())["rejected"]
    assert f"'{named}'" in rejected or rejected.startswith(named) or f" {named}" in rejected, \
        rejected


def test_design_changed_after_certification(case, capsys):
    design, _, path = case
    design.write_text(design.read_text().replace("duration = 2.0", "duration = 3.0"))
    code, out, _ = run(capsys, path)
    assert code == 3
    assert "design: SHA-256" in out and "changed after certification" in out


def test_design_option_naming_a_different_copy(case, capsys, tmp_path):
    _, _, path = case
    other = tmp_path / "other"
    other.mkdir()
    copy_ = _certs.copy_design(other, edit=lambda t: t + "\n# another copy\n")
    code, out, _ = run(capsys, path, "--design", copy_)
    assert code == 3 and "design: SHA-256" in out


def test_design_option_naming_an_identical_copy(case, capsys, tmp_path):
    _, _, path = case
    other = tmp_path / "same"
    other.mkdir()
    code, _, _ = run(capsys, path, "--design", _certs.copy_design(other))
    assert code == 1


def test_failed_status_flipped_to_proved(tmp_path, capsys):
    """A refuted terminal set (K = 0: A_K = 1) claimed 'proved' is rejected."""
    design = _certs.copy_design(tmp_path, edit=lambda t: t.replace("gain = [[1.0]]",
                                                                   "gain = [[0.0]]"))
    cert = _certs.no_feedback(design)
    path = tmp_path / "c.json"
    write_certificate(path, cert)
    assert run(capsys, path)[0] == 1
    c = _certs.find(cert, "terminal_set_rpi")
    c["status"] = "proved"
    path.write_text(dumps(cert))
    code, out, _ = run(capsys, path)
    assert code == 3 and "terminal_set_rpi" in out


# ------------------------------------------------------------------------------ bad input
@pytest.mark.parametrize("content, match", [
    ("{\"schema\": ", "is not valid JSON"),
    ("", "is not valid JSON"),
    (json.dumps({"schema": "mrverify-certificate/2", "claims": []}),
     "expected 'mrverify-certificate/1', got 'mrverify-certificate/2'"),
    (json.dumps([1]), "expected a JSON object"),
])
def test_bad_input_exit_2_one_line(tmp_path, capsys, content, match):
    path = tmp_path / "c.json"
    path.write_text(content)
    code, out, err = run(capsys, path)
    assert code == 2 and out == ""
    assert match in err and err.count("\n") == 1 and "Traceback" not in err


def test_missing_certificate_exit_2(tmp_path, capsys):
    code, out, err = run(capsys, tmp_path / "nope.json")
    assert code == 2 and "cannot be read" in err and err.count("\n") == 1


def test_missing_design_exit_2(case, capsys):
    design, _, path = case
    design.unlink()
    code, _, err = run(capsys, path)
    assert code == 2 and "design file cannot be read" in err and err.count("\n") == 1


def test_json_report_not_written_on_bad_input(tmp_path, capsys):
    path = tmp_path / "c.json"
    path.write_text("{")
    report = tmp_path / "r.json"
    assert run(capsys, path, "--json", report)[0] == 2
    assert not report.exists()


def _refuse_non_json(token):
    raise AssertionError(f"{token} is not JSON (a strict parser refuses it)")


def test_simulate_is_reported_separately_as_evidence(case, capsys, tmp_path):
    _, _, path = case
    report = tmp_path / "report.json"
    code, out, _ = run(capsys, path, "--simulate", "--json", report)
    assert code == 1                      # the simulation does not change the verdict
    data = json.loads(report.read_text(), parse_constant=_refuse_non_json)
    sim = data["simulation"]
    assert sim["note"] == "evidence, not proof" and sim["passed"] is True
    assert set(sim["properties"]) >= {"property_1", "property_2", "property_3", "property_4"}
    assert all(p["passed"] for p in sim["properties"].values())
    assert "closed-loop run (evidence, not proof)" in out
    assert data["claims"][0]["verdict"] == "verified"


def test_simulate_skipped_when_rejected(case, capsys, tmp_path):
    _, cert, path = case
    bad = copy.deepcopy(cert)
    lower_a_support(bad)
    path.write_text(dumps(bad))
    report = tmp_path / "report.json"
    code, out, _ = run(capsys, path, "--simulate", "--json", report)
    assert code == 3 and "simulation" not in json.loads(report.read_text())


def test_relative_design_path_resolves_against_the_certificate_ancestors(tmp_path, capsys,
                                                                          monkeypatch):
    design = _certs.copy_design(tmp_path)
    cert = _certs.integrator(design)
    cert["design"]["path"] = "integrator.toml"
    deep = tmp_path / "certificates" / "sub"
    deep.mkdir(parents=True)
    write_certificate(deep / "c.json", cert)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    code, out, _ = run(capsys, deep / "c.json")
    assert code == 1 and "design: SHA-256" not in out


def test_rejection_names_the_root_cause_not_a_cascade(case, capsys, tmp_path):
    _, cert, path = case
    bad = copy.deepcopy(cert)
    lower_a_support(bad)
    bad["claims"].reverse()          # theorem_1 (rejected by cascade) now comes first
    path.write_text(dumps(bad))
    report = tmp_path / "r.json"
    code, _, _ = run(capsys, path, "--json", report)
    data = json.loads(report.read_text())
    assert code == 3 and data["rejected"].startswith("claim 'tube': directions[0]")
    cascade = {c["id"]: c["message"] for c in data["claims"]}
    assert cascade["mpc_initial_feasibility"] == "depends on the rejected claim 'tube'"
