"""`mrverify certify` of chains of n states: seconds and the longest number in the certificate.

    python benchmarks/bench_chains.py [N ...]      (default 4 8 12)

The two families of ``examples/chains/make_chain.py``: the integrator chain (x_i' = x_{i+1})
and the coupled stable chain (x_i' = -x_i + x_{i+1}), one input on the last state, the
planner's gain by discrete LQR, S_e semi-axes 1e-4. Per n and family: the wall time of one
`certify` (and of `check` on its certificate), the statuses of the tube and of the terminal
set, and the most digits (numerator and denominator) of any rational in the certificate.
The loader's state cap (mrverify/design/limits.py) is lifted for n above it, for the
measurement only.

Measured on the 2-core development machine with other jobs running (seconds):

    chain        n  certify s  exit  check s  check    tube           X_F  facets  max digits
    integrator   4        1.7     1      0.1      1  proved        proved      50         106
    coupled      4        2.5     1      0.3      1  proved        proved      10         116
    integrator   8        8.2     1      0.7      1  proved        proved     264         117
    coupled      8        4.2     1      0.2      1  proved        proved      40         128
    integrator  12       49.7     1      3.1      1  proved        proved     672         131
    coupled     12       10.9     1      1.5      1  proved        proved     118         142

Before the rationals were rounded at each step, `certify` of the integrator chain of 8 took
43 s here and wrote numbers of up to 5,483 digits (the terminal set's rows C_i Ã^j, exact);
on a similar chain a number passed Python's 4,300-digit limit and the writer failed (exit 4).
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import json
import re
import sys
import tempfile
import time
from pathlib import Path

import mrverify.design.limits as limits
from mrverify.cli import main as cli

CHAINS = Path(__file__).resolve().parents[1] / "examples" / "chains"
RATIONAL = re.compile(r"-?\d+(/\d+)?")


def _make_chain():
    spec = importlib.util.spec_from_file_location("make_chain", CHAINS / "make_chain.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def digits(node) -> int:
    """The most digits of any rational ``p/q`` text in a JSON tree."""
    if isinstance(node, dict):
        return max((digits(v) for v in node.values()), default=0)
    if isinstance(node, list):
        return max((digits(v) for v in node), default=0)
    if isinstance(node, str) and RATIONAL.fullmatch(node):
        return sum(c.isdigit() for c in node)
    return 0


def measure(kind: str, n: int, tmp: Path) -> dict:
    design = tmp / f"{kind}-{n}.toml"
    design.write_text(_make_chain().chain_toml(kind, n))
    out = tmp / f"{kind}-{n}.json"
    with contextlib.redirect_stdout(io.StringIO()):      # the claim tables: only the row here
        t0 = time.perf_counter()
        code = cli(["-q", "certify", str(design), "-o", str(out)])
        t1 = time.perf_counter()
        check = cli(["-q", "check", str(out)])
        t2 = time.perf_counter()
    cert = json.loads(out.read_text())
    status = {c["id"]: c["status"] for c in cert["claims"]}
    return {"kind": kind, "n": n, "certify_s": t1 - t0, "exit": code, "check_s": t2 - t1,
            "check_exit": check, "tube": status["tube"], "X_F": status["terminal_set_rpi"],
            "facets": len((cert["data"].get("X_F") or {}).get("A", [])),
            "max_digits": digits(cert)}


def main(argv: list[str]) -> None:
    ns = [int(a) for a in argv] or [4, 8, 12]
    limits.LIMITS["states"] = max(limits.LIMITS["states"], *ns)
    print(f"{'chain':<11}{'n':>3}{'certify s':>11}{'exit':>6}{'check s':>9}{'check':>7}"
          f"{'tube':>8}{'X_F':>14}{'facets':>8}{'max digits':>12}")
    with tempfile.TemporaryDirectory() as d:
        for n in ns:
            for kind in ("integrator", "coupled"):
                r = measure(kind, n, Path(d))
                print(f"{r['kind']:<11}{r['n']:>3}{r['certify_s']:>11.1f}{r['exit']:>6}"
                      f"{r['check_s']:>9.1f}{r['check_exit']:>7}{r['tube']:>8}{r['X_F']:>14}"
                      f"{r['facets']:>8}{r['max_digits']:>12}", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
