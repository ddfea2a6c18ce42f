"""``mrverify report CERT``: write a self-contained HTML report of a certificate.

The verdicts are those of the independent checker, run on the certificate when
the report is written. Exit codes: 0 the report was written (whatever the
verdicts; a rejected certificate's report says "rejected" first); 2 bad input
(a missing or unreadable certificate, design or falsification report, or an
output path that cannot be written), with a message naming the file and no
output file written.
"""

from __future__ import annotations

import logging

logger = logging.getLogger(__name__)

DESCRIPTION = (
    "Write one self-contained HTML file (inline CSS and images, no script, nothing fetched "
    "when opened) about a certificate: the verdicts of theorem_1 and theorem_1_sampled_data "
    "and of every claim, from the independent checker run now; the claim graph; the sets, "
    "the tightened sets per step and the tube; Assumption 2's bisection tree, SOS proof and "
    "witnesses; with --falsification, the worst margins and the counterexamples. A certificate "
    "the checker rejects gives a report that says so first and shows no claim's status. "
    "Exit 0: written; 2: bad input (nothing written).")


def add_parser(sub) -> None:
    """The ``report`` subcommand's arguments."""
    r = sub.add_parser("report", help="write an HTML report of a certificate (verdicts from the "
                       "checker)", description=DESCRIPTION)
    r.add_argument("certificate", help="certificate file (JSON)")
    r.add_argument("-o", "--output", default="report.html", metavar="FILE.html",
                   help="where to write the report, atomically (default: report.html)")
    r.add_argument("--design", metavar="DESIGN",
                   help="the design file (default: the path the certificate records); its "
                        "SHA-256 must match the certificate's")
    r.add_argument("--falsification", metavar="REPORT.json",
                   help="a falsification report (check --falsify N --falsify-json FILE) to "
                        "include: worst margins and the counterexamples' trajectories")


def run_report(args) -> int:
    from mrverify.commands._outputs import check_output_file
    from mrverify.report import write_report

    check_output_file(args.output, "-o")
    write_report(args.certificate, args.output, args.design, args.falsification)
    return 0
