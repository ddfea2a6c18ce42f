"""``mrverify sets DESIGN``: the computed sets, as a table or as JSON (docs/cli.md)."""

from __future__ import annotations

import logging
import math
import sys
from pathlib import Path

import numpy as np

from mrverify.commands._outputs import check_output_file
from mrverify.design import load_design
from mrverify.errors import SetResult, UnsupportedDesign, UsageError
from mrverify.io import atomic_write_text, json_text

logger = logging.getLogger(__name__)


def _finite(obj):
    """Replace non-finite floats by None so the JSON is standard."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    return obj


def sets_json(ds) -> dict:
    """The keys (docs/cli.md) of ``mrverify sets --format json`` (plus extras)."""
    d = ds.design
    rpi = ds.terminal
    X_F = None
    if rpi.set is not None and rpi.result is SetResult.CONVERGED:
        X_F = {"A": np.asarray(rpi.set.A).tolist(), "b": np.asarray(rpi.set.b).tolist(),
               "bounded": bool(rpi.bounded)}
    out = {
        "design": {"name": d.name, "path": d.path, "sha256": d.sha256},
        "states": list(d.states),
        "inputs": list(d.inputs),
        "planner_period": ds.period,
        "A_bar": ds.A_bar.tolist(),
        "B_bar": ds.B_bar.tolist(),
        "K": ds.K.tolist(),
        "K_source": d.gain.source,
        "A_K": ds.A_K.tolist(),
        "spectral_radius": ds.spectral_radius,
        "S_e": {"kind": d.S_e.kind, "h_e": str(d.S_e.h_e),
                "Q_e": None if d.S_e.Q_e is None else d.S_e.Q_e.tolist()},
        "S_e_outer": {"A": np.asarray(ds.S_e_outer.A).tolist(), "b": np.asarray(ds.S_e_outer.b).tolist(),
                      "kind": d.S_e_outer.kind},
        "tube": ds.tube_table(),
        "tightened": {
            "state_A": ds.state_rows.tolist(), "state_b": ds.state_rhs.tolist(),
            "input_A": ds.input_rows.tolist(), "input_b": ds.input_rhs.tolist(),
            "terminal_A": None if ds.terminal_rows is None else ds.terminal_rows.tolist(),
            "terminal_b": None if ds.terminal_rhs is None else ds.terminal_rhs.tolist(),
            "empty": [{"kind": e.kind, "k": e.k, "rows": list(e.rows), "reason": e.reason}
                      for e in ds.empty],
        },
        "X_F": X_F,
        "X_F_status": rpi.status,
        "X_F_iterations": rpi.iterations,
    }
    if X_F is None:
        out["X_F_reason"] = rpi.reason
    else:
        out["X_F_note"] = rpi.reason
    return _finite(out)


def _fmt(x: float) -> str:
    return f"{x:10.4g}"


def _matrix(name: str, M: np.ndarray) -> list[str]:
    body = np.array2string(np.asarray(M), precision=6, suppress_small=False, max_line_width=100)
    pad = " " * (len(name) + 5)
    return [f"  {name} = " + body.splitlines()[0]] + [pad + ln for ln in body.splitlines()[1:]]


def _row_label(a: np.ndarray, names: list[str]) -> str:
    """``a'x`` in words: ``theta``, ``-theta``, ``0.5 p_x - theta``."""
    terms = []
    for c, nm in zip(a.tolist(), names, strict=True):
        if c == 0:
            continue
        mag = "" if abs(c) == 1 else f"{abs(c):.4g} "
        terms.append(("-" if c < 0 else "+") + " " + mag + nm)
    if not terms:
        return "0"
    text = " ".join(terms)
    return text[2:] if text.startswith("+ ") else "-" + text[2:]


def _rhs_table(title: str, rows: np.ndarray, rhs: np.ndarray, names: list[str]) -> list[str]:
    """One line per constraint row: its label, then b_k for k = 0..N."""
    if rows.shape[0] == 0:
        return [f"  {title.rstrip(':')}: none"]
    labels = [_row_label(a, names) + " <=" for a in rows]
    width = max(len(lb) for lb in labels)
    head = " " * (width + 2) + "".join(f"{'k=' + str(k):>10}" for k in range(rhs.shape[0]))
    return [f"  {title}", "  " + head] + [
        f"    {lb:<{width}}" + "".join(_fmt(v) for v in rhs[:, i]) for i, lb in enumerate(labels)]


