"""Figure 3 of the paper: Example 1 states, proposed strategy vs linear and nonlinear MPC.

    python examples/segway/figure3.py                      # paper's parameters
    python examples/segway/figure3.py --published-code     # the authors' code's parameters
    python examples/segway/figure3.py --no-nmpc            # skip nonlinear MPC (casadi)

Writes ``docs/figures/figure3_<design>.png`` and a Markdown table of overshoot and
settling figures next to it.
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
    p.add_argument("--published-code", action="store_true", help="use published-code/example1.toml")
    p.add_argument("--no-nmpc", action="store_true", help="skip the nonlinear-MPC baselines")
    p.add_argument("--out", type=Path, default=DOCS_FIGURES,
                   help="output directory (default: the documentation's docs/figures)")
    args = p.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    design = load_design(HERE / ("published-code" if args.published_code else "") / "example1.toml")
    specs = [RunSpec("proposed"), RunSpec("linear-mpc", 2, 10), RunSpec("linear-mpc", 20, 100),
             RunSpec("linear-mpc", 100, 500)]
    if not args.no_nmpc and casadi_installed():
        specs += [RunSpec("nonlinear-mpc", 20, 100), RunSpec("nonlinear-mpc", 100, 500)]
    runs = compare(design, specs)
    stem = f"figure3_{design.name}"
    plots.states_figure(runs, args.out / f"{stem}.png", title=f"Example 1 ({design.name}): states",
                        unit_map=plots.units(design), bounds=plots.state_bounds(design))
    atomic_write_text(args.out / f"{stem}.md", metrics_table(runs, design) + "\n")
    logging.info("wrote %s and %s", args.out / f"{stem}.png", args.out / f"{stem}.md")


if __name__ == "__main__":
    main()
