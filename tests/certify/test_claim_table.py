"""Generator, schema and sweep agree: one claim table (mrverify.certify.claims.CLAIMS).

The certificate schema (mrverify/format/schema, copied to certificates/schema.json) may not
import the generator, and the checker keeps its own table (mrverify.check.claims.TABLE), so
their claim ids are compared with the generator's table here; the sweep's columns are built
from the table, and the test reads them back from a rendered sweep. Each comparison is also
run on a copy where one source gained or lost a claim, and must then report it.
"""

from __future__ import annotations

import json
from decimal import Decimal
from pathlib import Path

import pytest

import mrverify
import mrverify.sweep as sweep_mod
from mrverify.certify import claims as gen
from mrverify.certify.claims import CLAIM_IDS, CLAIMS, DERIVED, INDEPENDENT, ORDER, ClaimSpec
from mrverify.check.claims import TABLE
from mrverify.errors import ClaimStatus
from mrverify.sweep import SweepResult, SweepRow, sweep
from mrverify.sweep.report import labels, sweep_json, sweep_table

ROOT = Path(mrverify.__file__).resolve().parents[1]
PACKAGE_SCHEMA = ROOT / "mrverify" / "format" / "schema" / "mrverify-certificate-1.json"
SHIPPED_SCHEMA = ROOT / "certificates" / "schema.json"


def _enum(path: Path) -> list[str]:
    return json.loads(path.read_text(encoding="utf-8"))["$defs"]["claim_id"]["enum"]


def sweep_head(specs=None) -> list[str]:
    """The claim columns of the sweep table of one row with every claim of the table
    (or of ``specs``, put in the table's place)."""
    with pytest.MonkeyPatch.context() as mp:
        if specs is not None:
            mp.setattr(gen, "CLAIMS", tuple(specs))
        ids = tuple(s.id for s in gen.CLAIMS)
        row = SweepRow(Decimal("0.5"), Decimal("0.001"),
                       claims=tuple((cid, ClaimStatus.PROVED) for cid in ids))
        head = sweep_table(SweepResult("x", (row,), False, ids)).splitlines()[0]
    return [cell.strip() for cell in head.strip("|").split("|")][3:]


def sources() -> dict[str, list[str]]:
    """The claim ids each place states (the sweep: its column labels)."""
    return {
        "generator": [s.id for s in CLAIMS],
        "schema": _enum(PACKAGE_SCHEMA),
        "certificates/schema.json": _enum(SHIPPED_SCHEMA),
        "checker": [k.id for k in TABLE],
        "sweep": sweep_head(),
    }


def disagreements(src: dict[str, list[str]], labels: list[str]) -> list[str]:
    """What differs from the generator's table; ``labels``: the table's column labels."""
    table = src["generator"]
    out = []
    if len(set(table)) != len(table):
        out.append("generator: a repeated id")
    for name in ("schema", "certificates/schema.json", "checker"):
        ids = src[name]
        if len(set(ids)) != len(ids):
            out.append(f"{name}: a repeated id")
        out += [f"{name} lacks {cid}" for cid in table if cid not in ids]
        out += [f"{name} has {cid}, not in the table" for cid in ids if cid not in table]
    if src["checker"] != table:
        out.append("checker: not in the table's order")
    if src["sweep"] != labels:
        out.append(f"sweep columns {src['sweep']} are not the table's {labels}")
    return out


def test_generator_schema_checker_and_sweep_agree():
    src = sources()
    labels = [s.label for s in CLAIMS]
    assert disagreements(src, labels) == []
    assert len(src["generator"]) == 14 and src["sweep"][:3] == ["sets", "S_e_outer", "tube"]
    assert len(set(labels)) == len(labels)          # a column names one claim


def _gain(ids: list[str]) -> list[str]:
    return [*ids, "assumption_4"]


def _lose(ids: list[str]) -> list[str]:
    return [cid for cid in ids if cid != "property_4"]


@pytest.mark.parametrize("where", ["generator", "schema", "certificates/schema.json", "checker"])
@pytest.mark.parametrize("change", [_gain, _lose], ids=["gains", "loses"])
def test_a_claim_gained_or_lost_in_one_place_is_reported(where, change):
    src = sources()
    labels = [s.label for s in CLAIMS]
    src[where] = change(src[where])
    if where == "generator":                  # the sweep follows the table it is built from
        specs = ([*CLAIMS, ClaimSpec("assumption_4", label="A4")] if change is _gain
                 else [s for s in CLAIMS if s.id != "property_4"])
        src["sweep"] = sweep_head(specs)
        assert src["sweep"] == [s.label for s in specs]
    found = disagreements(src, labels)
    assert found, (where, change.__name__)
    assert any(line.startswith(("generator", "schema", "certificates", "checker"))
               for line in found)


