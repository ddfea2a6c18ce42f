"""The checker's Assumption 2 leaves on local processes and on Dask give the same verdicts.

One local Dask cluster of 2 worker processes serves the module (its scheduler address is
passed as ``ADDRESS``; ``--dask local:N`` is exercised once through the CLI, on the bounded
pendulum's certificate). The pendulum's
tree (about 4,000 closed leaves) is checked in this process, on 2 processes and on Dask;
then with two leaves tampered, where every mode must name the same (first) bad leaf.
"""

from __future__ import annotations

import copy
import importlib.util
import json
from pathlib import Path

import pytest

from mrverify.check.claims.assumption_2 import check as _check
from mrverify.check.leaf_pool import MIN_PARALLEL, parse_dask
from mrverify.cli import main
from mrverify.format import dumps

from ..assumption2.outcome import outcome

check = outcome(_check)

pytest.importorskip("distributed")

ROOT = Path(__file__).resolve().parents[2]
DESIGN = ROOT / "examples" / "assumption2" / "pendulum-bounded.toml"


@pytest.fixture(scope="module")
def cluster():
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as c:
        yield c.scheduler_address


@pytest.fixture(scope="module")
def pendulum(di):
    design, claim = di("pendulum")
    assert claim["status"] == "proved" and "tree" in claim["evidence"]
    closed = [n for n in claim["evidence"]["tree"] if n.get("leaf") not in (None, "open")]
    assert len(closed) > 20 * MIN_PARALLEL            # big enough to be split among workers
    return design, claim


@pytest.fixture(scope="module")
def di():
    # the Assumption 2 fixtures live in tests/assumption2; the same claim, computed once here
    from mrverify.certify.assumption2.claims import assumption_2_claim
    from mrverify.design import load_design

    cache: dict = {}

    def get(name: str):
        if name not in cache:
            design = load_design(ROOT / "examples" / "assumption2" / f"{name}.toml")
            cache[name] = (design, assumption_2_claim(design))
        return cache[name]

    return get


def _flip_signs(claim: dict, picks: tuple[int, int]) -> tuple[dict, int]:
    """The claim with the sign of two sign leaves flipped; returns it and the first index."""
    bad = copy.deepcopy(claim)
    tree = bad["evidence"]["tree"]
    signs = [i for i, n in enumerate(tree) if n.get("leaf") == "sign"]
    chosen = sorted(signs[p] for p in picks)
    for i in chosen:
        tree[i]["sign"] = -tree[i]["sign"]
    return bad, chosen[0]


def test_verdicts_identical_serial_processes_dask(pendulum, cluster):
    design, claim = pendulum
    serial = check(claim, design)
    assert serial[0] and "leaves verified; they cover the domain" in serial[1], serial
    assert check(claim, design, workers=2) == serial
    assert check(claim, design, dask=cluster) == serial


@pytest.mark.parametrize("picks", [(-1, 3), (-2, -5)], ids=["early-and-late", "both-late"])
def test_a_bad_leaf_is_named_alike_in_every_mode(pendulum, cluster, picks):
    design, claim = pendulum
    bad, first = _flip_signs(claim, picks)
    serial = check(bad, design)
    assert not serial[0] and serial[1] == (f"tree node {first} (sign): the sign of a row's L_g h "
                                           "is not fixed on the box")
    assert check(bad, design, workers=2) == serial
    assert check(bad, design, dask=cluster) == serial


def _cli(capsys, *args) -> tuple[int, str, str]:
    code = main(["check", *map(str, args)])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def cert_file(tmp_path_factory):
    """The bounded pendulum's certificate (about 1,400 closed leaves), from the generator."""
    from mrverify.certify import certify
    from mrverify.design import load_design

    cert = certify(load_design(DESIGN))
    path = tmp_path_factory.mktemp("cert") / "pendulum-bounded.json"
    path.write_text(dumps(cert))
    return path


def test_cli_dask_gives_the_serial_report(capsys, tmp_path, cert_file):
    """``--dask local:2`` (a cluster of its own; --dask wins over --workers) through the CLI."""
    runs = {}
    for label, extra in {"serial": [], "local": ["--dask", "local:2", "--workers", "2"]}.items():
        report = tmp_path / f"{label}.json"
        code, _, err = _cli(capsys, cert_file, "--design", DESIGN, "--json", report, *extra)
        data = json.loads(report.read_text())
        runs[label] = (code, data["rejected"], [(c["id"], c["verdict"], c["message"]) for c in data["claims"]])
        assert code in (0, 1), err
    assert runs["local"] == runs["serial"]
    a2 = next(m for cid, _, m in runs["serial"][2] if cid == "assumption_2")
    assert "leaves verified; they cover the domain" in a2


BAD_DASK = [
    ("local:0", "expected 'local:N' with N a positive integer"),
    ("local:two", "expected 'local:N' with N a positive integer"),
    ("local:-1", "expected 'local:N' with N a positive integer"),
    ("", "expected a scheduler address or local[:N]"),
]


@pytest.mark.parametrize("spec, message", BAD_DASK, ids=[s or "empty" for s, _ in BAD_DASK])
def test_bad_dask_option_is_bad_input(capsys, tmp_path, spec, message):
    report = tmp_path / "r.json"
    code, out, err = _cli(capsys, ROOT / "certificates" / "scalar.json", "--dask", spec, "--json", report)
    assert code == 2 and message in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1 and not report.exists() and out == ""
    with pytest.raises(ValueError, match="--dask"):
        parse_dask(spec)


def test_dask_not_installed_is_bad_input(capsys, tmp_path, monkeypatch):
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "distributed"
                        else real(name, *a))
    code, out, err = _cli(capsys, ROOT / "certificates" / "scalar.json", "--dask", "local:2")
    assert code == 2 and "pip install mrverify[dask]" in err and out == ""
