"""The sweep's table (text), its JSON and its figure (which claims hold at which rates)."""

from __future__ import annotations

from pathlib import Path

from mrverify.certify import claims as claim_table
from mrverify.errors import ClaimStatus
from mrverify.sweep import SweepResult

__all__ = ["labels", "sweep_json", "sweep_plot", "sweep_table"]

def labels() -> dict[str, str]:
    """The column of each claim: its label in the generator's claim table (the columns are
    the certificate's claims, in its order).

    Examples
    --------
    >>> labels()["terminal_set_rpi"], labels()["theorem_1_sampled_data"]
    ('X_F RPI', 'thm1 sampled')
    """
    return {s.id: s.label or s.id for s in claim_table.CLAIMS}


def _rate(T) -> str:
    return f"{1 / float(T):g} Hz"


def sweep_table(result: SweepResult) -> str:
    """A Markdown table, one row per (T, dt), then the two answers."""
    ids, names = list(result.claim_ids), labels()
    head = ["T [s]", "planner", "dt [s]"] + [names.get(c, c) for c in ids]
    if result.simulated:
        head.append("simulated")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in result.rows:
        cells = [str(r.planner_period), _rate(r.planner_period), str(r.low_level_period)]
        cells += [r.status.get(c, "-") for c in ids] if not r.error else ["-"] * len(ids)
        if result.simulated:
            verdict = "-" if r.simulated_safe is None else ("safe" if r.simulated_safe else "violated")
            if r.planner_failures:
                verdict += f" ({r.planner_failures} planner fallbacks)"
            cells.append(verdict)
        lines.append("| " + " | ".join(cells) + " |")
        if r.error:
            lines.append(f"|  | {r.error} |")
    T = result.slowest_proved()
    lines.append("")
    lines.append(f"slowest planner period with theorem_1 proved: "
                 f"{'none' if T is None else f'{T} s ({_rate(T)})'}")
    if result.simulated:
        S = result.slowest_safe_in_simulation()
        lines.append(f"slowest planner period whose simulated run kept Properties 1-4: "
                     f"{'none' if S is None else f'{S} s ({_rate(S)})'} (one run each: evidence, not proof)")
    return "\n".join(lines) + "\n"


def sweep_json(result: SweepResult) -> dict:
    T, S = result.slowest_proved(), result.slowest_safe_in_simulation()
    return {
        "design": result.design,
        "claims": list(result.claim_ids),
        "rows": [{"planner_period": str(r.planner_period), "low_level_period": str(r.low_level_period),
                  "claims": r.status, "simulated_safe": r.simulated_safe, "simulation_note": r.simulation_note,
                  "planner_failures": r.planner_failures,
                  "error": r.error or None} for r in result.rows],
        "slowest_planner_period_theorem_1_proved": None if T is None else str(T),
        "slowest_planner_period_simulated_safe": None if S is None else str(S),
    }


def sweep_plot(result: SweepResult, path: str | Path) -> Path:
    """A grid: one column per (T, dt), one row per claim (and the simulation), coloured by status."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.colors import ListedColormap

    from mrverify.io import atomic_open

    code = {ClaimStatus.PROVED: 2, ClaimStatus.FAILED: 0, ClaimStatus.INCONCLUSIVE: 1}
    ids, names = list(result.claim_ids), labels()
    ylabels = [names.get(c, c) for c in ids] + (["simulated safe"] if result.simulated else [])
    grid = np.full((len(ylabels), len(result.rows)), np.nan)
    for j, r in enumerate(result.rows):
        for i, c in enumerate(ids):
            grid[i, j] = code.get(r.status.get(c, ""), np.nan)
        if result.simulated and r.simulated_safe is not None:
            grid[-1, j] = 2 if r.simulated_safe else 0
    fig, ax = plt.subplots(figsize=(1.2 + 0.9 * len(result.rows), 0.45 * len(ylabels) + 1.5))
    ax.imshow(grid, cmap=ListedColormap(["#d62728", "#bbbbbb", "#2ca02c"]), vmin=0, vmax=2, aspect="auto")
    ax.set_yticks(range(len(ylabels)), ylabels)
    ax.set_xticks(range(len(result.rows)),
                  [f"T={r.planner_period}\ndt={r.low_level_period}" for r in result.rows], fontsize=8)
    ax.set_title(f"{result.design}: green proved / safe, red failed / violated, grey inconclusive")
    out = Path(path)
    with atomic_open(out, "wb") as fh:
        fig.savefig(fh, format="png", dpi=120, bbox_inches="tight")
    plt.close(fig)
    return out
