"""Command-line interface (``docs/cli.md`` is the contract, tested against this parser).

Exit codes: 0 = holds / succeeded; 1 = the design does not satisfy what was
asked; 2 = bad input or usage (message on stderr naming the file and the key,
no traceback, no output file written); 3 = a certificate was rejected; 4 = an
internal error (a bug): a one-line summary naming the exception and where it
was raised, the traceback only with ``--debug``.

:func:`main` is the only place that catches everything: a
:class:`~mrverify.errors.BadInput` is exit 2, any other exception escaping a
command is exit 4, never 1. Commands are looked up in :data:`COMMANDS`
(name -> ``"module:function"``); a new command adds one line there and its
arguments in :func:`build_parser`.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys
import traceback
from collections.abc import Sequence
from pathlib import Path

from mrverify import __version__
from mrverify.errors import BadInput, UsageError, excerpt

logger = logging.getLogger("mrverify")

EXIT_OK, EXIT_FAILS, EXIT_BAD_INPUT, EXIT_REJECTED, EXIT_INTERNAL = 0, 1, 2, 3, 4

#: Longest message printed for one error (user input inside is quoted by excerpt).
MESSAGE_CHARS = 1000

#: Command name -> "module:function" taking the parsed arguments and returning the exit code.
COMMANDS: dict[str, str] = {
    "sets": "mrverify.commands.sets:run_sets",
    "simulate": "mrverify.commands.simulate:run_simulate",
    "demo": "mrverify.commands.demo:run_demo",
    "certify": "mrverify.commands.certify:run_certify",
    "check": "mrverify.commands.check:run_check",
    "repair": "mrverify.commands.repair:run_repair",
    "sweep": "mrverify.commands.sweep:run_sweep",
    "report": "mrverify.commands.report:run_report",
    "export": "mrverify.commands.export:run_export",
}


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # argparse's own exit code is already 2
        self.print_usage(sys.stderr)
        self.exit(EXIT_BAD_INPUT, f"mrverify: error: {_one_line(message)}\n")


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    """The ``mrverify`` argument parser."""
    p = _Parser(prog="mrverify", description=(
        "Certify and simulate multi-rate safety controllers: a tube MPC planner on a linear "
        "model plus a CLF-CBF QP low level on the nonlinear model (Rosolia & Ames)."))
    p.add_argument("--version", action="version", version=f"mrverify {__version__}")
    p.add_argument("-v", "--verbose", action="count", default=0, help="more log output (-vv: debug)")
    p.add_argument("-q", "--quiet", action="store_true", help="only warnings and errors")
    p.add_argument("--debug", action="store_true",
                   help="on an internal error (exit 4), print the full traceback")
    from mrverify.commands._engine import add_engine_argument

    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    s = sub.add_parser("sets", help="compute S_e_bar, the tube E_k, the tightened constraints and X_F",
                       description="Compute the polytopic outer bound of S_e, the tube E_k, the "
                                   "tightened constraints and the terminal set X_F of a design.")
    s.add_argument("design", help="design file (TOML)")
    s.add_argument("--format", choices=("table", "json"), default=None,
                   help="table (default) or json (the keys of docs/cli.md); with -o FILE.json, json")
    s.add_argument("-o", "--output", metavar="FILE",
                   help="write to this file (atomically) instead of stdout; checked before the "
                        "sets are computed")
    s.add_argument("--export", metavar="FILE.mat|FILE.json",
                   help="also write every set (S_e_bar, each E_k, the tightened constraints, X_F) "
                        "as H-representations: .mat for MPT3's Polyhedron('A', A, 'b', b), or .json")
    s.add_argument("--export-minkowski", action="store_true",
                   help="with --export: E_k as exact Minkowski sums (vertex enumeration; slow for "
                        "a large N) instead of template outer polytopes")

    m = sub.add_parser("simulate", help="closed-loop run of a design",
                       description="Closed-loop run: the proposed strategy (tube MPC + CLF-CBF QP) "
                                   "or a baseline with no low-level controller.")
    m.add_argument("design", help="design file (TOML)")
    m.add_argument("--controller", choices=("proposed", "linear-mpc", "nonlinear-mpc"),
                   default="proposed")
    m.add_argument("--planner-rate", type=_positive_float, metavar="HZ",
                   help="planner rate (default: 1 / the design's planner period)")
    m.add_argument("--horizon", type=_positive_int, metavar="N",
                   help="planner horizon (default: the design's)")
    m.add_argument("--duration", type=_positive_float, metavar="S",
                   help="simulated seconds (default: the design's)")
    m.add_argument("--weights", choices=("per-time", "per-step"), default="per-time",
                   help="baselines: stage weights Q, R scaled by (their period / the design's "
                        "planner period) (per-time, default) or used as given at every step")
    m.add_argument("-o", "--output", metavar="TRAJ.csv", help="write the trajectory CSV here")
    m.add_argument("--plot", metavar="DIR", help="write PNG figures into DIR")
    m.add_argument("--integrator", choices=("rk4", "euler10"), default="rk4",
                   help="rk4: classical Runge-Kutta, 2 sub-steps per low-level period (default); "
                        "euler10: forward Euler with 10 sub-steps, as the published code")
    add_engine_argument(m, "the low-level flow")
    m.add_argument("--replay", metavar="CEX", help="re-run a counterexample file of "
                   "`check --falsify` (exit 1 when it still violates); -o and --plot apply")
    m.add_argument("--certificate", metavar="CERT",
                   help="run the certified runtime: the controller built from this certificate "
                        "of DESIGN (verified first; theorem_1 must be proved), every plan checked "
                        "by the plan monitor; exit 2 when it cannot be built")
    m.add_argument("--theorem", choices=("theorem_1", "theorem_1_sampled_data"),
                   default="theorem_1",
                   help="with --certificate: the claim that must be proved (default theorem_1)")

    from mrverify.commands.certify import add_parser as add_certify_parser

    add_certify_parser(sub, _positive_int)

    from mrverify.commands.repair import add_parser as add_repair_parser

    add_repair_parser(sub)

    from mrverify.commands.sweep import add_parser as add_sweep_parser

    add_sweep_parser(sub, _positive_int)

    c = sub.add_parser("check", help="re-verify a certificate with the independent checker",
                       description="Re-verify a certificate (mrverify-certificate/1) against its "
                                   "design file, independently of the generator. Exit 0: "
                                   "theorem_1 and everything it rests on proved and verified; "
                                   "1: valid, not everything proved; 2: bad input; 3: rejected.")
    c.add_argument("certificate", help="certificate file (JSON)")
    c.add_argument("--design", metavar="DESIGN",
                   help="the design file (default: the path the certificate records); its "
                        "SHA-256 must match the certificate's")
    c.add_argument("--json", metavar="REPORT", help="write the report as JSON (atomically)")
    c.add_argument("--simulate", action="store_true",
                   help="also run the closed loop of the design's scenario with the Property "
                        "1-4 monitors (evidence, not proof; reported separately)")
    from mrverify.commands.falsify import add_arguments as add_falsify_arguments

    add_falsify_arguments(c, _positive_int)

    from mrverify.commands.report import add_parser as add_report_parser

    add_report_parser(sub)

    from mrverify.commands.export import add_parser as add_export_parser

    add_export_parser(sub)

    d = sub.add_parser("demo", help="the main job on the embedded Segway design",
                       description="Run the embedded default design (the paper's Segway, Example 1) "
                                   "end to end: sets, closed loop, plots; say where the files went.")
    d.add_argument("--out", default="mrverify-out", metavar="DIR",
                   help="output directory (default: ./mrverify-out)")
    d.add_argument("--duration", type=_positive_float, metavar="S", help="simulated seconds")
    add_engine_argument(d, "the low-level flow of the closed-loop runs")
    return p


def _configure_logging(verbose: int, quiet: bool) -> tuple:
    """Send mrverify's log to stderr; returns the previous state for :func:`_restore_logging`."""
    level = logging.WARNING if quiet else (logging.DEBUG if verbose >= 2 else logging.INFO)
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s" if verbose >= 2
                                           else "%(message)s"))
    root = logging.getLogger("mrverify")
    previous = (list(root.handlers), root.level, root.propagate)
    root.handlers[:] = [handler]
    root.setLevel(level)
    root.propagate = False
    return previous


