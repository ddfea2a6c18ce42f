"""``mrverify demo``: the embedded Segway design (paper, Example 1) end to end."""

from __future__ import annotations

import logging
import sys
from pathlib import Path

from mrverify.commands._outputs import check_output_dir
from mrverify.design import load_embedded
from mrverify.errors import ClaimStatus
from mrverify.io import atomic_write_text, json_text

logger = logging.getLogger(__name__)


def run_demo(args) -> int:
    from mrverify.commands._engine import resolve_engine, with_engine_note
    from mrverify.commands.sets import sets_json, sets_table
    from mrverify.commands.simulate import summarise
    from mrverify.plots import design_figures
    from mrverify.studies import run_one
    from mrverify.tube.sets_for_design import compute_sets

    out = Path(args.out)
    check_output_dir(out, "--out")
    design = load_embedded()
    logger.info("demo: embedded design %s (%s)", design.name, design.description)
    ds = compute_sets(design)
    atomic_write_text(out / "sets.json", json_text(sets_json(ds), indent=1))
    sys.stdout.write(sets_table(ds) + "\n")
    cert_files, cert_text = _certify_and_check(design, out)
    sys.stdout.write(cert_text)

    runs, texts, all_ok = {}, [], True
    for controller in ("proposed", "linear-mpc"):
        engine, note = resolve_engine(getattr(args, "engine", "auto"), design, controller)
        traj, label = run_one(design, controller, duration=args.duration, engine=engine)
        traj = with_engine_note(traj, note)
        text, ok = summarise(traj, design, label)
        texts.append(text)
        all_ok &= ok if controller == "proposed" else True
        traj.to_csv(out / f"trajectory_{controller}.csv", design)
        runs[label] = traj
    sys.stdout.write("\n".join(texts) + "\n")
    figures = design_figures(runs, design, out, stem=design.name)
    files = [out / "sets.json", *cert_files,
             *(out / f"trajectory_{c}.csv" for c in ("proposed", "linear-mpc")), *figures]
    sys.stdout.write("\nfiles written:\n" + "".join(f"  {p}\n" for p in files))
    sys.stdout.write("note: the closed-loop runs are evidence, not a proof; what is proved is what "
                     "the certificate says and `mrverify check` verified (above).\n")
    return 0 if all_ok else 1


def _certify_and_check(design, out: Path) -> tuple[list, str]:
    """Certify the embedded design, check the certificate, and say what was and was not proved."""
    from importlib import resources

    from mrverify.certify import certify
    from mrverify.check.verify import check_certificate
    from mrverify.design import EMBEDDED_DEFAULT
    from mrverify.format import write_certificate

    design_file = out / f"{design.name}.toml"
    raw = resources.files("mrverify.data").joinpath(f"{EMBEDDED_DEFAULT}.toml").read_bytes()
    atomic_write_text(design_file, raw.decode("utf-8"))
    cert_file = out / "certificate.json"
    cert = certify(design, design_path=str(design_file))
    write_certificate(cert_file, cert)
    report = check_certificate(cert_file, design_file)
    proved = [c["id"] for c in cert["claims"] if c["status"] == ClaimStatus.PROVED]
    lines = [f"\ncertificate {cert_file}: mrverify check exit {report.exit_code}"
             + (f" (REJECTED: {report.rejected})" if report.rejected else " (every claim verified)"),
             "proved: " + ", ".join(proved)]
    for c in cert["claims"]:
        if c["status"] != ClaimStatus.PROVED:
            why = c["remaining"] if c["status"] == ClaimStatus.INCONCLUSIVE else c["method"]
            lines.append(f"not proved: {c['id']} ({c['status']}): {why}")
    return [design_file, cert_file], "\n".join(lines) + "\n"
