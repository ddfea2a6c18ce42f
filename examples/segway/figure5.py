"""Figure 5 of the paper: Example 2, theta under |theta| <= 0.78 for every controller.

    python examples/segway/figure5.py [--published-code] [--no-nmpc]

Linear and nonlinear MPC at 10, 20 and 100 Hz (horizons covering 1 s) use the
tube tightening of the design's 10 Hz planner at the same times.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from mrverify import plots
from mrverify.control.planner.baselines import casadi_installed
from mrverify.design import load_design
from mrverify.io import atomic_write_text
from mrverify.studies import RunSpec, compare, metrics_table

HERE = Path(__file__).resolve().parent
DOCS_FIGURES = HERE.parents[1] / "docs" / "figures"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--published-code", action="store_true", help="use published-code/example2.toml")
    p.add_argument("--no-nmpc", action="store_true", help="skip the nonlinear-MPC baselines")
    p.add_argument("--out", type=Path, default=DOCS_FIGURES,
                   help="output directory (default: the documentation's docs/figures)")
    args = p.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    design = load_design(HERE / ("published-code" if args.published_code else "") / "example2.toml")
    rates = ((10, 10), (20, 20), (100, 100))
    specs = [RunSpec("proposed")] + [RunSpec("linear-mpc", r, n) for r, n in rates]
    if not args.no_nmpc and casadi_installed():
        specs += [RunSpec("nonlinear-mpc", r, n) for r, n in rates]
    runs = compare(design, specs)
    stem = f"figure5_{design.name}"
    plots.constraint_figure(runs, "theta", plots.state_bounds(design)["theta"], args.out / f"{stem}.png",
                            title=f"Example 2 ({design.name}): theta, |theta| <= 0.78",
                            unit_map=plots.units(design))
    atomic_write_text(args.out / f"{stem}.md", metrics_table(runs, design, bounds={"theta": 0.78}) + "\n")
    logging.info("wrote %s and %s", args.out / f"{stem}.png", args.out / f"{stem}.md")


if __name__ == "__main__":
    main()
