"""Cart-pole: states of the proposed strategy and of linear MPC at the same 20 Hz.

    python examples/cart-pole/figure.py

Writes ``docs/figures/cart-pole.png`` (one panel per state) and ``docs/figures/cart-pole_theta.png``
(theta against the bound of 12 degrees).
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from mrverify import plots
from mrverify.design import load_design
from mrverify.studies import RunSpec, compare

HERE = Path(__file__).resolve().parent
DOCS_FIGURES = HERE.parents[1] / "docs" / "figures"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=Path, default=DOCS_FIGURES,
                   help="output directory (default: the documentation's docs/figures)")
    args = p.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    design = load_design(HERE / "cart-pole.toml")
    runs = compare(design, [RunSpec("proposed"), RunSpec("linear-mpc")])
    bounds = plots.state_bounds(design)
    plots.states_figure(runs, args.out / "cart-pole.png", title=design.name,
                        unit_map=plots.units(design), bounds=bounds)
    plots.constraint_figure(runs, "theta", bounds["theta"], args.out / "cart-pole_theta.png",
                            title=f"{design.name}: theta and the bound 0.2094 (12 degrees)",
                            unit_map=plots.units(design))
    logging.info("wrote %s", args.out / "cart-pole.png")


if __name__ == "__main__":
    main()
