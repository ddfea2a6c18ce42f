"""Regenerate the emitted certificates: ``python -m mrverify.certify.regenerate``.

Run from the repository root. Certifies every example design listed in
:data:`DESIGNS` and writes ``certificates/<design name>.json`` (validated, atomic), with
the design path recorded relative to the repository root so that ``mrverify check``
finds it from anywhere in the tree. Prints one line per design.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

DESIGNS = (
    "examples/segway/example1.toml",
    "examples/segway/example2.toml",
    "examples/segway/published-code/example1.toml",
    "examples/segway/published-code/example2.toml",
    "examples/scalar/scalar.toml",
    "examples/scalar/scalar-unstable.toml",
    "examples/scalar/scalar-infeasible-start.toml",
    "examples/scalar/scalar-expression-error-set.toml",
    "examples/double-integrator/double-integrator.toml",
    "examples/double-integrator/double-integrator-no-position-feedback.toml",
    "examples/double-integrator/double-integrator-outside-start.toml",
)


def certificate_path(root: Path, name: str) -> Path:
    return root / "certificates" / f"{name}.json"


def main(argv: list[str] | None = None) -> int:
    from mrverify.certify import certify
    from mrverify.design import load_design
    from mrverify.format import write_certificate

    p = argparse.ArgumentParser(prog="python -m mrverify.certify.regenerate",
                                description="Regenerate certificates/*.json of the example designs.")
    p.add_argument("--root", default=".", help="repository root (default: the working directory)")
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("designs", nargs="*", help="a subset of the example designs (paths)")
    args = p.parse_args(argv)
    root = Path(args.root)
    for rel in args.designs or DESIGNS:
        design = load_design(root / rel)
        cert = certify(design, workers=args.workers, design_path=rel)
        out = certificate_path(root, design.name)
        write_certificate(out, cert)
        status = {c["id"]: c["status"] for c in cert["claims"]}
        sys.stdout.write(f"{out}: theorem_1 {status['theorem_1']}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
