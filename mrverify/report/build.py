"""Build the report of one certificate: run the checker, then draw what it verified.

The verdicts come from :func:`mrverify.check.check_certificate`, the entry point
``mrverify check`` uses, run when the report is written; the report never
re-implements a verification. A certificate the checker rejects gets a page that
says so in its title and first heading, with the checker's message, and shows no
status of any claim and none of its sets or evidence (a rejected certificate
establishes nothing).
"""

from __future__ import annotations

import logging
import time
from html import escape
from pathlib import Path

from mrverify.check import CheckInputError, Report, check_certificate
from mrverify.io import atomic_write_text
from mrverify.report import figures, html
from mrverify.report.errors import ReportInputError
from mrverify.report.sections import Section, assumption2_sections, set_sections

__all__ = ["build_report", "write_report", "claim_verdict"]

logger = logging.getLogger(__name__)


def claim_verdict(report: Report, result) -> str:
    """What the report says of one claim: the checker's agreed status, or for a rejected
    certificate ``rejected`` (the checker rejected this claim) or ``withheld``."""
    if report.rejected is None:
        return result.verdict.status
    return "withheld" if result.verdict.ok else "rejected"


def _shown_path(p: str) -> str:
    """A path as shown: relative paths as given, absolute ones by their name only."""
    return Path(p).name if Path(p).is_absolute() else p


def _trusted(report: Report) -> list[str]:
    """The union of what the checker says the claims take on trust, in order."""
    return list(dict.fromkeys(t for r in report.results for t in r.trusted))


def _claim_rows(report: Report) -> str:
    rows = []
    number = {t: i + 1 for i, t in enumerate(_trusted(report))}
    for r in report.results:
        v = claim_verdict(report, r)
        trusted = ", ".join(f'<a href="#trusted-{number[t]}" title="{escape(t)}">'
                            f"T{number[t]}</a>" for t in sorted(r.trusted, key=number.get))
        rows.append(
            f'<tr class="claim" data-claim="{escape(r.id)}" data-verdict="{v}" '
            f'data-stated="{escape(r.status)}"><td>{escape(r.id)}</td>'
            f'<td class="{html.CLASS[v]} verdict">{v}</td><td>{escape(r.status)}</td>'
            f"<td>{r.verdict.seconds:.3f}</td><td>{escape(r.method)}</td>"
            f"<td>{escape(r.verdict.message)}</td>"
            f"<td>{trusted or '—'}</td></tr>")
    head = "".join(f"<th>{h}</th>" for h in ("claim", "verdict (checker)", "stated", "checker s",
                                             "method", "checker's message", "taken on trust"))
    return (f'<table class="claims"><thead><tr>{head}</tr></thead>'
            f"<tbody>{''.join(rows)}</tbody></table>")


def _rejected_page(report: Report, cert_path: str) -> str:
    rows = []
    for r in report.results:
        v = claim_verdict(report, r)
        msg = r.verdict.message if v == "rejected" else ""
        rows.append(f'<tr class="claim" data-claim="{escape(r.id)}" data-verdict="{v}">'
                    f'<td>{escape(r.id)}</td><td class="{html.CLASS[v]} verdict">{v}</td>'
                    "<td>" + (f'<q class="checker">{escape(msg)}</q>' if msg else "")
                    + "</td></tr>")
    body = ['<section id="claims"><h2>Claims</h2><p class="note">A rejected certificate '
            "establishes nothing: no status it states is shown, and its sets and evidence are "
            "not drawn. A claim marked withheld passed the checker on its own; one marked "
            "rejected did not.</p>"]
    if rows:
        body.append('<table class="claims"><thead><tr><th>claim</th><th>checker</th>'
                    f"<th>checker's message</th></tr></thead><tbody>{''.join(rows)}</tbody>"
                    "</table>")
    else:
        body.append("<p>The checker stopped before the claims (the certificate as a whole did "
                    "not pass).</p>")
    body.append("</section>")
    name = Path(cert_path).name
    lead = ('<p>The independent checker rejected this certificate: <q class="checker">'
            f"{escape(report.rejected)}</q></p><p>Checked in {report.seconds:.2f} s when this "
            "report was written.</p>")
    return html.page(f"Rejected certificate: {name}", "v-rej", f"Certificate rejected: {name}",
                     [], body, {"outcome": "rejected", "exit-code": str(report.exit_code)},
                     lead_html=lead)


