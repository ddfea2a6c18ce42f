"""Figures of closed-loop runs (PNG, matplotlib's Agg backend; no screen needed).

``states_figure`` compares the states of several runs (the paper's Figure 3),
``inputs_figure`` shows the high-level input v (piecewise constant), the
low-level input u and their sum (Figure 4), ``constraint_figure`` one state
against its bound (Figure 5: theta and |theta| <= 0.78), and
``error_figure`` h_e(x - x_bar) (Property 2) over time. ``design_figures`` is the
set the commands write for a design: states, inputs, h_e, and a constraint zoom
where a run comes within 10 % of a bound of X_d.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from mrverify.io import atomic_open  # noqa: E402

_STYLES = ("-", "--", "-.", ":", (0, (5, 1)), (0, (3, 1, 1, 1)))


def _save(fig, path: str | Path) -> Path:
    path = Path(path)
    with atomic_open(path, "wb") as fh:
        fig.savefig(fh, format="png", dpi=130, bbox_inches="tight")
    plt.close(fig)
    return path


def states_figure(runs: Mapping[str, object], path: str | Path, *, title: str = "") -> Path:
    """One panel per state, one line per run (label -> Trajectory)."""
    first = next(iter(runs.values()))
    n = len(first.states)
    fig, axes = plt.subplots(n, 1, figsize=(7, 1.9 * n), sharex=True)
    axes = np.atleast_1d(axes)
    for (label, tr), style in zip(runs.items(), _STYLES * 4, strict=False):
        for i, ax in enumerate(axes):
            ax.plot(tr.t, tr.x[:, i], linestyle=style, label=label)
    for i, ax in enumerate(axes):
        ax.set_ylabel(first.states[i])
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    if title:
        axes[0].set_title(title)
    return _save(fig, path)


def inputs_figure(tr, path: str | Path, *, title: str = "") -> Path:
    """High-level v (red, held over each planner period), low-level u (blue), total w."""
    d = len(tr.inputs)
    fig, axes = plt.subplots(d, 1, figsize=(7, 2.6 * d), sharex=True, squeeze=False)
    for j in range(d):
        ax = axes[j, 0]
        ax.step(tr.t, tr.v[:, j], where="post", color="tab:red", label="v (high level)")
        ax.plot(tr.t, tr.u[:, j], color="tab:blue", lw=0.8, label="u (low level)")
        ax.plot(tr.t, tr.w[:, j], color="k", lw=0.6, alpha=0.6, label="w = u + v")
        ax.set_ylabel(tr.inputs[j])
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[-1, 0].set_xlabel("t [s]")
    if title:
        axes[0, 0].set_title(title)
    return _save(fig, path)


def constraint_figure(runs: Mapping[str, object], state: str, bound: float, path: str | Path, *,
                      title: str = "") -> Path:
    """One state of several runs against |state| <= bound, with a zoom on the closest approach."""
    fig, (ax, zoom) = plt.subplots(1, 2, figsize=(11, 3.6), gridspec_kw={"width_ratios": [3, 2]})
    peak_t, peak = 0.0, -np.inf
    for (label, tr), style in zip(runs.items(), _STYLES * 4, strict=False):
        i = tr.states.index(state)
        for a in (ax, zoom):
            a.plot(tr.t, tr.x[:, i], linestyle=style, label=label)
        j = int(np.argmax(np.abs(tr.x[:, i])))
        if abs(tr.x[j, i]) > peak:
            peak, peak_t, sign = abs(tr.x[j, i]), float(tr.t[j]), np.sign(tr.x[j, i])
    for a in (ax, zoom):
        a.axhline(bound, color="k", lw=1)
        a.axhline(-bound, color="k", lw=1)
        a.set_xlabel("t [s]")
        a.grid(alpha=0.3)
    ax.set_ylabel(state)
    if np.isfinite(peak):
        span = max(0.1 * bound, 1.5 * abs(peak - bound))
        zoom.set_xlim(max(0.0, peak_t - 0.25), peak_t + 0.25)
        centre = sign * bound
        zoom.set_ylim(centre - span, centre + span)
        zoom.set_title("zoom on the closest approach to the bound", fontsize=9)
    zoom.legend(loc="best", fontsize=7)
    if title:
        ax.set_title(title)
    return _save(fig, path)


def error_figure(tr, path: str | Path, *, title: str = "") -> Path:
    """h_e(x - x_bar) over time: Property 2 holds while it stays >= 0."""
    fig, ax = plt.subplots(figsize=(7, 2.8))
    ax.plot(tr.t, tr.h_e, lw=0.8)
    ax.axhline(0.0, color="k", lw=1)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("h_e(x - x_bar)")
    ax.grid(alpha=0.3)
    if title:
        ax.set_title(title)
    return _save(fig, path)


def design_figures(runs: Mapping[str, object], design, directory: str | Path, *,
                   stem: str) -> list[Path]:
    """States, inputs (first run), error and, when X_d bounds a state, the constraint figure."""
    directory = Path(directory)
    first = next(iter(runs.values()))
    out = [states_figure(runs, directory / f"{stem}_states.png", title=design.name),
           inputs_figure(first, directory / f"{stem}_inputs.png", title=design.name)]
    if np.any(np.isfinite(first.h_e)) and not np.all(np.isnan(first.gamma)):
        out.append(error_figure(first, directory / f"{stem}_h_e.png", title=design.name))
    for i, name in enumerate(design.states):
        only_i = [r for r in range(len(design.X_d.b))
                  if design.X_d.A[r, i] != 0 and np.count_nonzero(design.X_d.A[r]) == 1]
        if not only_i:
            continue
        bound = float(np.min(design.X_d.b[only_i] / np.abs(design.X_d.A[only_i, i])))
        closest = max(float(np.max(np.abs(tr.x[:, i]))) for tr in runs.values())
        if closest >= 0.9 * bound:  # a zoom on the constraint only where a run comes close
            out.append(constraint_figure(runs, name, bound, directory / f"{stem}_{name}.png",
                                         title=design.name))
    return out


def tube_sections_figure(sections: Mapping[str, list], axes: tuple[str, str], path: str | Path, *,
                         bounds: Mapping[str, float] | None = None, title: str = "") -> Path:
    """Planar projections of the tube sets E_1..E_N (:func:`mrverify.tube.sections.tube_sections`),
    one colour per label, E_N drawn solid; ``bounds`` draws ``|x| <= b`` for either axis."""
    fig, ax = plt.subplots(figsize=(6.0, 5.0))
    for (label, polys), colour in zip(sections.items(), plt.rcParams["axes.prop_cycle"].by_key()["color"],
                                      strict=False):
        for k, V in enumerate(polys[1:], start=1):
            closed = np.vstack([V, V[:1]])
            last = k == len(polys) - 1
            ax.plot(closed[:, 0], closed[:, 1], color=colour, lw=1.6 if last else 0.5,
                    alpha=1.0 if last else 0.5, label=f"{label}: E_{k}" if last else None)
    for name, b in (bounds or {}).items():
        if name == axes[0]:
            ax.axvline(b, color="k", ls=":"), ax.axvline(-b, color="k", ls=":")
        elif name == axes[1]:
            ax.axhline(b, color="k", ls=":"), ax.axhline(-b, color="k", ls=":")
    ax.set_xlabel(axes[0]), ax.set_ylabel(axes[1]), ax.legend(loc="best", fontsize=8)
    ax.set_title(title, fontsize=9)
    return _save(fig, path)
