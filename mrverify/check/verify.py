"""Check a certificate file against its design, claim by claim (the ``mrverify check`` core).

Order: schema (``mrverify.format``), design hash (file bytes), the design-derived
``data``, the enclosure of A_K, the claim graph, then each claim's evidence in
dependency order. Imports nothing of the generator (see the import test).
"""

from __future__ import annotations

import hashlib
import logging
import time
from dataclasses import dataclass
from pathlib import Path

from mrverify.check._exact import CheckFailure
from mrverify.check.claims import KINDS, check_table, verifier
from mrverify.check.claims._common import remaining_problem
from mrverify.check.claims.caveats import MAX_TRUSTED, missing, required, split
from mrverify.check.claims.derived import closure
from mrverify.check.context import CheckContext
from mrverify.check.design_data import compare, derive, parse_data
from mrverify.check.enclose import contains, enclose
from mrverify.check.graph import check_graph
from mrverify.check.verdict import Verdict
from mrverify.format import CertificateInvalid, read_certificate

__all__ = ["CheckInputError", "ClaimResult", "Report", "check_certificate", "resolve_design"]

logger = logging.getLogger(__name__)

EXIT_PROVED, EXIT_NOT_PROVED, EXIT_REJECTED = 0, 1, 3
CASCADE = "depends on the rejected claim"


class CheckInputError(ValueError):
    """Bad input to the checker (exit 2): unreadable certificate or design file."""


@dataclass(frozen=True)
class ClaimResult:
    """One claim as checked; ``trusted`` is the checker's list of what it takes on trust
    (:mod:`mrverify.check.claims.caveats`), never the certificate's words."""

    id: str
    status: str
    method: str
    verdict: Verdict
    trusted: tuple[str, ...] = ()
    #: the checker's list of what the certified runtime checks before applying each plan
    #: (design ``[runtime] monitor = true``; empty otherwise)
    checked_at_run_time: tuple[str, ...] = ()


@dataclass(frozen=True)
class Report:
    """The outcome of checking one certificate."""

    certificate: str
    design: str | None
    results: tuple[ClaimResult, ...]
    rejected: str | None
    exit_code: int
    seconds: float

    def to_dict(self) -> dict:
        return {
            "certificate": self.certificate, "design": self.design, "exit_code": self.exit_code,
            "rejected": self.rejected, "seconds": round(self.seconds, 6),
            "claims": [{"id": r.id, "status": r.status, "verdict": r.verdict.label,
                        "checker_status": r.verdict.status, "method": r.method,
                        "seconds": round(r.verdict.seconds, 6), "message": r.verdict.message,
                        "trusted": list(r.trusted),
                        "checked_at_run_time": list(r.checked_at_run_time)}
                       for r in self.results],
        }

    def table(self) -> str:
        rows = [("claim", "status", "verdict", "seconds", "method")]
        rows += [(r.id, r.status, r.verdict.label, f"{r.verdict.seconds:.3f}", r.method[:60])
                 for r in self.results]
        widths = [max(len(row[i]) for row in rows) for i in range(4)]
        lines = ["  ".join(c.ljust(w) for c, w in zip(row[:4], widths, strict=True)) + "  " + row[4]
                 for row in rows]
        lines += [f"{r.id}: {r.verdict.message}" for r in self.results]
        trusted = list(dict.fromkeys(t for r in self.results for t in r.trusted))
        if trusted:
            lines.append("taken on trust (not checked):")
            lines += [f"  - {t}" for t in trusted]
        at_run_time = list(dict.fromkeys(t for r in self.results for t in r.checked_at_run_time))
        if at_run_time:
            lines.append("checked at run time by the certified runtime (mrverify.runtime):")
            lines += [f"  - {t}" for t in at_run_time]
        if self.rejected:
            lines.append(f"REJECTED: {self.rejected}")
        lines.append(self.summary())
        return "\n".join(lines)

    def summary(self) -> str:
        if self.exit_code == EXIT_PROVED:
            return "theorem_1: proved, and every claim it rests on verified"
        if self.exit_code == EXIT_REJECTED:
            return f"certificate rejected: {self.rejected}"
        t1 = next((r for r in self.results if r.id == "theorem_1"), None)
        return (f"certificate valid; theorem_1 is {t1.status if t1 else 'absent'}: "
                "not everything it rests on is proved")


def resolve_design(recorded: str, certificate: Path) -> Path:
    """The recorded design path: as is, else against the cwd, else each ancestor of the cert."""
    p = Path(recorded)
    if p.is_absolute() or p.exists():
        return p
    for base in certificate.resolve().parents:
        if (base / p).exists():
            return base / p
    return p


def _reject(cert_path: str, design: str | None, message: str, start: float,
            results: tuple = ()) -> Report:
    return Report(cert_path, design, results, message, EXIT_REJECTED, time.perf_counter() - start)


