"""``mrverify simulate DESIGN``: closed-loop runs of the proposed strategy or a baseline."""

from __future__ import annotations

import logging
import sys

import numpy as np

from mrverify.commands._outputs import check_output_dir, check_output_file
from mrverify.design import Design, load_design

logger = logging.getLogger(__name__)


def summarise(traj, design: Design, label: str) -> tuple[str, bool]:
    """Text summary and whether the run stayed within every monitored property."""
    from mrverify.loop.properties import all_passed, monitor_properties

    props = monitor_properties(traj, design)
    lines = [f"{label}: {len(traj.t)} samples, {len(traj.plan_t)} planner solves "
             f"({int(np.sum(~traj.plan_ok))} not optimal), wall time {traj.wall_time:.2f} s"]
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
    if getattr(args, "replay", None):
        from mrverify.commands.falsify import run_replay

        return run_replay(args)
    design = load_design(args.design)
    if args.output:
        _lazy("trajectory_format")(args.output)   # .csv or .npz, else bad input before the run
    traj, label = _lazy("run_one")(design, args.controller, rate_hz=args.planner_rate, horizon=args.horizon,
                          duration=args.duration, integrator=args.integrator, weights=args.weights)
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
