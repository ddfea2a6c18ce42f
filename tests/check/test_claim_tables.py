"""The claim tables agree: the generator's (mrverify.certify.claims.CLAIMS), the schema's
claim-id enum and evidence dispatch, the checker's (mrverify.check.claims.TABLE), and the
sweep report's column names."""

from __future__ import annotations

import json
from pathlib import Path

import mrverify
from mrverify.certify.claims import CLAIM_IDS, CLAIMS, DERIVED
from mrverify.check import claims as checker
from mrverify.check.claims import KINDS, REQUIRED_DEPS, REQUIRED_IDS, TABLE
from mrverify.sweep import SweepResult, SweepRow
from mrverify.sweep.report import labels, sweep_table

SCHEMA = Path(mrverify.__file__).parent / "format" / "schema"


def _schema() -> dict:
    return json.loads((SCHEMA / "mrverify-certificate-1.json").read_text())


def test_generator_and_checker_tables_agree():
    gen = {s.id: s for s in CLAIMS}
    assert set(gen) == set(KINDS)
    for cid, spec in gen.items():
        kind = KINDS[cid]
        assert spec.depends_on == kind.requires, cid
        assert spec.derived == kind.derived, cid
        assert spec.optional == kind.optional, cid
    assert set(CLAIM_IDS) == set(REQUIRED_IDS)
    assert DERIVED == {k.id: k.requires for k in TABLE if k.derived}
    assert REQUIRED_DEPS == {s.id: s.depends_on for s in CLAIMS if s.depends_on}


def test_schema_enum_and_dispatch_agree_with_the_tables():
    schema = _schema()
    assert set(schema["$defs"]["claim_id"]["enum"]) == set(KINDS)
    dispatch: dict[str, str] = {}
    for rule in schema["$defs"]["claim"]["allOf"]:
        ident = rule["if"]["properties"]["id"]
        ref = rule["then"]["properties"]["evidence"]["$ref"]
        for cid in ident.get("enum", [ident.get("const")]):
            dispatch[cid] = ref
    assert set(dispatch) == set(KINDS)
    for cid, kind in KINDS.items():
        if kind.derived:
            assert dispatch[cid] == "evidence/derived.json", cid
        else:
            assert dispatch[cid] == f"evidence/{cid}.json", cid
            assert (SCHEMA / dispatch[cid]).is_file(), cid


def test_checker_dispatch_is_static_and_complete():
    source = Path(checker.__file__).read_text()
    assert "importlib" not in source
    assert not (Path(checker.__file__).parent / "placeholder.py").exists()
    for kind in TABLE:
        assert callable(kind.verify) and checker.verifier(kind.id) is kind.verify


def test_certificate_order_is_the_generator_table_and_the_sweep_shows_every_claim():
    assert list(CLAIM_IDS) == [s.id for s in CLAIMS if not s.optional]
    assert set(labels()) == set(KINDS)
    row = SweepRow(planner_period=__import__("decimal").Decimal("0.5"),
                   low_level_period=__import__("decimal").Decimal("0.001"),
                   claims=tuple((cid, "proved") for cid in CLAIM_IDS))
    table = sweep_table(SweepResult("x", (row,), False, CLAIM_IDS))
    head = table.splitlines()[0]
    for cid in CLAIM_IDS:
        assert f" {labels()[cid]} |" in head, cid
