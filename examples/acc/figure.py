"""Adaptive cruise control: speed, gap and h_x = z - T_h v of the proposed strategy.

    python examples/acc/figure.py [--duration S]

Writes ``docs/figures/acc.png``: the closed loop from v = 20 m/s and a gap of 100 m behind a
lead car at 13.89 m/s, in the original coordinates v = dv + 13.89, z = dz + 40.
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
from mrverify.studies import run_one  # noqa: E402

HERE = Path(__file__).resolve().parent
DOCS_FIGURES = HERE.parents[1] / "docs" / "figures"
V0, Z_REF, T_H = 13.89, 40.0, 1.8


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--duration", type=float, default=None, help="seconds (default: the design's)")
    p.add_argument("--out", type=Path, default=DOCS_FIGURES,
                   help="output directory (default: the documentation's docs/figures)")
    args = p.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    design = load_design(HERE / "acc.toml")
    traj, label = run_one(design, "proposed", duration=args.duration)
    v, z = traj.x[:, 0] + V0, traj.x[:, 1] + Z_REF
    dv = plots.state_bounds(design)["dv"]        # X_d and its tightening, in dv = v - v_0
    fig, axes = plt.subplots(3, 1, figsize=(7, 6.5), sharex=True)
    axes[0].plot(traj.t, v, label="v")
    plots.draw_bound_lines(axes[0], plots.Bounds(dv.lower + V0, dv.upper + V0,
                                                 tuple((lab, lo + V0, hi + V0) for lab, lo, hi in dv.tightened),
                                                 "X_d (v from 0 to 35 m/s)"))
    axes[0].axhline(V0, color="k", linestyle=":", label="lead speed v_0")
    axes[0].axhline(24.0, color="g", linestyle=":", label="desired speed")
    axes[0].set_ylabel("v [m/s]")
    axes[1].plot(traj.t, z)
    axes[1].set_ylabel("gap z [m]")
    axes[1].set_ylim(bottom=0.0)
    axes[2].plot(traj.t, z - T_H * v)
    axes[2].axhline(0.0, color="r", linestyle="--", label="h_x = 0 (S_x)")
    axes[2].set_ylabel("h_x = z - 1.8 v [m]")
    axes[2].legend(fontsize=8)
    axes[2].set_xlabel("t [s]")
    axes[0].legend(fontsize=8)
    axes[0].set_title(f"ACC ({label})")
    for i, ax in enumerate(axes):
        plots.draw_reset_lines(ax, traj.plan_t, legend=i == 1)
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=8)
    out = args.out / "acc.png"
    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_open(out, "wb") as fh:
        fig.savefig(fh, format="png", dpi=130, bbox_inches="tight")
    logging.info("wrote %s (min h_x %.3f m, final gap %.2f m)", out, float((z - T_H * v).min()), float(z[-1]))


if __name__ == "__main__":
    main()
