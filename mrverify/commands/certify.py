"""``mrverify certify DESIGN [-o CERT] [--workers W]``: write the certificate of a design.

Exit 0 when ``theorem_1`` is proved, 1 otherwise, 2 on bad input (nothing written).
One progress line per claim on stderr (the ``mrverify`` logger); the table of claims on
stdout. The file is validated against the schema and written atomically
(:func:`mrverify.format.write_certificate`).
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

logger = logging.getLogger(__name__)

__all__ = ["add_parser", "claims_table", "default_output", "run_certify"]


def add_parser(sub: argparse._SubParsersAction, positive_int) -> None:
    """The ``certify`` subparser (called by :func:`mrverify.cli.build_parser`)."""
    c = sub.add_parser("certify", help="write a certificate of every claim Theorem 1 rests on",
                       description="Compute everything Theorem 1 needs and write a certificate "
                                   "(mrverify-certificate/1) that `mrverify check` re-verifies. "
                                   "Exit 0 when theorem_1 is proved, 1 otherwise, 2 on bad input.")
    c.add_argument("design", help="design file (TOML)")
    c.add_argument("-o", "--output", metavar="CERT",
                   help="certificate file (default: certificates/<design name>.json)")
    c.add_argument("--workers", type=positive_int, default=1, metavar="W",
                   help="processes for the independent claims (default 1; the certificate is "
                        "the same for any W)")


def default_output(name: str) -> Path:
    """``certificates/<design name>.json`` in the working directory."""
    return Path("certificates") / f"{name}.json"


def claims_table(cert: dict) -> str:
    """A plain-text table: claim, status, seconds, and what is left for an inconclusive one."""
    rows = [("claim", "status", "seconds", "note")]
    for c in cert["claims"]:
        note = c.get("remaining") or ""
        if c["status"] == "failed":
            note = c["method"]
        rows.append((c["id"], c["status"], f"{c['seconds']:.2f}", note))
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    lines = []
    for r in rows:
        note = r[3] if len(r[3]) <= 100 else r[3][:97] + "..."
        lines.append(f"{r[0]:<{w0}}  {r[1]:<{w1}}  {r[2]:>7}  {note}".rstrip())
    return "\n".join(lines)


def run_certify(args: argparse.Namespace) -> int:
    from mrverify.certify import CLAIM_IDS, certify
    from mrverify.commands._outputs import check_output_file
    from mrverify.design import load_design
    from mrverify.format import write_certificate

    check_output_file(args.output, "-o")
    design = load_design(args.design)
    out = Path(args.output) if args.output else default_output(design.name)
    check_output_file(out, "-o")
    seen: list[str] = []

    def progress(claim: dict) -> None:
        seen.append(claim["id"])
        logger.info("[%2d/%d] %s: %s (%.2f s)", len(seen), len(CLAIM_IDS), claim["id"],
                    claim["status"], claim["seconds"])

    logger.info("certifying %s (%s)", design.name, args.design)
    cert = certify(design, workers=args.workers, progress=progress, design_path=args.design)
    write_certificate(out, cert)
    sys.stdout.write(claims_table(cert) + "\n")
    t1 = next(c for c in cert["claims"] if c["id"] == "theorem_1")
    sys.stdout.write(f"certificate written to {out}; theorem_1: {t1['status']}\n")
    return 0 if t1["status"] == "proved" else 1
