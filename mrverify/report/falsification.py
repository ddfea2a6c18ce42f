"""The falsification part of the report: worst margins and counterexample trajectories.

The input is the JSON report of ``mrverify check --falsify N --falsify-json FILE``
(``mrverify-falsify-report/1``). A counterexample file it names is replayed
(:func:`mrverify.falsify.replay.replay`) to draw its trajectory with the violated
constraint and its first crossing. All of it is simulation: evidence, not proof,
and it never changes a verdict of the checker.
"""

from __future__ import annotations

import hashlib
import json
import logging
from pathlib import Path

from mrverify.errors import BadInput
from mrverify.io import FileRefused, read_regular_file
from mrverify.report import figures
from mrverify.report.errors import ReportInputError
from mrverify.report.sections import Section

__all__ = ["FALSIFY_REPORT_BYTES", "read_falsification", "falsification_section"]

logger = logging.getLogger(__name__)

#: Largest falsification report read (bytes).
FALSIFY_REPORT_BYTES = 64 * 1024 * 1024
SCHEMA = "mrverify-falsify-report/1"


def read_falsification(path: str | Path, design_sha256: str | None) -> dict:
    """The falsification report at ``path``, checked to be about the certificate's design
    (whose SHA-256 is ``design_sha256``; ``None``: not compared).

    Raises
    ------
    ReportInputError
        The file is missing, unreadable, not JSON, not a ``mrverify-falsify-report/1``, or
        its design file's SHA-256 is not the certificate's.
    """
    try:
        raw = read_regular_file(path, limit=FALSIFY_REPORT_BYTES, what="the falsification report")
        data = json.loads(raw.decode("utf-8"))
    except FileRefused as exc:
        raise ReportInputError(f"{path}: {exc}") from None
    except OSError as exc:
        raise ReportInputError(f"{path}: the falsification report cannot be read: "
                               f"{exc.strerror or exc}") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ReportInputError(f"{path}: the falsification report is not JSON ({exc})") from None
    if not isinstance(data, dict) or data.get("schema") != SCHEMA:
        raise ReportInputError(f"{path}: key 'schema': expected {SCHEMA!r} (a report of "
                               "`mrverify check --falsify N --falsify-json FILE`)")
    if not isinstance(data.get("properties"), dict) or not isinstance(data.get("design"), str):
        raise ReportInputError(f"{path}: expected the keys 'design' and 'properties'")
    design = _resolve(data["design"], Path(path)) if design_sha256 is not None else None
    try:
        digest = hashlib.sha256(design.read_bytes()).hexdigest() if design else None
    except OSError:
        digest = None
    if digest is not None and digest != design_sha256:
        raise ReportInputError(f"{path}: key 'design': the falsification report is about "
                               f"{data['design']}, whose SHA-256 ({digest[:16]}...) is not the "
                               f"certificate's design ({design_sha256[:16]}...)")
    return data


def _resolve(recorded: str, near: Path) -> Path | None:
    """A recorded path: as is (absolute or against the working directory), else next to
    ``near`` or any of its ancestors; ``None`` when not found."""
    p = Path(recorded)
    if p.is_file():
        return p
    if not p.is_absolute():
        for base in near.resolve().parents:
            if (base / p).is_file():
                return base / p
    return None


def _margin(value) -> str:
    if value is None:
        return "—"
    if isinstance(value, str):
        return value
    return repr(float(value))


def falsification_section(data: dict, path: str | Path) -> Section:
    """The section: the campaign, the worst margin per property, each counterexample drawn."""
    sec = Section("Falsification (evidence, not proof)", "falsification")
    sec.paragraphs.append(
        f"{data.get('trials_run')} of {data.get('trials_requested')} simulated trials "
        f"(controller {data.get('controller')}, seed {data.get('seed')}, optimiser "
        f"{data.get('optimiser')}); {data.get('violating_trials')} violating. "
        + str(data.get("note", "")))
    rows, attrs = [], []
    for prop, r in data["properties"].items():
        attrs.append({"class": "property", "data-property": str(prop),
                      "data-violated": "true" if r.get("violated") else "false",
                      "data-worst-margin": _margin(r.get("worst_margin"))})
        rows.append([prop, "violated" if r.get("violated") else "not violated",
                     str(r.get("violations")), _margin(r.get("worst_margin")),
                     str(r.get("worst_trial")), _margin(r.get("worst_time")),
                     str(r.get("worst_constraint") or "—"), _margin(r.get("first_time")),
                     str(r.get("first_constraint") or "—")])
    sec.tables.append((["property", "outcome", "violating trials", "worst margin", "worst trial",
                        "at t (s)", "constraint", "first crossing t (s)", "first constraint"],
                       rows, attrs))
    for prop, r in data["properties"].items():
        name = r.get("counterexample")
        if not name:
            continue
        cex = _resolve(name, Path(path))
        if cex is None:
            sec.paragraphs.append(f"{prop}: the counterexample file {Path(name).name} was not "
                                  "found; its trajectory is not drawn.")
            continue
        try:
            from mrverify.falsify.replay import replay

            logger.info("report: replaying the counterexample of %s", prop)
            result = replay(cex)
        except BadInput as exc:
            sec.paragraphs.append(f"{prop}: the counterexample {Path(name).name} could not be "
                                  f"replayed ({exc}).")
            continue
        traj, c = result.trajectory, result.counterexample
        sec.paragraphs.append(f"{prop}: replay {result.verdict}; trajectory "
                              f"{'identical to' if result.reproduced else 'DIFFERENT from'} "
                              "the recorded one.")
        sec.figures.append(figures.trajectory(f"{prop} counterexample (trial {c.trial})",
                                              traj.t, traj.x, tuple(traj.states), c.time,
                                              c.constraint))
    return sec
