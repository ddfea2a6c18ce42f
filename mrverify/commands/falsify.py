"""``mrverify check CERT --falsify N`` and ``mrverify simulate DESIGN --replay CEX``.

The campaign (:mod:`mrverify.falsify.campaign`) attacks Properties 1-4 of
the certificate's design; what it finds is evidence, never proof, and it is
reported apart from the checker's verdict. A violation writes a
counterexample file per violated property and makes the exit code 1.
"""

from __future__ import annotations

import logging
import sys

logger = logging.getLogger(__name__)

CONTROLLERS = ("proposed", "linear-mpc")


def add_arguments(parser, positive_int) -> None:
    """The falsification options of ``mrverify check``."""
    from mrverify.commands._engine import add_engine_argument

    g = parser.add_argument_group("falsification (evidence, not proof)")
    g.add_argument("--falsify", type=positive_int, metavar="N",
                   help="run N trials attacking Properties 1-4 (random search, then CMA-ES or "
                        "Nelder-Mead on the robustness margin); exit 1 on a violation")
    g.add_argument("--controller", choices=CONTROLLERS, default="proposed",
                   help="proposed (tube MPC + CLF-CBF QP, default) or linear-mpc (no low level)")
    g.add_argument("--seed", type=int, default=0, help="campaign seed (default 0)")
    g.add_argument("--workers", type=positive_int, default=1,
                   help="processes for the checker's Assumption 2 leaves and for the trials (no "
                        "verdict or report depends on it)")
    g.add_argument("--dask", metavar="ADDRESS",
                   help="run the checker's Assumption 2 leaves and the trials on a Dask cluster "
                        "(scheduler address, or local[:N] for N local worker processes); needs "
                        "the 'dask' extra")
    add_engine_argument(g, "the low-level flow of --simulate's run and of the trials (the "
                           "report names it)")
    g.add_argument("--junit", metavar="FILE", help="write JUnit XML (one case per property)")
    g.add_argument("--falsify-json", metavar="FILE", help="write the full campaign report")
    g.add_argument("--falsify-duration", type=float, metavar="S",
                   help="seconds per trial (default: the design's simulation.duration)")
    g.add_argument("--counterexamples", metavar="DIR", default=".",
                   help="where counterexample-*.json files go (default: the working directory)")


def _progress(report) -> None:
    worst = min((t.objective for t in report.trials), default=float("inf"))
    sys.stderr.write(f"\rfalsify: {len(report.trials)}/{report.requested} trials, "
                     f"{len(report.violations)} violating, worst margin {worst:.4g}   ")
    sys.stderr.flush()


def run_falsify(args, design_path: str, code: int, *,
                certificate: str | None = None) -> tuple[dict, int]:
    """Run the campaign of ``args`` on ``design_path``; returns (report data, exit code).

    With ``certificate`` the trials run its certified runtime (:mod:`mrverify.runtime`) and
    the report counts the plans its monitor refused."""
    from mrverify.errors import UsageError
    from mrverify.falsify.campaign import run_campaign
    from mrverify.falsify.counterexample import write_counterexamples
    from mrverify.falsify.junit import report_json, write_json_report, write_junit

    duration = getattr(args, "falsify_duration", None)
    if duration is not None and not duration > 0:
        raise UsageError(f"--falsify-duration: expected a positive number of seconds, got {duration}")
    report = run_campaign(design_path, controller=args.controller, trials=args.falsify,
                          seed=args.seed, workers=args.workers, duration=duration,
                          dask=getattr(args, "dask", None), engine=getattr(args, "engine", "auto"),
                          progress=_progress if sys.stderr.isatty() else None,
                          certificate=certificate)
    files = write_counterexamples(report, args.counterexamples)
    data = report_json(report, files)
    if args.junit:
        write_junit(args.junit, data)
        logger.info("wrote %s", args.junit)
    if getattr(args, "falsify_json", None):
        write_json_report(args.falsify_json, data)
        logger.info("wrote %s", args.falsify_json)
    sys.stdout.write(summary(data) + "\n")
    if data["violating_trials"] or data["interrupted"]:
        code = max(code, 1) if code != 3 else code
    return data, code


def summary(data: dict) -> str:
    """The campaign as a few lines of text."""
    head = (f"falsification ({data['controller']}, seed {data['seed']}, {data['trials_run']} of "
            f"{data['trials_requested']} trials, {data['optimiser']}, engine {data['engine']}"
            f"{', INTERRUPTED' if data['interrupted'] else ''}): {data['violating_trials']} "
            f"violating trials (evidence, not proof)")
    lines = [head]
    if "runtime" in data:
        rt = data["runtime"]
        lines.append(f"  certified runtime: the plan monitor refused {rt['monitor_refused']} plans "
                     f"in {rt['trials_with_refusals']} trials")
    for p, r in data["properties"].items():
        verdict = "VIOLATED" if r["violated"] else "no violation found"
        lines.append(f"  {p}: {verdict}; worst margin {r['worst_margin']} (trial "
                     f"{r['worst_trial']}, t = {r['worst_time']} s, {r['worst_constraint']})")
        if r["violated"]:
            lines.append(f"    first crossing at t = {r['first_time']} s ({r['first_constraint']}); "
                         f"counterexample {r['counterexample']}")
    return "\n".join(lines)


def run_replay(args) -> int:
    """``mrverify simulate DESIGN --replay CEX``: exit 1 when the property is still violated or
    the re-run stopped early; 0 only when it completed and the property held (replay.py)."""
    from mrverify.falsify.replay import replay

    if args.output:
        from mrverify.loop.trajectory import trajectory_format

        trajectory_format(args.output)          # .csv or .npz, else bad input before the run
    res = replay(args.replay, design_path=args.design)
    sys.stdout.write(res.summary() + "\n")
    if not res.reproduced:
        logger.warning("the replayed trajectory differs from the recorded one (another "
                       "platform's floating point, or another version of mrverify)")
    if args.output:
        res.trajectory.save(args.output, res.design)
        logger.info("wrote %s", args.output)
    if args.plot:
        from mrverify.plots import design_figures as write_plots

        stem = f"{res.design.name}_replay_trial{res.counterexample.trial}"
        for p in write_plots({res.label: res.trajectory}, res.design, args.plot, stem=stem):
            logger.info("wrote %s", p)
    return res.exit_code
