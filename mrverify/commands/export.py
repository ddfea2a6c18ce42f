"""``mrverify export CERT -o DIR``: write a verified certificate's controller as code.

Exit codes: 0 written; 2 bad input: the certificate is unreadable, the checker does not verify
it, its ``theorem_1`` is not proved, its design changed or has more than one input, or ``DIR``
cannot be (re)placed; the message names the file and nothing is written. The work is done by
:func:`mrverify.export.export_certificate`.
"""

from __future__ import annotations

import logging
import sys

logger = logging.getLogger(__name__)

DESCRIPTION = (
    "Write the controller a certificate describes as code for deployment, after the "
    "independent checker has verified the certificate with theorem_1 proved: the certified "
    "data (hex float literals, with the certificate's and the design's SHA-256), the plan "
    "monitor (interval arithmetic with outward rounding over the certified constraints), "
    "the certified shifted-plan fallback and the one-input closed-form CLF-CBF QP. "
    "--lang c: a C99 library (mrverify_cert.h, mrverify_cert.c) using libc and libm only; "
    "--lang python: one module (mrverify_cert.py) using numpy only. DIR is written "
    "atomically. Exit 0: written; 2: bad input or a certificate not verified with theorem_1 "
    "proved (nothing written).")


def add_parser(sub) -> None:
    """The ``export`` subcommand's arguments."""
    e = sub.add_parser("export", help="write a verified certificate's monitor, fallback and low "
                       "level as C99 or Python code", description=DESCRIPTION)
    e.add_argument("certificate", help="certificate file (JSON)")
    e.add_argument("-o", "--output", required=True, metavar="DIR",
                   help="directory to write (new, empty, or an earlier export, which is replaced "
                        "as a whole)")
    e.add_argument("--lang", choices=("c", "python"), default="c",
                   help="c: C99 library (default); python: one numpy-only module")
    e.add_argument("--design", metavar="DESIGN",
                   help="the design file (default: the path the certificate records); its "
                        "SHA-256 must match the certificate's")


def run_export(args) -> int:
    from mrverify.commands._outputs import check_output_dir
    from mrverify.export import check_export_dir, export_certificate

    check_output_dir(args.output, "-o")      # the checks every command's outputs get
    check_export_dir(args.output)            # and the export's own: new, empty or an old export
    result = export_certificate(args.certificate, args.output, lang=args.lang,
                                design=getattr(args, "design", None))
    sys.stdout.write(f"wrote {', '.join(str(p) for p in result.files)} ({result.rows} monitor "
                     f"rows; certificate SHA-256 {result.certificate_sha256})\n")
    return 0
