"""The tube of Example 2 with the box S_e_bar and with the exact ellipsoid (documentation, "Findings on the paper", 7).

    python examples/segway/figure_exact_tube.py

E_1..E_N projected onto (theta, omega), each the outer polygon of 64 certified support sums
(template directions; no Minkowski sum is formed), with |theta| <= 0.78.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from mrverify import plots
from mrverify.design import load_design
from mrverify.tube.sections import tube_sections
from mrverify.tube.sets_for_design import compute_sets

HERE = Path(__file__).resolve().parent
DOCS_FIGURES = HERE.parents[1] / "docs" / "figures"


def sections(axes: tuple[int, int] = (2, 3)) -> dict:
    """{label: [vertices of P E_k for k = 0..N]} for the box and the exact designs."""
    out = {}
    for label, name in (("box S_e_bar", "example2.toml"), ("exact S_e", "example2-exact.toml")):
        ds = compute_sets(load_design(HERE / name))
        out[label] = tube_sections(ds.A_K, ds.W, ds.horizon, axes)
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=Path, default=DOCS_FIGURES,
                   help="output directory (default: the documentation's docs/figures)")
    args = p.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    path = plots.tube_sections_figure(sections(), ("theta", "omega"),
                                      args.out / "exact_tube_segway-example2.png",
                                      bounds={"theta": 0.78},
                                      title="Example 2: tube E_k (theta, omega), box vs exact S_e")
    logging.info("wrote %s", path)


if __name__ == "__main__":
    main()
