"""``mrverify repair DESIGN -o REPAIRED.toml [--certificate CERT]``: repair the error set.

Where Assumption 2 fails at rest, the error ellipsoid is replaced by the solution of the
Finsler LMI (:mod:`mrverify.certify.assumption2.repair`): the repaired design file is
written (atomically), then certified like any design, and its certificate written next to
it (``REPAIRED.json`` by default). The LMI only proposes; the certificate decides. Exit 0
when the repaired design's ``assumption_2`` is proved, 1 otherwise, 2 on bad input
(nothing written).
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from mrverify.errors import ClaimStatus

logger = logging.getLogger(__name__)

__all__ = ["add_parser", "run_repair"]


def add_parser(sub: argparse._SubParsersAction) -> None:
    """The ``repair`` subparser (called by :func:`mrverify.cli.build_parser`)."""
    r = sub.add_parser("repair", help="repair the error set where Assumption 2 fails, with a certificate",
                       description="Replace S_e by the Finsler-LMI ellipsoid (inside the old bounding "
                                   "box, decay margin lam), write the repaired design and its "
                                   "certificate. Exit 0 when its assumption_2 is proved, 1 otherwise.")
    r.add_argument("design", help="design file (TOML) with an ellipsoidal S_e")
    r.add_argument("-o", "--output", required=True, metavar="REPAIRED.toml", help="repaired design file")
    r.add_argument("--certificate", metavar="CERT", help="certificate file (default: REPAIRED.json)")


def run_repair(args: argparse.Namespace) -> int:
    from mrverify.certify import certify
    from mrverify.certify.assumption2.envelope import linear_margin
    from mrverify.certify.assumption2.repair import repair_error_set, repaired_toml
    from mrverify.commands._outputs import check_output_file
    from mrverify.design import load_design
    from mrverify.format import write_certificate
    from mrverify.io import atomic_write_text

    out = Path(args.output)
    cert_path = Path(args.certificate) if args.certificate else out.with_suffix(".json")
    check_output_file(out, "-o")
    check_output_file(cert_path, "--certificate")
    design = load_design(args.design)
    Q = repair_error_set(design)
    text = repaired_toml(Path(args.design).read_text(encoding="utf-8"), Q, name=f"{design.name}-repaired")
    atomic_write_text(out, text)
    repaired = load_design(out)
    cert = certify(repaired, design_path=str(out))
    write_certificate(cert_path, cert)
    a2 = next(c for c in cert["claims"] if c["id"] == "assumption_2")
    sys.stdout.write(
        f"repaired Q_e = {[[float(x) for x in row] for row in Q]}\n"
        f"max e'(Q_e A + A'Q_e) e / e'Q_e e on B'Q_e e = 0: {linear_margin(design):.4g} -> "
        f"{linear_margin(repaired):.4g}\n"
        f"repaired design written to {out}; certificate to {cert_path}; assumption_2: {a2['status']}\n")
    return 0 if a2["status"] == ClaimStatus.PROVED else 1