@pytest.mark.parametrize("change", [lambda head: [*head, "A4"], lambda head: head[1:],
                                    lambda head: head[::-1]], ids=["gains", "loses", "reorders"])
def test_a_sweep_column_gained_lost_or_moved_is_reported(change):
    src = sources()
    src["sweep"] = change(src["sweep"])
    assert disagreements(src, [s.label for s in CLAIMS]) == [
        f"sweep columns {src['sweep']} are not the table's {[s.label for s in CLAIMS]}"]


def test_the_bookkeeping_is_computed_from_the_table():
    assert CLAIM_IDS == tuple(s.id for s in CLAIMS if not s.optional)
    assert CLAIM_IDS[-1] == "theorem_1_sampled_data" and "assumption_2_envelope" not in CLAIM_IDS
    assert INDEPENDENT == ("constraint_sets", "S_e_outer", "tube", "terminal_set_rpi",
                           "assumption_1", "assumption_2", "property_4")
    assert DERIVED == {"property_3": CLAIMS[8].depends_on, "theorem_1": CLAIMS[11].depends_on,
                       "theorem_1_sampled_data": ("theorem_1", "sampled_data")}
    assert set(ORDER) == {s.id for s in CLAIMS} and len(ORDER) == len(CLAIMS)
    for spec in CLAIMS:
        before = set(ORDER[:ORDER.index(spec.id)])
        assert set(spec.depends_on) | set(spec.reads) <= before, spec.id
        assert spec.made_by is None or spec.made_by in before, spec.id
        # a claim is made by exactly one of: its runner, another row's runner, a deduction
        assert sum((spec.runner is not None, spec.made_by is not None, spec.derived)) == 1, spec.id
        assert not spec.derived or spec.deduction.words, spec.id
    assert labels() == {s.id: s.label for s in CLAIMS}


def test_the_order_of_computation_follows_the_dependencies_not_the_rows():
    # rows listed against their dependencies are still computed after them
    specs = (ClaimSpec("c", ("b",)), ClaimSpec("b", ("a",)), ClaimSpec("a"), ClaimSpec("d"))
    assert gen._order(specs) == ("a", "b", "c", "d")
    made = (ClaimSpec("s", made_by="m"), ClaimSpec("m"), ClaimSpec("e", reads=("s",)))
    assert gen._order(made) == ("m", "s", "e")


@pytest.mark.parametrize("specs, match", [
    ((ClaimSpec("a", ("b",)), ClaimSpec("b", ("a",))), "cycle: a, b"),
    ((ClaimSpec("a", ("nowhere",)),), r"not in the table: \['nowhere'\]"),
    ((ClaimSpec("a"), ClaimSpec("a")), "repeated id"),
])
def test_a_broken_table_is_refused(specs, match):
    with pytest.raises(ValueError, match=match):
        gen._order(specs)


def test_the_sweep_lists_its_columns_in_the_table_order(monkeypatch, scalar_design):
    """sweep() orders the columns by the table, whatever order the rows list claims in."""
    backwards = tuple((cid, ClaimStatus.PROVED) for cid in reversed(CLAIM_IDS[:5]))

    def fake_point(toml_text, path, T, dt, simulate, duration, engine):
        return SweepRow(Decimal(T), Decimal(dt), backwards)

    monkeypatch.setattr(sweep_mod, "sweep_point", fake_point)
    result = sweep(scalar_design, ["0.5", "1"], ["0.25"])
    assert result.claim_ids == CLAIM_IDS[:5]
    assert sweep_json(result)["claims"] == list(CLAIM_IDS[:5])
    # a claim the table gains becomes a column, with its label, in the table's place
    extra = ClaimSpec("assumption_4", label="A4")
    monkeypatch.setattr(gen, "CLAIMS", (CLAIMS[0], extra, *CLAIMS[1:]))
    backwards = (("assumption_4", ClaimStatus.FAILED), *backwards)
    result = sweep(scalar_design, ["0.5"], ["0.25"])
    assert result.claim_ids == (CLAIM_IDS[0], "assumption_4", *CLAIM_IDS[1:5])
    assert sweep_table(result).splitlines()[0].split(" | ")[3:5] == ["sets", "A4"]


@pytest.fixture(scope="module")
def scalar_design():
    from mrverify.design import load_design

    return load_design(ROOT / "examples" / "scalar" / "scalar-floor.toml")
