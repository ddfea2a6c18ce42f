"""A campaign as JUnit XML (one test case per attacked property, one for the campaign)
and as a JSON report; both are what CI systems read (GitHub Actions test reporters,
GitLab's ``artifacts:reports:junit``)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from mrverify.falsify.campaign import CampaignReport
from mrverify.io import atomic_write_text, json_float, json_text

__all__ = ["REPORT_SCHEMA", "report_json", "write_json_report", "write_junit"]

REPORT_SCHEMA = "mrverify-falsify-report/1"


def report_json(report: CampaignReport, counterexamples: dict[str, str] | None = None) -> dict:
    """The full report as JSON-ready data; the same seed gives the same dict, whatever the
    number of workers (no timings in it)."""
    s = report.setup
    props = {}
    for p in s.attacked:
        worst = report.worst(p)
        pm = worst.robustness.properties[p] if worst else None
        props[p] = {
            "violated": any(p in t.robustness.violated for t in report.trials),
            "violations": sum(p in t.robustness.violated for t in report.trials),
            "worst_margin": json_float(pm.margin) if pm else None,
            "worst_trial": worst.index if worst else None,
            "worst_time": pm.t if pm else None, "worst_constraint": pm.where if pm else None,
            "first_time": pm.first_t if pm else None,
            "first_constraint": pm.first_where if pm else None,
            "counterexample": (counterexamples or {}).get(p),
        }
    return {"schema": REPORT_SCHEMA, "design": s.design_path, "controller": s.controller,
            "seed": report.seed, "trials_requested": report.requested,
            "trials_run": len(report.trials), "interrupted": report.interrupted,
            "optimiser": report.optimiser, "engine": s.engine, "batch": s.lanes, "duration": s.duration,
            "tolerance": s.tol, "attacked": list(s.attacked),
            "violating_trials": len(report.violations), "properties": props,
            "trials": [{"index": t.index, "source": t.source,
                        "objective": json_float(t.objective), "violated": list(t.robustness.violated),
                        **t.inputs.to_json(), "digest": t.digest,
                        **({"monitor_refused": t.refused} if s.certificate else {})}
                       for t in report.trials],
            **_runtime(report),
            "note": "simulated trials: evidence, not proof; no violation found proves nothing"}


def _runtime(report: CampaignReport) -> dict:
    """The certified runtime's part of the report: the certificate and the plans its monitor
    refused (in total; per trial under ``trials``); nothing when no certificate was run."""
    s = report.setup
    if s.certificate is None:
        return {}
    return {"runtime": {"certificate": s.certificate,
                        "monitor_refused": sum(t.refused for t in report.trials),
                        "trials_with_refusals": sum(1 for t in report.trials if t.refused)}}


def write_json_report(path: str | Path, data: dict) -> Path:
    atomic_write_text(Path(path), json_text(data))
    return Path(path)


def write_junit(path: str | Path, data: dict) -> Path:
    """JUnit XML from :func:`report_json`'s data; a violated property is a ``<failure>``."""
    name = f"mrverify falsify {Path(data['design']).stem} {data['controller']}"
    cases = []
    for p, r in data["properties"].items():
        case = ET.Element("testcase", classname=name, name=p)
        if r["violated"]:
            msg = (f"{p} violated in {r['violations']} of {data['trials_run']} trials; first at "
                   f"t = {r['first_time']} s ({r['first_constraint']}); worst margin "
                   f"{r['worst_margin']} in trial {r['worst_trial']}")
            fail = ET.SubElement(case, "failure", message=msg, type="PropertyViolated")
            fail.text = f"counterexample: {r['counterexample']}"
        else:
            ET.SubElement(case, "system-out").text = (
                f"worst margin {r['worst_margin']} in trial {r['worst_trial']} (evidence, not proof)")
        cases.append(case)
    camp = ET.Element("testcase", classname=name, name="campaign")
    if data["interrupted"] or data["trials_run"] < data["trials_requested"] and not any(
            r["violated"] for r in data["properties"].values()):
        ET.SubElement(camp, "error", message=f"campaign stopped after {data['trials_run']} of "
                      f"{data['trials_requested']} trials", type="Interrupted")
    cases.append(camp)
    failures = sum(1 for c in cases if c.find("failure") is not None)
    errors = sum(1 for c in cases if c.find("error") is not None)
    suite = ET.Element("testsuite", name=name, tests=str(len(cases)), failures=str(failures),
                       errors=str(errors), skipped="0")
    suite.extend(cases)
    root = ET.Element("testsuites", tests=str(len(cases)), failures=str(failures),
                      errors=str(errors))
    root.append(suite)
    ET.indent(root)
    atomic_write_text(Path(path), ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n")
    return Path(path)