def _restore_logging(previous: tuple) -> None:
    root = logging.getLogger("mrverify")
    root.handlers[:], level, root.propagate = previous
    root.setLevel(level)


def _one_line(text: str) -> str:
    """A message on one line, at most :data:`MESSAGE_CHARS` characters."""
    line = " ".join(str(text).split())
    return line if len(line) <= MESSAGE_CHARS else line[: MESSAGE_CHARS - 30] + f"... ({len(line)} characters)"


def _where(exc: BaseException) -> str:
    """``file:line in function`` of the innermost frame of the exception's traceback."""
    tb = traceback.extract_tb(exc.__traceback__)
    if not tb:
        return "unknown location"
    frame = tb[-1]
    return f"{os.path.basename(frame.filename)}:{frame.lineno} in {frame.name}"


def _dispatch(args: argparse.Namespace) -> int:
    target = COMMANDS.get(args.command)
    if target is None:
        raise UsageError(f"unknown command {excerpt(args.command)}; expected one of {', '.join(COMMANDS)}")
    module, function = target.split(":")
    return getattr(importlib.import_module(module), function)(args)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``mrverify`` console script; returns the exit code.

    A :class:`~mrverify.errors.BadInput` escaping a command is exit 2 with one
    line; any other exception is exit 4 (an internal error) with a one-line
    summary naming its type and where it was raised; ``--debug`` adds the
    traceback.
    """
    args = build_parser().parse_args(argv)
    previous = _configure_logging(args.verbose, args.quiet)
    try:
        return _dispatch(args)
    except BadInput as exc:
        sys.stderr.write(f"mrverify: error: {_one_line(exc)}\n")
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        sys.stderr.write("mrverify: interrupted\n")
        return 130
    except Exception as exc:  # the CLI boundary: everything else is a bug (exit 4)
        summary = _one_line(f"{type(exc).__name__} at {_where(exc)}: {exc}")
        sys.stderr.write(f"mrverify: internal error (a bug; please report it): {summary}\n")
        if args.debug:
            traceback.print_exception(exc, file=sys.stderr)
        else:
            sys.stderr.write("mrverify: run again with --debug for the traceback\n")
        return EXIT_INTERNAL
    finally:
        _restore_logging(previous)


def entry() -> None:  # pragma: no cover - thin wrapper
    sys.exit(main())


if __name__ == "__main__":  # pragma: no cover
    entry()


__all__ = ["main", "entry", "build_parser", "UsageError", "COMMANDS", "EXIT_OK", "EXIT_FAILS",
           "EXIT_BAD_INPUT", "EXIT_REJECTED", "EXIT_INTERNAL", "Path"]
