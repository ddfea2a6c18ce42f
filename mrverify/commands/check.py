"""``mrverify check CERT``: re-verify a certificate with the independent checker.

Exit codes (docs/cli.md): 0 every claim ``theorem_1`` rests on is proved and
verified; 1 the certificate is valid but not everything is proved; 2 bad input
(missing file, not JSON, another schema version, unreadable design); 3 rejected.
``--simulate`` adds one closed-loop run of the design's scenario with the
Property 1-4 monitors. That run is evidence, not proof: it is reported
separately and never changes the checker's verdict (a violation makes the
exit code 1 when the certificate would otherwise give 0). The checker package
itself never imports the simulator; this command does.

The run (``--simulate``) and the campaign (``--falsify``) attack what would be deployed: the
certified runtime (:mod:`mrverify.runtime`: the controller built from the certificate's exact
data, every plan checked by the plan monitor) whenever it can be built, i.e. when the checker
verifies the certificate and ``theorem_1`` is proved. Otherwise (exit 1 of the checker) the
output says that the runtime could not be built and why, and the controller built from the
design file runs, as it always has; ``--controller linear-mpc`` always runs the baseline.

``--workers W`` and ``--dask ADDRESS|local[:N]`` serve both the checker (the leaves of
Assumption 2's bisection trees are re-evaluated there, with the same verdicts) and
``--falsify``'s trials. An unusable ``--dask`` is bad input before any work.
"""

from __future__ import annotations

import logging
import sys

from mrverify.check import CheckInputError, check_certificate
from mrverify.errors import UsageError
from mrverify.io import atomic_write_text, json_float, json_text

logger = logging.getLogger(__name__)


def _simulate(design_file: str, engine: str = "auto") -> tuple[dict, str]:
    from mrverify.commands._engine import resolve_engine, with_engine_note
    from mrverify.commands.simulate import summarise
    from mrverify.design import load_design
    from mrverify.loop.properties import monitor_properties
    from mrverify.studies import run_one

    design = load_design(design_file)
    used, note = resolve_engine(engine, design, "proposed")
    traj, label = run_one(design, "proposed", engine=used)
    traj = with_engine_note(traj, note)
    text, ok = summarise(traj, design, label)
    props = monitor_properties(traj, design)
    return ({"controller": "proposed", "passed": bool(ok), "note": "evidence, not proof",
             "properties": {k: {"passed": bool(r.passed), "worst_margin": json_float(r.worst_margin)}
                            for k, r in props.items()}}, text)


def _simulate_certified(runtime, engine: str = "auto") -> tuple[dict, str]:
    """``_simulate``'s run with the certified runtime, its monitor's counts in both outputs."""
    from mrverify.commands.simulate import summarise
    from mrverify.loop.properties import monitor_properties
    from mrverify.runtime import monitor_counts

    traj = runtime.simulate(engine=engine)
    text, ok = summarise(traj, runtime.design, runtime.label)
    counts = monitor_counts(traj)
    props = monitor_properties(traj, runtime.design)
    return ({"controller": "certified", "passed": bool(ok), "note": "evidence, not proof",
             "monitor": {"checked": counts.checked, "refused": counts.refused,
                         "refusals": list(counts.notes)},
             "properties": {k: {"passed": bool(r.passed), "worst_margin": json_float(r.worst_margin)}
                            for k, r in props.items()}}, text + "\n  " + counts.summary())


def _runtime(args, report) -> tuple[object | None, str]:
    """The certified runtime of the checked certificate, or None and why it cannot be built."""
    from mrverify.errors import BadInput
    from mrverify.runtime import load_certified

    if report.exit_code != 0:
        return None, f"theorem_1 is not proved ({report.summary()})"
    try:
        return load_certified(args.certificate, report.design, report=report), ""
    except BadInput as exc:
        return None, str(exc)


def _dask_option(args) -> str | None:
    """The ``--dask`` value, checked (exit 2 when malformed or Dask is not installed)."""
    import importlib.util

    from mrverify.check.leaf_pool import parse_dask

    spec = getattr(args, "dask", None)
    if spec is None:
        return None
    try:
        parse_dask(spec)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if importlib.util.find_spec("distributed") is None:
        raise UsageError("--dask: expected Dask's distributed scheduler installed (pip install mrverify[dask])")
    return spec


def _check_outputs(args) -> None:
    """Every output path of ``check`` (and of ``--falsify``), before any work (exit 2)."""
    from mrverify.commands._outputs import check_output_dir, check_output_file

    check_output_file(getattr(args, "json", None), "--json")
    if getattr(args, "falsify", None):
        check_output_file(getattr(args, "junit", None), "--junit")
        check_output_file(getattr(args, "falsify_json", None), "--falsify-json")
        check_output_dir(getattr(args, "counterexamples", None), "--counterexamples")


def run_check(args) -> int:
    _check_outputs(args)
    dask = _dask_option(args)
    try:
        report = check_certificate(args.certificate, args.design, workers=getattr(args, "workers", 1) or 1,
                                   dask=dask)
    except CheckInputError as exc:
        raise UsageError(str(exc)) from None
    out = report.to_dict()
    sys.stdout.write(report.table() + "\n")
    code = report.exit_code
    runtime, why = None, ""
    if (args.simulate or getattr(args, "falsify", None)) and report.design is not None and code != 3:
        runtime, why = _runtime(args, report)
        out["runtime"] = ({"built": True, "certificate": str(args.certificate)} if runtime is not None
                          else {"built": False, "reason": why})
        if runtime is None:
            sys.stdout.write(f"\nthe certified runtime could not be built: {why}; the runs below "
                             "use the controller built from the design file\n")
    if args.simulate and report.design is not None and code != 3:
        sim, text = (_simulate(report.design, getattr(args, "engine", "auto")) if runtime is None
                     else _simulate_certified(runtime, getattr(args, "engine", "auto") or "auto"))
        out["simulation"] = sim
        sys.stdout.write("\nclosed-loop run (evidence, not proof):\n" + text + "\n")
        if not sim["passed"] and code == 0:
            code = 1
    if getattr(args, "falsify", None) and report.design is not None and code != 3:
        from mrverify.commands.falsify import run_falsify

        certified = runtime is not None and args.controller == "proposed"
        out["falsification"], code = run_falsify(
            args, report.design, code, certificate=str(args.certificate) if certified else None)
    out["exit_code"] = code
    if args.json:
        atomic_write_text(args.json, json_text(out))
        logger.info("wrote %s", args.json)
    return code
