"""``mrverify report``: a self-contained HTML page a person reads about one certificate.

The verdicts are the independent checker's (:func:`mrverify.check.check_certificate`),
computed when the report is written; the figures (matplotlib, embedded as PNG)
draw the certificate's own data: the claim graph, the sets and the tube, the
evidence of Assumption 2, and, with a falsification report, the worst margins and
the counterexamples. A rejected certificate's page says "rejected" first and shows
no status of any claim.

Modules: :mod:`~mrverify.report.build` (the checker, the page),
:mod:`~mrverify.report.sections` (what is drawn), :mod:`~mrverify.report.figures`,
:mod:`~mrverify.report.geometry` (2-D projections), :mod:`~mrverify.report.html`,
:mod:`~mrverify.report.falsification`, :mod:`~mrverify.report.rationals`.
"""

from mrverify.report.build import build_report, claim_verdict, write_report
from mrverify.report.errors import ReportInputError

__all__ = ["ReportInputError", "build_report", "claim_verdict", "write_report"]
