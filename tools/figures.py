"""Draw every figure of the documentation into ``docs/figures/`` (one command).

    python tools/figures.py                 # every figure
    python tools/figures.py --no-nmpc       # without the nonlinear-MPC baselines (faster)
    python tools/figures.py --only figure5  # the jobs whose name contains a word
    python tools/figures.py --list          # the jobs and the files each writes

Each job runs one of the example figure scripts (``examples/*/figure*.py``) or ``mrverify
sweep`` in a fresh process, with its output directory set to ``docs/figures``. The tables the
Segway scripts write next to their figures (``figure3_*.md``, ``figure5_*.md``) are included
by the documentation's findings page, so they are regenerated with the figures.
"""

from __future__ import annotations

import argparse
import logging
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "figures"

logger = logging.getLogger("figures")


@dataclass(frozen=True)
class Job:
    """One figure script: its name, the command after the interpreter, the files it writes."""

    name: str
    argv: tuple[str, ...]
    writes: tuple[str, ...]
    nmpc: bool = False          # takes --no-nmpc

    def command(self, out: Path, *, no_nmpc: bool) -> list[str]:
        argv = [a.replace("{out}", str(out)) for a in self.argv]
        return [sys.executable, *argv, *(["--no-nmpc"] if no_nmpc and self.nmpc else [])]


SEGWAY = "examples/segway"
JOBS = (
    Job("figure3", (f"{SEGWAY}/figure3.py", "--out", "{out}"),
        ("figure3_segway-example1.png", "figure3_segway-example1.md"), nmpc=True),
    Job("figure3-published", (f"{SEGWAY}/figure3.py", "--published-code", "--out", "{out}"),
        ("figure3_segway-published-example1.png", "figure3_segway-published-example1.md"), nmpc=True),
    Job("figure4", (f"{SEGWAY}/figure4.py", "--out", "{out}"),
        ("figure4_segway-example1.png", "figure4_segway-example1_h_e.png")),
    Job("figure4-published", (f"{SEGWAY}/figure4.py", "--published-code", "--out", "{out}"),
        ("figure4_segway-published-example1.png", "figure4_segway-published-example1_h_e.png")),
    Job("figure5", (f"{SEGWAY}/figure5.py", "--out", "{out}"),
        ("figure5_segway-example2.png", "figure5_segway-example2.md"), nmpc=True),
    Job("figure5-published", (f"{SEGWAY}/figure5.py", "--published-code", "--out", "{out}"),
        ("figure5_segway-published-example2.png", "figure5_segway-published-example2.md"), nmpc=True),
    Job("exact-tube", (f"{SEGWAY}/figure_exact_tube.py", "--out", "{out}"),
        ("exact_tube_segway-example2.png",)),
    Job("acc", ("examples/acc/figure.py", "--out", "{out}"), ("acc.png",)),
    Job("planar-double-integrator", ("examples/planar-double-integrator/figure.py", "--out", "{out}"),
        ("planar-double-integrator.png", "planar-double-integrator_states.png")),
    Job("cart-pole", ("examples/cart-pole/figure.py", "--out", "{out}"),
        ("cart-pole.png", "cart-pole_theta.png")),
    Job("sweep-double-integrator",
        ("-m", "mrverify.cli", "-q", "sweep", "examples/double-integrator/double-integrator.toml",
         "--planner-periods", "0.25,0.5,1,1.5,2", "--simulate", "--duration", "5",
         "--plot", "{out}/sweep_double-integrator.png"),
        ("sweep_double-integrator.png",)),
)


def figure_names() -> list[str]:
    """Every file the jobs write (the documentation's figures and their tables)."""
    return [name for job in JOBS for name in job.writes]


def run(jobs, out: Path, *, no_nmpc: bool = False) -> int:
    """Run ``jobs``; returns the number that failed (a job fails when its process does, or
    when a file it should write is missing afterwards)."""
    out.mkdir(parents=True, exist_ok=True)
    failed = 0
    for job in jobs:
        start = time.perf_counter()
        proc = subprocess.run(job.command(out, no_nmpc=no_nmpc), cwd=ROOT, check=False)
        missing = [name for name in job.writes if not (out / name).is_file()]
        # the sweep's exit code is 1 when theorem_1 is proved at no rate: its figure is still drawn
        ok = (proc.returncode in (0, 1) if job.argv[0] == "-m" else proc.returncode == 0) and not missing
        failed += not ok
        logger.info("%-26s %s in %.0f s%s", job.name, "ok" if ok else "FAILED",
                    time.perf_counter() - start, f" (missing {', '.join(missing)})" if missing else "")
    return failed


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=Path, default=OUT, help="output directory (default: docs/figures)")
    p.add_argument("--no-nmpc", action="store_true", help="skip the nonlinear-MPC baselines")
    p.add_argument("--only", action="append", default=[], metavar="WORD",
                   help="only the jobs whose name contains WORD (repeatable)")
    p.add_argument("--list", action="store_true", help="list the jobs and the files they write")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    jobs = [j for j in JOBS if not args.only or any(w in j.name for w in args.only)]
    if args.list:
        for job in jobs:
            logger.info("%-26s %s", job.name, ", ".join(job.writes))
        return 0
    if not jobs:
        logger.error("no job matches %s", args.only)
        return 2
    return 1 if run(jobs, args.out, no_nmpc=args.no_nmpc) else 0


if __name__ == "__main__":
    sys.exit(main())
