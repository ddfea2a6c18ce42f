"""The rate sweeps of the documentation's "Rate sweep" page, with their figures.

    python examples/sweep/run.py [--workers W]

Runs ``mrverify sweep`` (5 s simulations; 30 s for the ACC, to close the gap) on the Segway
designs and the small and gallery designs listed below, writes ``figures/<design>.png`` and
``<design>.json`` next to this script, and prints each table.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from mrverify.cli import main as cli

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
SWEEPS = {
    "segway-example1": ("examples/segway/example1.toml", "0.05,0.1,0.2,0.5,1"),
    "segway-example2": ("examples/segway/example2.toml", "0.05,0.1,0.2,0.5,1"),
    "segway-published-example1": ("examples/segway/published-code/example1.toml", "0.05,0.1,0.2,0.5,1"),
    "scalar": ("examples/scalar/scalar.toml", "0.5,1,2,4,8"),
    "double-integrator": ("examples/double-integrator/double-integrator.toml", "0.25,0.5,1,1.5,2"),
    "planar-double-integrator": ("examples/planar-double-integrator/planar-double-integrator.toml",
                                 "0.25,0.5,1,2"),
    "cart-pole": ("examples/cart-pole/cart-pole.toml", "0.02,0.05,0.1,0.2"),
    "acc": ("examples/acc/acc.toml", "0.1,0.2,0.5,1,2"),
}
DURATION = {"acc": "30"}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("designs", nargs="*", help="a subset of the names above")
    args = p.parse_args()
    for name in args.designs or SWEEPS:
        design, periods = SWEEPS[name]
        print(f"\n### {name}\n", flush=True)
        cli(["-q", "sweep", str(ROOT / design), "--planner-periods", periods, "--workers", str(args.workers),
             "--simulate", "--duration", DURATION.get(name, "5"), "-o", str(HERE / f"{name}.json"),
             "--plot", str(HERE / "figures" / f"{name}.png")])


if __name__ == "__main__":
    main()