def sets_table(ds) -> str:
    """A human-readable summary: the model, the tube, the tightened right-hand sides, X_F."""
    d = ds.design
    states, inputs = list(d.states), list(d.inputs)
    lines = [f"design {d.name}  ({d.path})",
             f"  planner period T = {ds.period} s, horizon N = {ds.horizon}",
             f"  states {states}, inputs {inputs}"]
    lines += _matrix("A_bar", ds.A_bar) + _matrix("B_bar", ds.B_bar)
    lines += _matrix("K", ds.K) + [f"      (paper convention, v = v_bar + K x; {d.gain.source})"]
    lines += _matrix("A_K", ds.A_K)
    lines += [f"  spectral radius of A_K = {ds.spectral_radius:.6g}",
              f"  S_e: {d.S_e.kind}; S_e_bar: {d.S_e_outer.kind} with {ds.S_e_outer.n_facets} facets"
              + (" (its bounding box, not used: the tube uses the ellipsoid S_e itself)"
                 if d.S_e_outer.kind == "exact" else "")]
    tube = ds.tube_table()
    names = states + [f"K.{u}" for u in inputs]
    lines.append("")
    lines.append("  support of the tube E_k (along +e_i; last columns: K E_k along +e_j)")
    lines.append("   k " + "".join(f"{n:>10}" for n in names))
    for k in range(tube["N"] + 1):
        row = tube["state_support_pos"][k] + tube["input_support"][k]
        lines.append(f"  {k:2d} " + "".join(_fmt(v) for v in row))
    lines.append("")
    lines += _rhs_table("tightened state constraints (X_d ∩ S_x) ⊖ E_k, right-hand sides:",
                        ds.state_rows, ds.state_rhs, states)
    lines += _rhs_table("tightened input constraints V ⊖ K E_k on v_k + K x_k, right-hand sides:",
                        ds.input_rows, ds.input_rhs, inputs)
    if ds.empty:
        for e in ds.empty:
            lines.append(f"  EMPTY tightened {e.kind} set at k = {e.k}: {e.reason}")
    else:
        lines.append("  tightened constraints: nonempty for k = 0..N")
    rpi = ds.terminal
    ok = rpi.set is not None and rpi.result is SetResult.CONVERGED
    lines.append(f"  terminal set X_F: {rpi.status} after {rpi.iterations} iterations"
                 + (f", {rpi.set.n_facets} facets, {'bounded' if rpi.bounded else 'unbounded'}"
                    if ok else ""))
    lines.append(f"    {rpi.reason}")
    return "\n".join(lines) + "\n"


def output_format(fmt: str | None, output: str | None) -> str:
    """``--format`` as given, else inferred from ``-o``'s extension (``.json``: json).

    Raises
    ------
    UsageError
        When ``-o`` ends in ``.json`` but ``--format table`` was asked for.
    """
    is_json = output is not None and Path(output).suffix.lower() == ".json"
    if fmt is None:
        return "json" if is_json else "table"
    if fmt == "table" and is_json:
        raise UsageError(f"-o {output}: the extension says JSON but --format table was asked "
                         "for; expected --format json, or a file name without .json")
    return fmt


def run_sets(args) -> int:
    from mrverify.tube.sets_for_design import compute_sets

    fmt = output_format(args.format, args.output)
    check_output_file(args.output, "-o")
    export = getattr(args, "export", None)
    minkowski = bool(getattr(args, "export_minkowski", False))
    if minkowski and export is None:
        raise UsageError("--export-minkowski: expected it with --export FILE.mat|FILE.json")
    if export is not None:
        from mrverify.commands.sets_export import export_format, export_sets

        export_format(export)
        check_output_file(export, "--export")
    design = load_design(args.design)
    if minkowski and design.S_e_outer.kind == "exact":
        raise UsageError(f"{args.design}: --export-minkowski needs a polytopic S_e_outer; "
                         "expected kind box, polytope or given, got \"exact\"")
    try:
        ds = compute_sets(design)
    except UnsupportedDesign as exc:
        raise UsageError(f"{args.design}: {exc}") from None
    if export is not None:
        export_sets(ds, export, minkowski=minkowski)
        logger.info("exported every set to %s", export)
    text = json_text(sets_json(ds), indent=1) if fmt == "json" else sets_table(ds)
    if args.output:
        atomic_write_text(args.output, text)
        logger.info("wrote %s", args.output)
    else:
        sys.stdout.write(text)
    return 0
