"""The shipped certificates the runtime tests use (found by reading them, not by a list)."""

from __future__ import annotations

import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
FLOOR_CERT = ROOT / "certificates" / "scalar-floor.json"
FLOOR_DESIGN = ROOT / "examples" / "scalar" / "scalar-floor.toml"


def proved_certificates() -> list[tuple[Path, Path]]:
    """(certificate, design) of every shipped certificate whose theorem_1 is proved."""
    out = []
    for path in sorted((ROOT / "certificates").glob("*.json")):
        cert = json.loads(path.read_text())
        claims = {c["id"]: c["status"] for c in cert.get("claims", [])}
        if claims.get("theorem_1") == "proved":
            out.append((path, ROOT / cert["design"]["path"]))
    return out


def certificates_with_terminal_set() -> list[tuple[Path, Path]]:
    """(certificate, design) of every shipped certificate with a proved tube and a terminal set
    (whatever its theorem_1: the data the runtime reads are there)."""
    out = []
    for path in sorted((ROOT / "certificates").glob("*.json")):
        cert = json.loads(path.read_text())
        claims = {c["id"]: c["status"] for c in cert.get("claims", [])}
        if claims.get("tube") == "proved" and cert["data"].get("X_F") is not None:
            out.append((path, ROOT / cert["design"]["path"]))
    return out