def check_certificate(path: str | Path, design_path: str | Path | None = None, *, workers: int = 1,
                      dask: str | None = None) -> Report:
    """Verify the certificate at ``path`` (Assumption 2's tree leaves on ``workers`` or ``dask``).

    Raises
    ------
    CheckInputError
        For exit 2: the certificate unreadable, not JSON or another schema version; the
        design file missing or invalid.
    """
    from mrverify.design import DesignError, load_design_bytes
    from mrverify.format import CertificateUnreadable, read_design_file

    start = time.perf_counter()
    cert_path = str(path)
    try:
        cert = read_certificate(path)
    except CertificateUnreadable as exc:
        raise CheckInputError(str(exc)) from None
    except CertificateInvalid as exc:
        return _reject(cert_path, None, f"schema: {exc.path}: {exc.problem}", start)
    dfile = Path(design_path) if design_path is not None else resolve_design(
        cert["design"]["path"], Path(path))
    try:
        raw = read_design_file(dfile)    # a regular file of at most 1 MB (mrverify.format)
    except OSError as exc:
        raise CheckInputError(f"{dfile}: key '<file>': the design file cannot be read: "
                              f"{exc.strerror or exc}") from None
    digest = hashlib.sha256(raw).hexdigest()
    if digest != cert["design"]["sha256"]:
        return _reject(cert_path, str(dfile), f"design: SHA-256 of {dfile} is {digest[:16]}..., "
                       f"the certificate records {cert['design']['sha256'][:16]}... (the design "
                       "changed after certification, or --design names another file)", start)
    try:
        design = load_design_bytes(raw, str(dfile))
    except DesignError as exc:
        raise CheckInputError(str(exc)) from None
    try:
        if design.name != cert["design"]["name"]:
            raise CheckFailure(f"design.name: the certificate says {cert['design']['name']!r}, "
                               f"the design file {design.name!r}")
        data = parse_data(cert["data"])
        compare(derive(design), data)
        enc = enclose(data.A, data.B, data.T, data.reset_T, data.K)
        outside = contains(data.AK_center, data.AK_radius, enc.A_K)
        if outside is not None:
            raise CheckFailure(f"data.A_K: entry {list(outside)} of the checker's enclosure of A_K "
                               "is not inside center ± radius")
        claims, order = check_graph(cert["claims"])
        check_table(claims)
    except CheckFailure as exc:
        return _reject(cert_path, str(dfile), str(exc), start)
    ctx = CheckContext(design=design, data=data, enclosure=enc, claims=claims, workers=workers, dask=dask)
    caveats: dict[str, tuple[str, ...]] = {}
    for cid in order:
        ctx.verdicts[cid] = _verify_one(claims[cid], ctx, caveats)
    results = tuple(ClaimResult(c["id"], c["status"], c["method"], ctx.verdicts[c["id"]],
                                *split(caveats.get(c["id"], ()), design)) for c in cert["claims"])
    bad = [c for c in order if not ctx.verdicts[c].ok]
    if bad:   # name a root cause: a rejected claim none of whose dependencies was rejected
        root = next((c for c in bad if not ctx.verdicts[c].message.startswith(CASCADE)), bad[0])
        return _reject(cert_path, str(dfile), f"claim '{root}': {ctx.verdicts[root].message}",
                       start, results)
    needed = ["theorem_1"] + closure("theorem_1", claims)
    proved = all(claims[c]["status"] == "proved" for c in needed)
    return Report(cert_path, str(dfile), results, None,
                  EXIT_PROVED if proved else EXIT_NOT_PROVED, time.perf_counter() - start)


def _caveats(claim: dict, ctx: CheckContext, known: dict[str, tuple[str, ...]]) -> tuple[str, ...]:
    """The checker's list of what ``claim`` takes on trust (a derived claim: its closure's)."""
    deps = closure(claim["id"], ctx.claims) if KINDS[claim["id"]].derived else ()
    try:
        return required(claim, ctx, deps, known)
    except (CheckFailure, KeyError, TypeError, IndexError, ValueError, ArithmeticError):
        logger.debug("claim %s: caveats not derived", claim["id"], exc_info=True)
        return tuple(dict.fromkeys(t for d in sorted(deps) for t in known.get(d, ())))


def _verify_one(claim: dict, ctx: CheckContext, known: dict[str, tuple[str, ...]]) -> Verdict:
    stated = claim["trusted"]
    known[claim["id"]] = _caveats(claim, ctx, known)
    if len(stated) > MAX_TRUSTED:
        return Verdict(False, "inconclusive", f"trusted: {len(stated)} items, more than the "
                       f"{MAX_TRUSTED} a claim may list")
    try:
        remaining_problem(claim)
    except CheckFailure as exc:
        exc.claim = claim["id"]
        return Verdict(False, "inconclusive", str(exc))
    for dep in claim["depends_on"]:
        if not ctx.verdicts[dep].ok:
            return Verdict(False, "inconclusive", f"{CASCADE} '{dep}'")
        if claim["status"] == "proved" and ctx.claims[dep]["status"] != "proved":
            return Verdict(False, "inconclusive", f"stated 'proved' but depends on '{dep}', "
                           f"which is {ctx.claims[dep]['status']}")
    try:
        verdict = verifier(claim["id"])(claim, ctx)
    except (CheckFailure, KeyError, TypeError, IndexError, ValueError, ArithmeticError) as exc:
        if isinstance(exc, CheckFailure):
            exc.claim = claim["id"]
        logger.debug("claim %s: malformed evidence", claim["id"], exc_info=True)
        return Verdict(False, "inconclusive", f"malformed evidence ({type(exc).__name__}: "
                       f"{str(exc)[:80]})")
    if not verdict.ok:
        return verdict
    need, at_run_time = split(known[claim["id"]], ctx.design)
    given = claim.get("checked_at_run_time", [])
    if sorted(set(given)) != sorted(at_run_time) or len(given) != len(set(given)):
        extra = [t for t in given if t not in at_run_time]
        return Verdict(False, "inconclusive", "checked_at_run_time: "
                       + (f"lists {extra[0]!r}, which the checker does not derive" if extra else
                          f"omits {next(t for t in at_run_time if t not in given)!r}" if
                          set(at_run_time) - set(given) else "lists an item twice")
                       + " (the checker's list of what the certified runtime checks, from the "
                         "design's [runtime] table)", verdict.seconds)
    lost = missing(stated, need)
    if lost:
        return Verdict(False, "inconclusive", f"trusted: omits {lost[0]!r}"
                       + (f" and {len(lost) - 1} more" if len(lost) > 1 else "")
                       + " (the checker's list of what this claim takes on trust)",
                       verdict.seconds)
    return verdict
