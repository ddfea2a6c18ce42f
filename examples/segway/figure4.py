"""Figure 4 of the paper: Example 1, high-level input v (2 Hz) and low-level input u (1 kHz).

    python examples/segway/figure4.py [--published-code]

Writes ``docs/figures/figure4_<design>.png`` (inputs) and ``figure4_<design>_h_e.png``
(h_e(x - x_bar), Property 2).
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
    p.add_argument("--published-code", action="store_true", help="use published-code/example1.toml")
    p.add_argument("--out", type=Path, default=DOCS_FIGURES,
                   help="output directory (default: the documentation's docs/figures)")
    args = p.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    design = load_design(HERE / ("published-code" if args.published_code else "") / "example1.toml")
    (traj,) = compare(design, [RunSpec("proposed")]).values()
    stem = f"figure4_{design.name}"
    plots.inputs_figure(traj, args.out / f"{stem}.png", title=f"Example 1 ({design.name}): inputs",
                        unit_map=plots.units(design), bounds=plots.input_bounds(design))
    plots.error_figure(traj, args.out / f"{stem}_h_e.png", title=f"Example 1 ({design.name}): h_e")
    logging.info("wrote %s", args.out / f"{stem}.png")


if __name__ == "__main__":
    main()
