"""``mrverify sweep DESIGN --planner-periods ...``: certify (and simulate) at every rate."""

from __future__ import annotations

import json
import logging
import sys
from decimal import Decimal, InvalidOperation

from mrverify.commands._outputs import check_output_file
from mrverify.errors import UsageError
from mrverify.io import atomic_write_text

logger = logging.getLogger(__name__)


def parse_periods(text: str | None, option: str) -> list[str] | None:
    """``"0.05,0.1"`` -> ["0.05", "0.1"] (decimal text kept); positive, distinct."""
    if text is None:
        return None
    out = []
    for part in text.split(","):
        part = part.strip()
        try:
            value = Decimal(part)
        except InvalidOperation:
            value = None
        if value is None or not value.is_finite() or value <= 0:
            raise UsageError(f"{option} {text[:80]}: expected positive decimal periods in seconds, "
                             f"separated by commas; got {part[:20]!r}")
        if part in out:
            raise UsageError(f"{option}: the period {part} is listed twice")
        out.append(part)
    return out


def run_sweep(args) -> int:
    from mrverify.design import load_design
    from mrverify.sweep import sweep
    from mrverify.sweep.report import sweep_json, sweep_plot, sweep_table

    periods = parse_periods(args.planner_periods, "--planner-periods")
    lows = parse_periods(args.low_level_periods, "--low-level-periods")
    if args.workers < 1:
        raise UsageError(f"--workers {args.workers}: expected a positive number of processes")
    check_output_file(args.output, "-o")
    check_output_file(args.plot, "--plot")
    design = load_design(args.design)
    engine = "python"
    if args.simulate:
        from mrverify.commands._engine import resolve_engine

        engine, note = resolve_engine(args.engine, design, "proposed")
        logger.info("sweep: closed-loop runs with engine %s%s", engine, f" ({note})" if note else "")
    result = sweep(design, periods, lows, simulate=args.simulate, duration=args.duration,
                   workers=args.workers, dask=args.dask, engine=engine)
    sys.stdout.write(sweep_table(result))
    if args.output:
        atomic_write_text(args.output, json.dumps(sweep_json(result), indent=1) + "\n")
        logger.info("wrote %s", args.output)
    if args.plot:
        sweep_plot(result, args.plot)
        logger.info("wrote %s", args.plot)
    return 0 if result.slowest_proved() is not None else 1


def add_parser(sub, positive_int) -> None:
    """The ``sweep`` subparser (called by :func:`mrverify.cli.build_parser`)."""
    w = sub.add_parser("sweep", help="certify (and simulate) a design at several planner rates",
                       description="Certify the design at every combination of planner and low-level "
                                   "period, in parallel, and report which claims hold at which rates: "
                                   "the slowest planner period at which theorem_1 is proved and, with "
                                   "--simulate, at which the simulated loop kept Properties 1-4. The "
                                   "horizon N (in steps) and the rest of the design are kept. Exit 0 "
                                   "when theorem_1 is proved at some rate, 1 otherwise, 2 on bad input.")
    w.add_argument("design", help="design file (TOML)")
    w.add_argument("--planner-periods", required=True, metavar="T1,T2,...",
                   help="planner periods in seconds, e.g. 0.05,0.1,0.2,0.5,1")
    w.add_argument("--low-level-periods", metavar="DT1,...",
                   help="low-level periods in seconds (default: the design's)")
    w.add_argument("--simulate", action="store_true",
                   help="also run the proposed strategy's closed loop at each rate")
    w.add_argument("--duration", type=float, default=None, metavar="S",
                   help="seconds of each simulation (default: the design's)")
    from mrverify.commands._engine import add_engine_argument

    add_engine_argument(w, "with --simulate, the low-level flow of each run")
    w.add_argument("--workers", type=positive_int, default=1, metavar="W",
                   help="processes, one combination each (default 1)")
    w.add_argument("--dask", metavar="ADDRESS", default=None,
                   help="run the combinations on a Dask cluster (a scheduler address, or local[:N]); "
                        "extra 'dask'")
    w.add_argument("-o", "--output", metavar="FILE.json", help="write the rows as JSON")
    w.add_argument("--plot", metavar="FILE.png", help="a grid of claims against rates")
