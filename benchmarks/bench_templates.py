"""E_k of the Segway as polytopes: fixed template directions against the vertex-capped path.

    python benchmarks/bench_templates.py [--skip-capped]

For N = 10, 20, 50 on `segway-example1` (T = 0.5, its box S_e_bar): the time to get every
E_0..E_N as an H-polytope from the export's template directions (±e_i, the facets of
S_e_bar, the state rows; certified support sums, ``tube_support(..., sound=True)``), and
from ``tube_polytopes(..., max_vertices=300)``. Both are outer bounds of E_k; the table
also gives each one's half-width along theta at k = N.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from mrverify.commands.sets_export import template_directions
from mrverify.design import load_design
from mrverify.tube.sets_for_design import compute_sets
from mrverify.tube.tube import tube_polytopes, tube_support

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--skip-capped", action="store_true", help="time the template path only")
    args = p.parse_args()
    ds = compute_sets(load_design(ROOT / "examples" / "segway" / "example1.toml"))
    C = template_directions(ds)
    theta = np.eye(4)[2]
    print(f"{C.shape[0]} template directions")
    print("| N | templates [ms] | theta half-width | capped (300 vertices) [s] | theta half-width |")
    print("|---|---|---|---|---|")
    for N in (10, 20, 50):
        t0 = time.perf_counter()
        H = tube_support(ds.A_K, ds.W, C, N, sound=True)
        t_tpl = (time.perf_counter() - t0) * 1e3
        row = int(np.flatnonzero(np.all(np.abs(C - theta) < 1e-15, axis=1))[0])
        cells = [str(N), f"{t_tpl:.1f}", f"{H[N, row]:.4f}"]
        if args.skip_capped:
            cells += ["-", "-"]
        else:
            t0 = time.perf_counter()
            tube = tube_polytopes(ds.A_K, ds.W, N, max_vertices=300)
            t_cap = time.perf_counter() - t0
            cells += [f"{t_cap:.2f}", f"{tube.sets[N].support(theta):.4f}"]
        print("| " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
