"""``mrverify certify DESIGN [-o CERT] [--workers W] [--dask ADDRESS] [--envelope [--envelope-scale WHAT]]``.

Writes the certificate of a design.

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

from mrverify.errors import ClaimStatus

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
                   help="processes for the independent claims and for Assumption 2's branch and "
                        "bound (default 1; the certificate is the same for any W when the box "
                        "budget, not the time budget, binds)")
    c.add_argument("--dask", metavar="ADDRESS", default=None,
                   help="run Assumption 2's branch and bound on a Dask cluster (a scheduler "
                        "address, or local[:N]); needs the 'dask' extra")
    c.add_argument("--envelope", action="store_true",
                   help="also the claim assumption_2_envelope: the largest scaling s of D and V "
                        "(towards their points nearest 0) with Assumption 2 proved, by bisection")
    c.add_argument("--envelope-scale", metavar="WHAT", default=None,
                   help="with --envelope, what is scaled: all (every x and v variable of the "
                        "condition, default), V, D, or names such as x_theta,v_w")
    c.add_argument("--envelope-seconds", metavar="S", type=float, default=None,
                   help="with --envelope, seconds per bisection step (default 20; 1,000 "
                        "branch-and-bound boxes a second; 3 S in all)")


def default_output(name: str) -> Path:
    """``certificates/<design name>.json`` in the working directory."""
    return Path("certificates") / f"{name}.json"


def claims_table(cert: dict) -> str:
    """A plain-text table: claim, status, seconds, and what is left for an inconclusive one."""
    rows = [("claim", "status", "seconds", "note")]
    for c in cert["claims"]:
        note = c.get("remaining") or ""
        if c["status"] == ClaimStatus.FAILED:
            note = c["method"]
        rows.append((c["id"], c["status"], f"{c['seconds']:.2f}", note))
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    lines = []
    for r in rows:
        note = r[3] if len(r[3]) <= 100 else r[3][:97] + "..."
        lines.append(f"{r[0]:<{w0}}  {r[1]:<{w1}}  {r[2]:>7}  {note}".rstrip())
    return "\n".join(lines)


def _check_dask(address: str) -> None:
    """Bad input (exit 2) before any work: Dask not installed, or a malformed local:N."""
    from mrverify.errors import UnsupportedDesign
    from mrverify.parallel import dask_installed

    if not dask_installed():
        raise UnsupportedDesign("--dask", "Dask's distributed scheduler installed (pip install mrverify[dask])")
    if address.startswith("local") and address != "local":
        n = address[len("local:"):] if address.startswith("local:") else ""
        if not n.isdigit() or int(n) < 1:
            raise UnsupportedDesign("--dask", f"'local:N' with N a positive integer; got {address[:40]!r}")


def _check_scale(design, scale: str) -> None:
    """``--envelope-scale`` names variables of the design's condition (exit 2 otherwise)."""
    from mrverify.certify.assumption2.condition import derive_condition
    from mrverify.certify.assumption2.envelope_claim import resolve_scaled
    from mrverify.errors import UnsupportedDesign

    try:
        cond = derive_condition(design)
    except UnsupportedDesign:
        return                      # the claim is then inconclusive, saying why
    resolve_scaled(cond, scale)


def run_certify(args: argparse.Namespace) -> int:
    from mrverify.certify import CLAIM_IDS, certify
    from mrverify.commands._outputs import check_output_file
    from mrverify.design import load_design
    from mrverify.errors import UsageError
    from mrverify.format import write_certificate

    check_output_file(args.output, "-o")
    for option, value in (("--envelope-scale", args.envelope_scale), ("--envelope-seconds", args.envelope_seconds)):
        if value is not None and not args.envelope:
            raise UsageError(f"{option}: only with --envelope")
    seconds = 20.0 if args.envelope_seconds is None else args.envelope_seconds
    if not 0 < seconds < float("inf"):
        raise UsageError(f"--envelope-seconds: expected a positive number of seconds, got {seconds}")
    if args.dask is not None:
        _check_dask(args.dask)
    design = load_design(args.design)
    out = Path(args.output) if args.output else default_output(design.name)
    check_output_file(out, "-o")
    scale = args.envelope_scale or "all"
    if args.envelope:
        _check_scale(design, scale)
    seen: list[str] = []
    total = len(CLAIM_IDS) + (1 if args.envelope else 0)

    def progress(claim: dict) -> None:
        seen.append(claim["id"])
        logger.info("[%2d/%d] %s: %s (%.2f s)", len(seen), total, claim["id"],
                    claim["status"], claim["seconds"])

    logger.info("certifying %s (%s)", design.name, args.design)
    cert = certify(design, workers=args.workers, progress=progress, design_path=args.design,
                   envelope=args.envelope, envelope_scale=scale, envelope_seconds=seconds, dask=args.dask)
    write_certificate(out, cert)
    sys.stdout.write(claims_table(cert) + "\n")
    env = next((c for c in cert["claims"] if c["id"] == "assumption_2_envelope"), None)
    if env is not None:
        sys.stdout.write(f"envelope: {env['status']}: {env['statement']['words']}\n")
    t1 = next(c for c in cert["claims"] if c["id"] == "theorem_1")
    sys.stdout.write(f"certificate written to {out}; theorem_1: {t1['status']}\n")
    return 0 if t1["status"] == ClaimStatus.PROVED else 1
