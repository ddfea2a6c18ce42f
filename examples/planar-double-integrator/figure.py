"""Planar double integrator: the path in the plane and the states, proposed vs linear MPC.

    python examples/planar-double-integrator/figure.py

Writes ``docs/figures/planar-double-integrator.png`` (path, with X_d, its tightened boxes and the
state at each planner reset t_k) and
``docs/figures/planar-double-integrator_states.png``.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from mrverify import plots  # noqa: E402
from mrverify.design import load_design  # noqa: E402
from mrverify.io import atomic_open  # noqa: E402
from mrverify.studies import RunSpec, compare  # noqa: E402

HERE = Path(__file__).resolve().parent
DOCS_FIGURES = HERE.parents[1] / "docs" / "figures"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=Path, default=DOCS_FIGURES,
                   help="output directory (default: the documentation's docs/figures)")
    args = p.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    design = load_design(HERE / "planar-double-integrator.toml")
    runs = compare(design, [RunSpec("proposed"), RunSpec("linear-mpc")])
    bounds = plots.state_bounds(design)
    unit_map = plots.units(design)
    fig, ax = plt.subplots(figsize=(5, 5))
    for label, tr in runs.items():
        line, = ax.plot(tr.x[:, 0], tr.x[:, 1], label=label)
        at = np.searchsorted(tr.t, tr.plan_t)        # the state at each planner reset t_k
        at = at[at < len(tr.t)]
        ax.plot(tr.x[at, 0], tr.x[at, 1], "o", ms=3, color=line.get_color(),
                label=f"{label}: x(t_k)")
    ax.plot(*design.initial_state[:2], "ko", label="x(0)")
    bx, by = bounds["p_x"], bounds["p_y"]
    ax.add_patch(plt.Rectangle((bx.lower, by.lower), bx.upper - bx.lower, by.upper - by.lower,
                               fill=False, color="k", label="X_d"))
    for (label, xlo, xhi), (_, ylo, yhi), style in zip(bx.tightened, by.tightened, ("--", ":"),
                                                       strict=False):
        ax.add_patch(plt.Rectangle((xlo, ylo), xhi - xlo, yhi - ylo, fill=False, color="0.45",
                                   linestyle=style, label=label))
    ax.set_xlim(bx.lower - 0.5, bx.upper + 0.5)
    ax.set_ylim(by.lower - 0.5, by.upper + 0.5)
    ax.set_xlabel(plots.axis_label("p_x", unit_map))
    ax.set_ylabel(plots.axis_label("p_y", unit_map))
    ax.set_aspect("equal")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    out = args.out / "planar-double-integrator.png"
    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_open(out, "wb") as fh:
        fig.savefig(fh, format="png", dpi=130, bbox_inches="tight")
    plots.states_figure(runs, args.out / "planar-double-integrator_states.png", title=design.name,
                        unit_map=unit_map, bounds=bounds)
    logging.info("wrote %s", out)


if __name__ == "__main__":
    main()
