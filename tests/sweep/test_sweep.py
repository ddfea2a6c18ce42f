"""``mrverify sweep``: every row is what a separate ``certify`` at that rate says."""

from __future__ import annotations

import json
from decimal import Decimal
from pathlib import Path

import pytest

from mrverify.cli import main
from mrverify.design import load_design
from mrverify.sweep import design_at, sweep

ROOT = Path(__file__).resolve().parents[2]
DI = ROOT / "examples" / "double-integrator" / "double-integrator.toml"
PERIODS = ["0.25", "0.5", "1.5"]


@pytest.fixture(scope="module")
def di_sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    code = main(["-q", "sweep", str(DI), "--planner-periods", ",".join(PERIODS), "--workers", "2",
                 "--simulate", "--duration", "3", "-o", str(out / "sweep.json"), "--plot", str(out / "s.png")])
    return code, json.loads((out / "sweep.json").read_text()), out


def test_every_row_matches_a_separate_certify(di_sweep, tmp_path):
    code, data, _ = di_sweep
    assert [r["planner_period"] for r in data["rows"]] == PERIODS
    for row in data["rows"]:
        text = DI.read_text().replace("planner_period = 0.5", f"planner_period = {row['planner_period']}")
        path = tmp_path / f"di-{row['planner_period']}.toml"
        path.write_text(text)
        cert_path = tmp_path / f"cert-{row['planner_period']}.json"
        exit_code = main(["-q", "certify", str(path), "-o", str(cert_path)])
        cert = json.loads(cert_path.read_text())
        assert row["claims"] == {c["id"]: c["status"] for c in cert["claims"]}, row["planner_period"]
        assert exit_code == (0 if row["claims"]["theorem_1"] == "proved" else 1)


def test_the_answers_name_the_slowest_rates(di_sweep):
    code, data, out = di_sweep
    proved = [Decimal(r["planner_period"]) for r in data["rows"] if r["claims"]["theorem_1"] == "proved"]
    safe = [Decimal(r["planner_period"]) for r in data["rows"] if r["simulated_safe"]]
    assert data["slowest_planner_period_theorem_1_proved"] == (str(max(proved)) if proved else None)
    assert data["slowest_planner_period_simulated_safe"] == (str(max(safe)) if safe else None)
    assert code == (0 if proved else 1)
    # X_c is bounded and there is no h_x: S_x ⊆ X_c is refuted at every rate, so no rate proves
    # theorem_1; the rate-dependent claims still hold at the design's own rate
    assert proved == [] and code == 1
    assert all(r["claims"]["constraint_sets"] == "failed" for r in data["rows"])
    own = next(r for r in data["rows"] if Decimal(r["planner_period"]) == Decimal("0.5"))
    assert own["claims"]["assumption_3"] == "proved" and own["claims"]["property_3"] == "proved"
    assert (out / "s.png").stat().st_size > 1000


def test_in_process_sweep_equals_the_parallel_one(di_sweep):
    _, data, _ = di_sweep
    result = sweep(load_design(DI), ["1.5"], workers=1)
    (row,) = result.rows
    assert row.status == data["rows"][2]["claims"]


def test_dask_local_cluster_gives_the_same_rows(di_sweep):
    pytest.importorskip("distributed")
    _, data, _ = di_sweep
    result = sweep(load_design(DI), ["0.25", "1.5"], dask="local:2")
    assert [r.status for r in result.rows] == [data["rows"][0]["claims"], data["rows"][2]["claims"]]


def test_design_at_keeps_everything_but_the_timing():
    design = load_design(DI)
    other = design_at(design, Decimal("0.25"), Decimal("0.001"))
    assert other.exact["timing.planner_period"] == Decimal("0.25") and other.horizon == design.horizon
    assert {k: v for k, v in other.exact.items() if not k.startswith("timing")} == \
        {k: v for k, v in design.exact.items() if not k.startswith("timing")}


def test_a_rate_that_is_not_a_whole_multiple_is_a_row_error():
    result = sweep(load_design(DI), ["0.0005"], ["0.001"])
    (row,) = result.rows
    assert row.claims == () and "timing.planner_period" in row.error
    assert result.slowest_proved() is None


@pytest.mark.parametrize("argv, match", [
    (["--planner-periods", "0.1,abc"], "expected positive decimal periods"),
    (["--planner-periods", "0.1,-1"], "expected positive decimal periods"),
    (["--planner-periods", "0.1,0.1"], "listed twice"),
    (["--planner-periods", "0.1", "--low-level-periods", "0"], "--low-level-periods"),
    (["--planner-periods", "0.1", "--workers", "0"], "--workers"),
    ([], "--planner-periods"),
])
def test_bad_arguments_exit_2_in_one_line(argv, match, capsys):
    try:
        code = main(["sweep", str(DI), *argv])
    except SystemExit as exc:          # argparse's own errors (required option, type)
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert match in err[-1]


def test_readme_rate_sweep_table_is_the_stored_sweeps():
    """The documentation's summary rows are what examples/sweep/<design>.json say."""
    section = (ROOT / "docs" / "methods" / "rate-sweep.md").read_text()
    rows = [line for line in section.splitlines() if line.startswith("| `")]
    assert len(rows) == 8
    for line in rows:
        name, swept, proved_at, slowest, safe = [c.strip() for c in line.strip("|").split("|")]
        data = json.loads((ROOT / "examples" / "sweep" / f"{name.strip('`')}.json").read_text())
        periods = [r["planner_period"] for r in data["rows"]]
        assert swept == ", ".join(periods)
        proved = [r["planner_period"] for r in data["rows"] if r["claims"]["theorem_1"] == "proved"]
        assert proved_at == ("none" if not proved else "all" if proved == periods else ", ".join(proved))
        assert slowest == (data["slowest_planner_period_theorem_1_proved"] or "none")
        safe_row = next((r for r in data["rows"]
                         if r["planner_period"] == data["slowest_planner_period_simulated_safe"]), None)
        want = "none" if safe_row is None else safe_row["planner_period"]
        if safe_row is not None and safe_row["planner_failures"]:
            want += f" ({safe_row['planner_failures']} planner fallbacks)"
        assert safe == want


def test_low_level_periods_multiply_the_rows(tmp_path):
    scalar = ROOT / "examples" / "scalar" / "scalar-floor.toml"     # theorem_1 proved at 0.5 s
    out = tmp_path / "s.json"
    assert main(["-q", "sweep", str(scalar), "--planner-periods", "0.5,1", "--low-level-periods",
                 "0.001,0.002", "-o", str(out)]) == 0
    rows = json.loads(out.read_text())["rows"]
    assert [(r["planner_period"], r["low_level_period"]) for r in rows] == [
        ("0.5", "0.001"), ("0.5", "0.002"), ("1", "0.001"), ("1", "0.002")]
    for r in rows:
        design = design_at(load_design(scalar), Decimal(r["planner_period"]), Decimal(r["low_level_period"]))
        assert design.low_level_period == float(r["low_level_period"])
        cert = tmp_path / "c.json"
        main(["-q", "certify", str(design_path(tmp_path, design)), "-o", str(cert)])
        assert r["claims"] == {c["id"]: c["status"] for c in json.loads(cert.read_text())["claims"]}


def design_path(tmp_path: Path, design) -> Path:
    path = tmp_path / "d.toml"
    path.write_text(design.to_toml())
    return path
