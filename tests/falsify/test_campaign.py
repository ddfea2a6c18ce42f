"""Falsification on the Segway published-code Example 2 (issue 9's must-show items)."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from mrverify.falsify.campaign import dask_installed, run_campaign
from mrverify.falsify.counterexample import read_counterexample, write_counterexamples
from mrverify.falsify.junit import report_json, write_junit
from mrverify.falsify.replay import replay

EX2 = str(Path(__file__).resolve().parents[2] / "examples" / "segway" / "published-code"
          / "example2.toml")


@pytest.fixture(scope="module")
def linear(tmp_path_factory):
    out = tmp_path_factory.mktemp("linear")
    report = run_campaign(EX2, controller="linear-mpc", trials=200, seed=3, batch=8,
                          duration=1.0, stop_on_violation=True)
    return report, write_counterexamples(report, out)


def test_linear_mpc_theta_violation_found_within_200_trials_and_replays(linear):
    report, files = linear
    assert report.violations and report.violations[0].index < 200
    cex = read_counterexample(files["property_3"])
    assert cex.property == "property_3" and cex.margin < -1e-6
    assert "theta" in cex.worst_constraint and "X_d" in cex.worst_constraint
    assert cex.worst_time is not None and 0.0 < cex.worst_time <= 1.0
    res = replay(files["property_3"])
    assert res.reproduced and res.still_violates
    pm = res.robustness.properties["property_3"]
    assert pm.margin == cex.margin and pm.t == cex.worst_time and pm.where == cex.worst_constraint


def test_proposed_campaign_reports_worst_margin_per_property_and_violations_replay(tmp_path):
    report = run_campaign(EX2, controller="proposed", trials=12, seed=5, batch=6, duration=0.5,
                          random_fraction=0.5)
    data = report_json(report)
    assert data["trials_run"] == 12 and set(data["properties"]) == {
        "property_1", "property_2", "property_3", "property_4"}
    for p, r in data["properties"].items():
        worst = report.worst(p)
        assert r["worst_trial"] == worst.index
        assert r["worst_margin"] == worst.robustness.properties[p].margin or isinstance(
            r["worst_margin"], str)
    assert [t.source for t in report.trials] == ["random"] * 6 + [report.optimiser] * 6
    files = write_counterexamples(report, tmp_path)
    assert set(files) == set(report.trials[0].robustness.attacked) & {
        p for t in report.trials for p in t.robustness.violated}
    for path in files.values():
        res = replay(path)
        assert res.reproduced and res.still_violates
    junit = tmp_path / "junit.xml"
    write_junit(junit, report_json(report, files))
    suite = ET.parse(junit).getroot().find("testsuite")
    assert int(suite.get("tests")) == 5
    assert int(suite.get("failures")) == len(files)


def test_same_seed_same_report_serial_or_two_workers():
    kw = dict(controller="linear-mpc", trials=8, seed=11, batch=2, duration=0.3,
              random_fraction=0.5)
    serial = report_json(run_campaign(EX2, workers=1, **kw))
    parallel = report_json(run_campaign(EX2, workers=2, **kw))
    assert json.dumps(serial, sort_keys=True) == json.dumps(parallel, sort_keys=True)
    other = report_json(run_campaign(EX2, workers=1, **{**kw, "seed": 12}))
    assert other["trials"] != serial["trials"]


DI = str(Path(__file__).resolve().parents[2] / "examples" / "double-integrator"
         / "double-integrator.toml")


def test_no_safety_violation_on_a_design_whose_certificate_proves_theorem_1():
    """certificates/double-integrator.json proves theorem_1 (constraints: Properties 1 and 3);
    its sampled-data claim is inconclusive, and the campaign shows why: from errors on the
    boundary of S_e the 1 kHz zero-order hold lets h_e dip slightly below 0 (Property 2)."""
    report = run_campaign(DI, controller="proposed", trials=16, seed=0, batch=8, duration=2.0)
    assert len(report.trials) == 16
    for p in ("property_1", "property_3"):
        assert report.worst_violation(p) is None, p
        assert report.worst(p).robustness.properties[p].margin >= -1e-6
    assert report.worst("property_2").robustness.properties["property_2"].margin > -1e-3


def test_interrupt_keeps_the_trials_done_and_says_so(tmp_path):
    def interrupt(report):
        raise KeyboardInterrupt

    report = run_campaign(EX2, controller="linear-mpc", trials=20, seed=0, batch=4,
                          duration=0.3, progress=interrupt)
    assert report.interrupted and len(report.trials) == 4
    data = report_json(report)
    assert data["interrupted"] and data["trials_run"] == 4
    write_junit(tmp_path / "j.xml", data)
    camp = ET.parse(tmp_path / "j.xml").getroot().find("testsuite/testcase[@name='campaign']")
    assert camp.find("error") is not None


@pytest.mark.parametrize("kwargs, match", [
    (dict(trials=0), "positive"),
    (dict(random_fraction=0.0), "random_fraction"),
    (dict(optimiser="bfgs"), "optimiser"),
])
def test_campaign_bad_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        run_campaign(EX2, **kwargs)


@pytest.mark.skipif(not dask_installed(), reason="dask.distributed not installed (extra 'dask')")
def test_local_dask_cluster_gives_the_serial_report():
    kw = dict(controller="linear-mpc", trials=8, seed=11, batch=2, duration=0.3,
              random_fraction=0.5)
    serial = report_json(run_campaign(EX2, workers=1, **kw))
    on_dask = report_json(run_campaign(EX2, dask="local:2", **kw))
    assert json.dumps(serial, sort_keys=True) == json.dumps(on_dask, sort_keys=True)
