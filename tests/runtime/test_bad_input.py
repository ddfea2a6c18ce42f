"""What the certified runtime refuses: a table of (input, match) rows, each a BadInput naming
the file, in the library and as exit 2 of ``simulate --certificate``."""

from __future__ import annotations

import json
import shutil

import pytest

from mrverify.cli import main
from mrverify.errors import BadInput
from mrverify.runtime import load_certified

from ._shipped import FLOOR_CERT, FLOOR_DESIGN, ROOT

SCALAR_CERT = ROOT / "certificates" / "scalar.json"
SCALAR_DESIGN = ROOT / "examples" / "scalar" / "scalar.toml"


def _tampered(tmp_path):
    cert = json.loads(FLOOR_CERT.read_text())
    tube = next(c for c in cert["claims"] if c["id"] == "tube")
    tube["evidence"]["directions"][0]["support"][3] = "0"      # below the certified support
    path = tmp_path / "tampered.json"
    path.write_text(json.dumps(cert))
    return path, FLOOR_DESIGN


def _edited_design(tmp_path):
    design = tmp_path / "scalar-floor.toml"
    shutil.copyfile(FLOOR_DESIGN, design)
    with design.open("a") as fh:
        fh.write("# one more comment\n")
    return FLOOR_CERT, design


def _not_json(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text("{")
    return path, FLOOR_DESIGN


CASES = [
    # (builder of (certificate, design), kwargs, the file named, what the message says)
    ("unverified", _tampered, {}, "cert", "the checker rejects the certificate"),
    ("theorem_1 not proved", lambda _: (SCALAR_CERT, SCALAR_DESIGN), {}, "cert",
     "theorem_1 is failed, not proved"),
    ("sampled-data theorem not proved", lambda _: (FLOOR_CERT, FLOOR_DESIGN),
     {"theorem": "theorem_1_sampled_data"}, "cert",
     "theorem_1_sampled_data is inconclusive, not proved"),
    ("design hash mismatch", _edited_design, {}, "design", "SHA-256 .* differs from"),
    ("another certificate's design", lambda _: (FLOOR_CERT, SCALAR_DESIGN), {}, "design",
     "SHA-256 .* differs from"),
    ("not JSON", _not_json, {}, "cert", "broken.json"),
]


@pytest.mark.parametrize(("build", "kwargs", "named", "match"), [c[1:] for c in CASES],
                         ids=[c[0] for c in CASES])
def test_runtime_refuses(tmp_path, build, kwargs, named, match):
    cert, design = build(tmp_path)
    with pytest.raises(BadInput, match=match) as info:
        load_certified(cert, design, **kwargs)
    assert str(cert if named == "cert" else design) in str(info.value)


@pytest.mark.parametrize(("build", "named", "match"),
                         [(c[1], c[3], c[4]) for c in CASES if not c[2]],
                         ids=[c[0] for c in CASES if not c[2]])
def test_simulate_certificate_exits_2(tmp_path, capsys, build, named, match):
    cert, design = build(tmp_path)
    out = tmp_path / "traj.csv"
    assert main(["simulate", str(design), "--certificate", str(cert), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert str(cert if named == "cert" else design) in err
    assert not out.exists()


def test_unknown_theorem_is_bad_input():
    with pytest.raises(BadInput, match="theorem 'theorem_2': expected one of theorem_1, "
                                       "theorem_1_sampled_data"):
        load_certified(FLOOR_CERT, FLOOR_DESIGN, theorem="theorem_2")


def test_certificate_flag_refuses_a_baseline_or_another_rate(capsys):
    code = main(["simulate", str(FLOOR_DESIGN), "--certificate", str(FLOOR_CERT),
                 "--planner-rate", "4"])
    assert code == 2 and "--planner-rate cannot be combined" in capsys.readouterr().err


def test_simulate_theorem_flag_reaches_the_runtime(capsys):
    code = main(["simulate", str(FLOOR_DESIGN), "--certificate", str(FLOOR_CERT),
                 "--theorem", "theorem_1_sampled_data"])
    err = capsys.readouterr().err
    assert code == 2 and "theorem_1_sampled_data is inconclusive, not proved" in err
    assert str(FLOOR_CERT) in err
    assert main(["simulate", str(FLOOR_DESIGN), "--theorem", "theorem_1_sampled_data"]) == 2
