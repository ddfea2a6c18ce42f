"""Planar double integrator: the path in the plane and the states, proposed vs linear MPC.

    python examples/planar-double-integrator/figure.py

Writes ``figures/planar-double-integrator.png`` (path, with X_d) and
``figures/planar-double-integrator_states.png``.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from mrverify import plots  # noqa: E402
from mrverify.design import load_design  # noqa: E402
from mrverify.io import atomic_open  # noqa: E402
from mrverify.studies import RunSpec, compare  # noqa: E402

HERE = Path(__file__).resolve().parent


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=Path, default=HERE / "figures")
    args = p.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    design = load_design(HERE / "planar-double-integrator.toml")
    runs = compare(design, [RunSpec("proposed"), RunSpec("linear-mpc")])
    fig, ax = plt.subplots(figsize=(5, 5))
    for label, tr in runs.items():
        ax.plot(tr.x[:, 0], tr.x[:, 1], label=label)
    ax.plot(*design.initial_state[:2], "ko", label="x(0)")
    ax.add_patch(plt.Rectangle((-5, -5), 10, 10, fill=False, linestyle="--", label="X_d"))
    ax.set_xlim(-5.5, 5.5)
    ax.set_ylim(-5.5, 5.5)
    ax.set_xlabel("p_x")
    ax.set_ylabel("p_y")
    ax.set_aspect("equal")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    out = args.out / "planar-double-integrator.png"
    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_open(out, "wb") as fh:
        fig.savefig(fh, format="png", dpi=130, bbox_inches="tight")
    plots.states_figure(runs, args.out / "planar-double-integrator_states.png", title=design.name)
    logging.info("wrote %s", out)


if __name__ == "__main__":
    main()
