"""``mrverify simulate DESIGN``: closed-loop runs of the proposed strategy or a baseline."""

from __future__ import annotations

import logging
import sys

import numpy as np

from mrverify.commands._engine import resolve_engine, with_engine_note
from mrverify.commands._outputs import check_output_dir, check_output_file
from mrverify.design import Design, load_design

logger = logging.getLogger(__name__)


def summarise(traj, design: Design, label: str) -> tuple[str, bool]:
    """Text summary and whether the run stayed within every monitored property."""
    from mrverify.loop.properties import all_passed, monitor_properties

    props = monitor_properties(traj, design)
    lines = [f"{label}: {len(traj.t)} samples, {len(traj.plan_t)} planner solves "
             f"({int(np.sum(~traj.plan_ok))} not optimal), wall time {traj.wall_time:.2f} s, "
             f"engine {traj.engine}" + (f" ({traj.engine_note})" if traj.engine_note else "")]
    from mrverify.design.uncertainty import uncertainty_of

    if uncertainty_of(design).declared:
        lines.append("  the nominal plant: the design's [uncertainty] table is drawn only by "
                     "falsification campaigns (check --falsify), not by one run")
    if traj.stopped:
        lines.append(f"  run stopped early: {traj.stop_reason}")
    lines.append(f"  final state {np.array2string(traj.x_end, precision=4)} at t = {traj.t_end:g} s")
    lines += [f"  {res.summary()}" for res in props.values()]
    kinds: dict[str, int] = {}
    for e in traj.events:
        kinds[e.kind] = kinds.get(e.kind, 0) + 1
    for kind, count in kinds.items():
        first = traj.events_of(kind)[0]
        lines.append(f"  event {kind} x{count}, first at t = {first.t:.3f} s: {first.message}")
    ok = all_passed(props) and not traj.stopped
    lines.append("  (monitors of this one run: evidence, not a proof)")
    return "\n".join(lines), ok


def __getattr__(name: str):
    """``run_one`` and ``trajectory_format``, imported on first use: ``simulate --replay``
    refuses a bad counterexample file without importing the simulator first."""
    if name == "run_one":
        from mrverify.studies import run_one

        return run_one
    if name == "trajectory_format":
        from mrverify.loop.trajectory import trajectory_format

        return trajectory_format
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _lazy(name: str):
    """The module's ``name`` (as set, e.g. by a test's monkeypatch), else :func:`__getattr__`'s."""
    return globals()[name] if name in globals() else __getattr__(name)


def run_simulate(args) -> int:
    # before any work: an output that cannot be written is bad input (exit 2), not a late traceback
    check_output_file(args.output, "-o")
    check_output_dir(args.plot, "--plot")
    if getattr(args, "replay", None) and getattr(args, "certificate", None):
        from mrverify.errors import UsageError

        raise UsageError("--replay re-runs a counterexample file as it was recorded; it cannot be "
                         "combined with --certificate")
    if getattr(args, "replay", None):
        from mrverify.commands.falsify import run_replay

        return run_replay(args)
    if getattr(args, "certificate", None):
        return _run_certified(args)
    if getattr(args, "theorem", "theorem_1") != "theorem_1":
        from mrverify.errors import UsageError

        raise UsageError("--theorem applies to --certificate runs only")
    design = load_design(args.design)
    if args.output:
        _lazy("trajectory_format")(args.output)   # .csv or .npz, else bad input before the run
    engine, note = resolve_engine(getattr(args, "engine", "auto"), design, args.controller)
    traj, label = _lazy("run_one")(design, args.controller, rate_hz=args.planner_rate, horizon=args.horizon,
                          duration=args.duration, integrator=args.integrator, weights=args.weights,
                          engine=engine)
    traj = with_engine_note(traj, note)
    text, ok = summarise(traj, design, label)
    sys.stdout.write(text + "\n")
    if args.output:
        traj.save(args.output, design)
        logger.info("wrote %s", args.output)
    if args.plot:
        from mrverify.plots import design_figures

        for p in design_figures({label: traj}, design, args.plot,
                                stem=f"{design.name}_{args.controller}"):
            logger.info("wrote %s", p)
    return 0 if ok else 1


def _run_certified(args) -> int:
    """``simulate DESIGN --certificate CERT``: the certified runtime of CERT on DESIGN."""
    from mrverify.errors import UsageError
    from mrverify.runtime import load_certified, monitor_counts

    fixed = [flag for flag, value in (("--controller", args.controller != "proposed"),
                                      ("--planner-rate", args.planner_rate is not None),
                                      ("--horizon", args.horizon is not None)) if value]
    if fixed:
        raise UsageError(f"--certificate runs the certified controller at its certified period and "
                         f"horizon; {', '.join(fixed)} cannot be combined with it")
    if args.output:
        _lazy("trajectory_format")(args.output)
    runtime = load_certified(args.certificate, args.design,  # BadInput (exit 2) names the file
                             theorem=getattr(args, "theorem", None) or "theorem_1")
    design = runtime.design
    traj = runtime.simulate(duration=args.duration, integrator=args.integrator,
                            engine=getattr(args, "engine", None) or "auto")
    text, ok = summarise(traj, design, runtime.label)
    sys.stdout.write(text + "\n  " + monitor_counts(traj).summary() + "\n")
    if args.output:
        traj.save(args.output, design)
        logger.info("wrote %s", args.output)
    if args.plot:
        from mrverify.plots import design_figures

        for p in design_figures({runtime.label: traj}, design, args.plot,
                                stem=f"{design.name}_certified"):
            logger.info("wrote %s", p)
    return 0 if ok else 1
