"""``mrverify certify DESIGN --envelope`` and ``mrverify check`` on its certificate (exit codes)."""

from __future__ import annotations

import contextlib
import io
import json
from fractions import Fraction
from pathlib import Path

import pytest

from mrverify.cli import main
from mrverify.format import write_certificate

ROOT = Path(__file__).resolve().parents[2]
PENDULUM = ROOT / "examples" / "assumption2" / "pendulum-envelope.toml"
SEGWAY = ROOT / "examples" / "segway" / "example1.toml"


def _env(cert):
    return next(c for c in cert["claims"] if c["id"] == "assumption_2_envelope")


@pytest.fixture(scope="module")
def certs(tmp_path_factory):
    """``name -> (certificate dict, stdout)`` of ``certify --envelope`` (once per module)."""
    out = tmp_path_factory.mktemp("env")
    made = {}
    for name, path in (("pendulum", PENDULUM), ("segway", SEGWAY)):
        target = out / f"{name}.json"
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            code = main(["certify", str(path), "--envelope", "-o", str(target)])
        assert code == 1                                   # theorem_1 is not proved for either
        made[name] = (json.loads(target.read_text()), buf.getvalue())
    return made


def test_pendulum_envelope_is_the_last_claim_and_proved(certs):
    cert, stdout = certs["pendulum"]
    assert [c["id"] for c in cert["claims"]][-1] == "assumption_2_envelope"
    assert len(cert["claims"]) == 14
    env = _env(cert)
    assert env["status"] == "proved" and env["depends_on"] == []
    ev = env["evidence"]
    s_p, s_f = Fraction(ev["s_proved"]), Fraction(ev["s_failed"])
    # the CLI's time budget may stop the bisection early on a loaded machine; the exact numbers
    # are tested with a box budget in test_envelope.py
    assert Fraction(1, 2) <= s_p <= Fraction(35, 64) < Fraction(9, 16) <= s_f <= Fraction(3, 4)
    lo, hi = (Fraction(q) for q in ev["ranges"]["x_theta"])
    assert (lo, hi) == (-3 * s_p, 3 * s_p)
    assert f"envelope: proved: Assumption 2 holds on D_s x S_e x V_s with this S_e for x_theta in [{lo}, {hi}]" \
        in stdout


def test_segway_envelope_failed_at_rest(certs):
    cert, stdout = certs["segway"]
    env = _env(cert)
    assert env["status"] == "failed" and env["evidence"]["s_failed"] == "0"
    assert "envelope: failed: no envelope of the form D_s x S_e x V_s" in stdout


@pytest.mark.parametrize("name", ["pendulum", "segway"])
def test_check_verifies_the_envelope(certs, tmp_path, monkeypatch, name):
    monkeypatch.chdir(ROOT)
    path, report = tmp_path / "c.json", tmp_path / "r.json"
    write_certificate(path, certs[name][0])
    assert main(["check", str(path), "--json", str(report)]) == 1
    verdicts = {c["id"]: (c["status"], c["verdict"]) for c in json.loads(report.read_text())["claims"]}
    assert verdicts["assumption_2_envelope"] == (_env(certs[name][0])["status"], "verified")


def _raise_s_proved(ev):
    s = Fraction(ev["s_failed"])
    ev["s_proved"] = str(s)
    ev["s_failed"] = "1"
    ev["ranges"] = {"x_theta": [str(-3 * s), str(3 * s)]}


def _remove_leaf(ev):
    tree = ev["proof"]["tree"]
    del tree[next(i for i, n in enumerate(tree) if n.get("leaf") == "u")]


def _move_rest_witness(ev):
    ev["witness"]["z1"] = ev["witness"]["z0"]           # no sign change of L_g h on a point


# (each tamper of test_envelope.py is rejected by the claim's checker; these go through `mrverify check`)
CASES = [("pendulum", _raise_s_proved, "does not contain"), ("pendulum", _remove_leaf, "do not cover"),
         ("segway", _move_rest_witness, "L_g h does not change sign")]


@pytest.mark.parametrize(("name", "tamper", "match"), CASES, ids=[f"{n}-{t.__name__}" for n, t, _ in CASES])
def test_tampered_envelope_exits_3_naming_the_claim(certs, tmp_path, capsys, monkeypatch, name, tamper, match):
    monkeypatch.chdir(ROOT)
    cert = json.loads(json.dumps(certs[name][0]))
    tamper(_env(cert)["evidence"])
    path = tmp_path / "bad.json"
    write_certificate(path, cert)
    capsys.readouterr()
    assert main(["check", str(path)]) == 3
    out, err = capsys.readouterr()
    assert "REJECTED: claim 'assumption_2_envelope'" in out, out + err
    assert match in out