def _graph(report: Report, cert: dict) -> figures.Figure:
    deps = {c["id"]: c["depends_on"] for c in cert["claims"]}
    nodes = [{"id": r.id, "verdict": claim_verdict(report, r), "method": r.method,
              "seconds": r.verdict.seconds, "caveats": len(r.trusted)} for r in report.results]
    edges = [(d, r.id) for r in report.results for d in deps.get(r.id, []) if d in deps]
    return figures.claim_graph(nodes, edges)


def _accepted_page(report: Report, cert_path: str, cert: dict, extra: list[Section]) -> str:
    by_id = {r.id: r for r in report.results}
    verdicts = {cid: claim_verdict(report, by_id[cid]) for cid in
                ("theorem_1", "theorem_1_sampled_data") if cid in by_id}
    t1 = verdicts.get("theorem_1", "inconclusive")
    design = cert["design"]
    theorems = "".join(
        f'<tr class="theorem" data-claim="{cid}" data-verdict="{v}"><td>{cid}</td>'
        f'<td class="{html.CLASS[v]} verdict">{v}</td><td>{escape(by_id[cid].verdict.message)}'
        "</td></tr>" for cid, v in verdicts.items())
    body = [f'<section id="theorems"><h2>Theorems</h2><table class="theorems"><thead><tr>'
            f"<th>claim</th><th>verdict (checker)</th><th>checker's message</th></tr></thead>"
            f"<tbody>{theorems}</tbody></table></section>"]
    body.append(f'<section id="claims"><h2>Claims</h2>{_claim_rows(report)}</section>')
    logger.info("report: drawing the claim graph")
    body.append('<section id="graph"><h2>Claim graph</h2>'
                f"{html.figure(_graph(report, cert))}</section>")
    logger.info("report: drawing the sets")
    for s in set_sections(cert):
        body.append(html.section(s))
    logger.info("report: drawing Assumption 2")
    for s in assumption2_sections(cert):
        body.append(html.section(s))
    for s in extra:
        body.append(html.section(s))
    trusted = _trusted(report)
    body.append('<section id="trusted"><h2>Taken on trust</h2><p class="note">What the checker '
                "says the claims take on trust (it cannot check these); the claims table "
                "refers to them as T1, T2, ...</p>"
                + ("<ol>" + "".join(f'<li id="trusted-{i + 1}">{escape(t)}</li>'
                                    for i, t in enumerate(trusted)) + "</ol>"
                   if trusted else "<p>Nothing.</p>") + "</section>")
    lead = [" · ".join(f"{cid}: {v}" for cid, v in verdicts.items()),
            f"Certificate {Path(cert_path).name} of design {design['name']} "
            f"({_shown_path(design['path'])}, SHA-256 {design['sha256'][:16]}...), written by "
            f"{cert['tool']['name']} {cert['tool']['version']} on {cert['created']}; "
            f"checked by the independent checker in {report.seconds:.2f} s when this report "
            "was written."]
    return html.page(f"{design['name']}: theorem_1 {t1}", html.CLASS[t1], report.summary(), lead,
                     body, {"outcome": t1, "exit-code": str(report.exit_code)})


def build_report(certificate: str | Path, design: str | Path | None = None,
                 falsification: str | Path | None = None, *, workers: int = 1) -> tuple[str, Report]:
    """The report's HTML text and the checker's :class:`~mrverify.check.Report`.

    Raises
    ------
    ReportInputError
        Bad input (exit 2): the certificate, the design or the falsification report
        missing, unreadable or malformed.
    """
    from mrverify.format import read_certificate

    start = time.perf_counter()
    logger.info("report: checking %s", Path(certificate).name)
    try:
        report = check_certificate(certificate, design, workers=workers)
    except CheckInputError as exc:
        raise ReportInputError(str(exc)) from None
    if report.rejected is not None:
        if falsification is not None:       # still bad input when malformed
            from mrverify.report.falsification import read_falsification

            read_falsification(falsification, None)
        text = _rejected_page(report, str(certificate))
    else:
        cert = read_certificate(certificate)
        extra = []
        if falsification is not None:
            from mrverify.report.falsification import falsification_section, read_falsification

            data = read_falsification(falsification, cert["design"]["sha256"])
            extra.append(falsification_section(data, falsification))
        text = _accepted_page(report, str(certificate), cert, extra)
    logger.info("report: built in %.1f s", time.perf_counter() - start)
    return text, report


def write_report(certificate: str | Path, output: str | Path, design: str | Path | None = None,
                 falsification: str | Path | None = None, *, workers: int = 1) -> Report:
    """Build the report and write it to ``output`` atomically (nothing is written on error)."""
    text, report = build_report(certificate, design, falsification, workers=workers)
    atomic_write_text(output, text)
    logger.info("wrote %s", output)
    return report
