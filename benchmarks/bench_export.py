"""Cost of the exported plan monitor per plan against the planner solve it guards.

Run from the repository root::

    python benchmarks/bench_export.py [--plans 200] [--reps 2000] [CERT ...]

For each certificate (default: every shipped one with ``theorem_1`` proved) the certified
runtime's planner (:func:`mrverify.runtime.load_certified`) solves the FTOCP from ``--plans``
seeded random states; the plans it returns are then decided by

* the exported C monitor (``mrverify export``, compiled with the system C compiler as the header
  says: C99, ``-O2``, no floating-point contraction), timed inside C over ``--reps`` passes
  (``clock_gettime``), so no foreign-call overhead is counted;
* the same through ctypes from Python (what a Python caller pays);
* the Python export (``--lang python``) and the runtime's monitor
  (:func:`mrverify.runtime.monitor.check_plan`).

The planner's time is the median wall time of ``planner.solve`` on the same states, measured in
the same run; the ratio is planner / C monitor.
"""

from __future__ import annotations

import argparse
import ctypes
import importlib.util
import json
import logging
import shutil
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CFLAGS = ["-std=c99", "-O2", "-ffp-contract=off", "-Wall", "-Wextra", "-Werror"]

_HARNESS = r"""
#define _POSIX_C_SOURCE 199309L
#include <time.h>
#include "mrverify_cert.h"

/* seconds per mrv_monitor call over reps passes of count plans; *accepted = plans accepted */
double mrv_bench(const double *xs, const double *vs, long count, long reps, long *accepted)
{
    struct timespec a, b;
    long r, i, acc = 0;
    double up;
    clock_gettime(CLOCK_MONOTONIC, &a);
    for (r = 0; r < reps; r++)
        for (i = 0; i < count; i++)
            acc += mrv_monitor(xs + i * MRV_N, vs + i * MRV_INPUTS * MRV_D, &up) == MRV_ACCEPT;
    clock_gettime(CLOCK_MONOTONIC, &b);
    *accepted = acc / reps;
    return ((double)(b.tv_sec - a.tv_sec) + 1e-9 * (double)(b.tv_nsec - a.tv_nsec))
           / ((double)reps * (double)count);
}
"""


def proved_certificates() -> list[Path]:
    out = []
    for path in sorted((ROOT / "certificates").glob("*.json")):
        if path.name == "schema.json":
            continue
        claims = {c["id"]: c for c in json.loads(path.read_text())["claims"]}
        if claims.get("theorem_1", {}).get("status") == "proved":
            out.append(path)
    return out


def _median_time(fn, items) -> float:
    times = []
    for item in items:
        tic = time.perf_counter()
        fn(*item)
        times.append(time.perf_counter() - tic)
    return statistics.median(times)


def bench(cert: Path, plans: int, reps: int, work: Path) -> dict:
    from mrverify.export import export_certificate
    from mrverify.runtime import load_certified
    from mrverify.runtime.monitor import check_plan

    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        raise SystemExit("no C compiler (cc or gcc): the C monitor cannot be measured")
    rt = load_certified(cert)
    t = rt.table
    export_certificate(cert, work / "c")
    export_certificate(cert, work / "py", lang="python")
    (work / "c" / "bench.c").write_text(_HARNESS)
    lib_path = work / "libbench.so"
    subprocess.run([cc, *CFLAGS, "-shared", "-fPIC", f"-I{work / 'c'}", "-o", str(lib_path),
                    str(work / "c" / "mrverify_cert.c"), str(work / "c" / "bench.c"), "-lm"],
                   check=True)
    lib = ctypes.CDLL(str(lib_path))
    dp = ctypes.POINTER(ctypes.c_double)
    lib.mrv_bench.argtypes = [dp, dp, ctypes.c_long, ctypes.c_long, ctypes.POINTER(ctypes.c_long)]
    lib.mrv_bench.restype = ctypes.c_double
    lib.mrv_monitor.argtypes = [dp, dp, dp]
    lib.mrv_monitor.restype = ctypes.c_long
    spec = importlib.util.spec_from_file_location("mrverify_cert_bench",
                                                  work / "py" / "mrverify_cert.py")
    py = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(py)

    rng = np.random.default_rng(0)
    states, found = [], []
    while len(found) < plans and len(states) < 20 * plans:
        x = rng.uniform(-0.5, 0.5, t.n)
        states.append(x)
        sol = rt.planner.solve(x)
        if sol.ok:
            found.append((x, np.array(sol.v, dtype=float)))
    solve = _median_time(lambda x: rt.planner.solve(x), [(x,) for x, _ in found])
    xs = np.ascontiguousarray(np.array([x for x, _ in found]))
    vs = np.ascontiguousarray(np.array([v for _, v in found]))
    acc = ctypes.c_long()
    c_inside = lib.mrv_bench(xs.ctypes.data_as(dp), vs.ctypes.data_as(dp), len(found), reps,
                             ctypes.byref(acc))
    up = ctypes.c_double()

    def via_ctypes(x, v):
        xa = np.ascontiguousarray(x)
        va = np.ascontiguousarray(v)
        return lib.mrv_monitor(xa.ctypes.data_as(dp), va.ctypes.data_as(dp), ctypes.byref(up))

    return {"certificate": cert.name, "n": t.n, "rows": len(t.rows), "plans": len(found),
            "accepted": acc.value, "solve": solve, "c": c_inside,
            "ctypes": _median_time(via_ctypes, found),
            "python_export": _median_time(py.monitor, found),
            "runtime": _median_time(lambda x, v: check_plan(t, x, v), found)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("certificates", nargs="*", type=Path)
    ap.add_argument("--plans", type=int, default=200)
    ap.add_argument("--reps", type=int, default=2000)
    args = ap.parse_args()
    logging.basicConfig(level=logging.WARNING)
    certs = args.certificates or proved_certificates()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for i, cert in enumerate(certs):
            work = Path(tmp) / str(i)
            work.mkdir()
            rows.append(bench(cert, args.plans, args.reps, work))
    head = (f"{'certificate':28s} {'n':>2s} {'rows':>5s} {'plans':>5s} {'planner solve':>14s} "
            f"{'C monitor':>10s} {'via ctypes':>11s} {'Python export':>14s} {'runtime':>9s} "
            f"{'solve / C':>10s}")
    print(head)
    print("-" * len(head))
    for r in rows:
        print(f"{r['certificate']:28s} {r['n']:2d} {r['rows']:5d} {r['plans']:5d} "
              f"{r['solve'] * 1e6:11.1f} us {r['c'] * 1e6:7.2f} us {r['ctypes'] * 1e6:8.2f} us "
              f"{r['python_export'] * 1e6:11.1f} us {r['runtime'] * 1e6:6.1f} us "
              f"{r['solve'] / r['c']:9.0f}x")
    print("(medians per plan; the C monitor timed inside C over the same plans; "
          "plans the C monitor accepted: "
          + ", ".join(f"{r['accepted']}/{r['plans']}" for r in rows) + ")")


if __name__ == "__main__":
    main()