BAD = [
    (PENDULUM, ["--envelope-scale", "V"], "--envelope-scale: only with --envelope"),
    (PENDULUM, ["--envelope", "--envelope-scale", "x_omega"], "--envelope-scale x_omega: expected 'all', 'V', 'D'"),
    (PENDULUM, ["--envelope", "--envelope-scale", "V"], "the condition depends on none of these variables"),
    (PENDULUM, ["--envelope", "--dask", "local:x"], "--dask"),
    (PENDULUM, ["--envelope-seconds", "5"], "--envelope-seconds: only with --envelope"),
    (PENDULUM, ["--envelope", "--envelope-seconds", "0"], "--envelope-seconds: expected a positive number"),
    (PENDULUM, ["--envelope", "--envelope-seconds", "nan"], "--envelope-seconds: expected a positive number"),
    (ROOT / "examples" / "assumption2" / "di-positive.toml", ["--envelope"], "kept: none"),
]


@pytest.mark.parametrize(("design", "extra", "match"), BAD, ids=[b[2][:30] for b in BAD])
def test_bad_envelope_options_exit_2_and_write_nothing(tmp_path, capsys, design, extra, match):
    out = tmp_path / "c.json"
    assert main(["certify", str(design), "-o", str(out), *extra]) == 2
    err = capsys.readouterr().err
    assert match in err and err.count("\n") == 1, err
    assert not out.exists()


def test_without_envelope_there_is_no_envelope_claim(tmp_path):
    out = tmp_path / "c.json"
    assert main(["certify", str(SEGWAY), "-o", str(out)]) == 1
    ids = [c["id"] for c in json.loads(out.read_text())["claims"]]
    assert len(ids) == 13 and "assumption_2_envelope" not in ids


def test_dask_runs_the_envelope_branch_and_bound():
    """The same proof tree at s = 1/2 on a local Dask cluster as in this process."""
    pytest.importorskip("distributed")
    from mrverify.certify.assumption2.bnb import Budget
    from mrverify.certify.assumption2.envelope_claim import envelope_claim
    from mrverify.design import load_design

    design = load_design(PENDULUM)
    kw = {"steps": 1, "budget": Budget(boxes=20_000, seconds=600), "seconds": 3600.0}
    here, there = envelope_claim(design, **kw), envelope_claim(design, dask="local:1", **kw)
    assert here["evidence"]["s_proved"] == there["evidence"]["s_proved"] == "1/2"
    assert here["evidence"]["proof"] == there["evidence"]["proof"]


def test_certify_passes_workers_and_dask_to_assumption_2(monkeypatch):
    """``certify --workers W --dask A`` reaches assumption_2's branch and bound (run here, not pooled)."""
    import importlib

    from mrverify.certify import certify
    from mrverify.design import load_design

    a2 = importlib.import_module("mrverify.certify.assumption2.claims")   # the package exports a function `claims`
    seen = []
    real = a2.branch_and_bound

    def spy(cond, budget, *, workers=1, dask=None):
        seen.append((workers, dask))
        return real(cond, budget)                # this process: the address is not contacted

    monkeypatch.setattr(a2, "branch_and_bound", spy)
    cert = certify(load_design(ROOT / "examples" / "assumption2" / "di-positive.toml"), workers=2,
                   dask="tcp://127.0.0.1:1")
    assert seen == [(2, "tcp://127.0.0.1:1")]
    assert next(c for c in cert["claims"] if c["id"] == "assumption_2")["status"] == "proved"


def test_envelope_seconds_sets_the_step_budget(monkeypatch):
    import importlib

    from mrverify.certify import certify
    from mrverify.certify.assumption2.bnb import Budget
    from mrverify.design import load_design

    mod = importlib.import_module("mrverify.certify.assumption2.envelope_claim")
    seen = []
    real = mod.envelope_claim

    def spy(design, **kw):
        seen.append((kw["budget"], kw["seconds"]))
        return real(design, **kw)

    monkeypatch.setattr(mod, "envelope_claim", spy)
    cert = certify(load_design(SEGWAY), envelope=True, envelope_seconds=2.5)
    assert seen == [(Budget(boxes=2_500, seconds=2.5), 7.5)]
    assert _env(cert)["status"] == "failed"
