"""Figures of closed-loop runs (PNG, matplotlib's Agg backend; no screen needed).

``states_figure`` compares the states of several runs (the paper's Figure 3),
``inputs_figure`` shows the high-level input v (piecewise constant), the
low-level input u and their sum (Figure 4), ``constraint_figure`` one state
against its bound (Figure 5: theta and |theta| <= 0.78), and
``error_figure`` h_e(x - x_bar) (Property 2) over time. ``design_figures`` is the
set the commands write for a design: states, inputs, h_e, and a constraint zoom
where a run comes within 10 % of a bound of X_d.

Every axis names its unit in brackets (:func:`units`), every panel of a bounded
state or input draws the constraint's bounds and the tube-tightened bounds as
horizontal lines (:func:`state_bounds`, :func:`input_bounds`), and the planner's
resets t_k are marked by thin vertical lines. Each ``*_figure`` function has a
``draw_*`` twin that returns the matplotlib figure instead of writing it.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from mrverify.errors import MrverifyError  # noqa: E402
from mrverify.io import atomic_open  # noqa: E402

logger = logging.getLogger(__name__)

_STYLES = ("-", "--", "-.", ":", (0, (5, 1)), (0, (3, 1, 1, 1)))

#: SI units of the paper's Segway (states p_x, v_x, theta, omega; input w, the motor voltage)
SEGWAY_UNITS = {"p_x": "m", "v_x": "m/s", "theta": "rad", "omega": "rad/s", "w": "V"}
#: units of the state and input names of the shipped designs, where the name says it
NAME_UNITS = {"p": "m", "p_x": "m", "p_y": "m", "z": "m", "dz": "m", "v": "m/s", "v_x": "m/s",
              "v_y": "m/s", "dv": "m/s", "theta": "rad", "omega": "rad/s", "F": "N",
              "a": "m/s²", "a_x": "m/s²", "a_y": "m/s²"}
#: the unit shown where neither the design nor the name gives one
NO_UNIT = "-"
#: the label of the reset markers' legend entry
RESET_LABEL = "planner reset t_k"


def units(design=None, names: Sequence[str] = ()) -> dict[str, str]:
    """The unit of every state and input of ``design`` (and of ``names``), by name.

    A design may give its own (a mapping ``design.units``, or ``design.extra["units"]``);
    otherwise the Segway's states and input take the paper's SI units, and other names
    the unit their name implies (:data:`NAME_UNITS`), else :data:`NO_UNIT`.
    """
    states = tuple(getattr(design, "states", ()) or ())
    inputs = tuple(getattr(design, "inputs", ()) or ())
    every = (*states, *inputs, *names)
    given = getattr(design, "units", None) or (getattr(design, "extra", None) or {}).get("units") or {}
    segway = set(SEGWAY_UNITS) - {"w"} <= set(states or names)
    out = {}
    for name in every:
        if name in given:
            out[name] = str(given[name])
        elif segway and name in SEGWAY_UNITS:
            out[name] = SEGWAY_UNITS[name]
        else:
            out[name] = NAME_UNITS.get(name, NO_UNIT)
    return out


def axis_label(name: str, unit_map: Mapping[str, str] | None = None) -> str:
    """``"theta [rad]"``: a name and its unit in brackets."""
    unit = (unit_map or {}).get(name) or units(names=(name,))[name]
    return f"{name} [{unit}]"


@dataclass(frozen=True)
class Bounds:
    """Bounds of one state or input: the constraint's and the tightened ones.

    Attributes
    ----------
    lower, upper : float
        The constraint's bounds (``-inf``/``inf`` where there is none).
    tightened : tuple of (label, lower, upper)
        Tube-tightened bounds, for example ``("X_d ⊖ E_N", -0.34, 0.34)``.
    label : str
        The name of the constraint set in the legend (``"X_d"``, ``"V"``).
    """

    lower: float = -np.inf
    upper: float = np.inf
    tightened: tuple[tuple[str, float, float], ...] = field(default_factory=tuple)
    label: str = "bound"

    def values(self) -> list[float]:
        """Every finite bound value (the constraint's first, then the tightened ones)."""
        vals = [self.lower, self.upper] + [v for _, lo, hi in self.tightened for v in (lo, hi)]
        return [float(v) for v in vals if np.isfinite(v)]


def _box_of(A: np.ndarray, b: np.ndarray, i: int) -> tuple[float, float]:
    """The bounds on coordinate ``i`` of the rows ``A x <= b`` that involve ``x_i`` alone."""
    A, b = np.atleast_2d(np.asarray(A, float)), np.asarray(b, float).reshape(-1)
    lo, hi = -np.inf, np.inf
    for row, rhs in zip(A, b, strict=True):
        if row[i] == 0 or np.count_nonzero(row) != 1:
            continue
        if row[i] > 0:
            hi = min(hi, rhs / row[i])
        else:
            lo = max(lo, rhs / row[i])
    return float(lo), float(hi)


def _tightened(design, kind: str) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """``(label, rows, rhs)`` of the tightened constraints at k = 1 and k = N (empty when the
    tube cannot be computed, for example with a non-affine h_x)."""
    from mrverify.tube.sets_for_design import compute_sets

    try:
        ds = compute_sets(design)
    except MrverifyError as exc:
        logger.info("figures: no tightened bounds drawn (%s)", exc)
        return []
    rows, rhs = (ds.state_rows, ds.state_rhs) if kind == "state" else (ds.input_rows, ds.input_rhs)
    N = rhs.shape[0] - 1
    name = "X_d" if kind == "state" else "V"
    return [(f"{name} ⊖ E_{k}" if kind == "state" else f"{name} ⊖ K E_{k}", rows, rhs[k])
            for k in sorted({min(1, N), N})]


def state_bounds(design, *, tightened: bool = True) -> dict[str, Bounds]:
    """Per state of ``design`` bounded by X_d (or X_c), its bounds and the tube-tightened
    bounds of (X_d ∩ S_x) ⊖ E_k at k = 1 and k = N."""
    tight = _tightened(design, "state") if tightened else []
    out = {}
    for i, name in enumerate(design.states):
        lo, hi = _box_of(design.X_d.A, design.X_d.b, i)
        label = "X_d"
        if not (np.isfinite(lo) or np.isfinite(hi)):
            lo, hi = _box_of(design.X_c.A, design.X_c.b, i)
            label = "X_c"
        lines = tuple((lab, *_box_of(rows, rhs, i)) for lab, rows, rhs in tight)
        lines = tuple(t for t in lines if np.isfinite(t[1]) or np.isfinite(t[2]))
        if np.isfinite(lo) or np.isfinite(hi) or lines:
            out[name] = Bounds(lo, hi, lines, label)
    return out


def input_bounds(design) -> dict[str, Bounds]:
    """Per input bounded by V, its bounds (on the applied planner input v) and V ⊖ K E_k."""
    tight = _tightened(design, "input")
    out = {}
    for j, name in enumerate(design.inputs):
        lo, hi = _box_of(design.V.A, design.V.b, j)
        lines = tuple((lab, *_box_of(rows, rhs, j)) for lab, rows, rhs in tight)
        lines = tuple(t for t in lines if np.isfinite(t[1]) or np.isfinite(t[2]))
        if np.isfinite(lo) or np.isfinite(hi) or lines:
            out[name] = Bounds(lo, hi, lines, "V")
    return out


def draw_bound_lines(ax, b: Bounds | None, *, legend: bool = True) -> None:
    """Horizontal lines at the bounds (solid black) and the tightened bounds (grey, dashed)."""
    if b is None:
        return
    first = True
    for v in (b.lower, b.upper):
        if np.isfinite(v):
            ax.axhline(v, color="k", lw=1.0, label=b.label if first and legend else None)
            first = False
    for (label, lo, hi), style in zip(b.tightened, ("--", ":", "-."), strict=False):
        first = True
        for v in (lo, hi):
            if np.isfinite(v):
                ax.axhline(v, color="0.45", lw=0.9, ls=style, label=label if first and legend else None)
                first = False


def draw_reset_lines(ax, resets: Sequence[float] | None, *, legend: bool = True) -> None:
    """Thin vertical lines at the planner's resets t_k."""
    if resets is None or len(resets) == 0:
        return
    for i, t in enumerate(resets):
        ax.axvline(float(t), color="tab:purple", lw=0.5, alpha=0.35,
                   label=RESET_LABEL if i == 0 and legend else None)


def _resets_of(runs: Mapping[str, object]) -> np.ndarray | None:
    """The planner times of the proposed strategy's run (else of the first run)."""
    chosen = next((tr for label, tr in runs.items() if label.startswith("proposed")),
                  next(iter(runs.values())))
    plan_t = getattr(chosen, "plan_t", None)
    return None if plan_t is None else np.asarray(plan_t, float)


def _save(fig, path: str | Path) -> Path:
    path = Path(path)
    with atomic_open(path, "wb") as fh:
        fig.savefig(fh, format="png", dpi=130, bbox_inches="tight")
    plt.close(fig)
    return path


def draw_states(runs: Mapping[str, object], *, title: str = "", unit_map: Mapping[str, str] | None = None,
                bounds: Mapping[str, Bounds] | None = None, resets: Sequence[float] | None = None):
    """The figure of :func:`states_figure`."""
    first = next(iter(runs.values()))
    n = len(first.states)
    unit_map = unit_map or units(names=first.states)
    resets = _resets_of(runs) if resets is None else resets
    fig, axes = plt.subplots(n, 1, figsize=(7, 1.9 * n), sharex=True)
    axes = np.atleast_1d(axes)
    for (label, tr), style in zip(runs.items(), _STYLES * 4, strict=False):
        for i, ax in enumerate(axes):
            ax.plot(tr.t, tr.x[:, i], linestyle=style, label=label)
    for i, ax in enumerate(axes):
        name = first.states[i]
        draw_bound_lines(ax, (bounds or {}).get(name))
        draw_reset_lines(ax, resets, legend=i == 0)
        ax.set_ylabel(axis_label(name, unit_map))
        ax.grid(alpha=0.3)
    handles = {}
    for ax in axes:                      # one legend: the runs, the bound lines, the resets
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(lab, h)
    axes[0].legend(handles.values(), handles.keys(), loc="best", fontsize=7)
    axes[-1].set_xlabel("t [s]")
    if title:
        axes[0].set_title(title)
    return fig


def states_figure(runs: Mapping[str, object], path: str | Path, *, title: str = "",
                  unit_map: Mapping[str, str] | None = None, bounds: Mapping[str, Bounds] | None = None,
                  resets: Sequence[float] | None = None) -> Path:
    """One panel per state, one line per run (label -> Trajectory), with the state's bounds,
    its tightened bounds and the planner's resets (default: the proposed run's t_k)."""
    return _save(draw_states(runs, title=title, unit_map=unit_map, bounds=bounds, resets=resets), path)


def draw_inputs(tr, *, title: str = "", unit_map: Mapping[str, str] | None = None,
                bounds: Mapping[str, Bounds] | None = None, resets: Sequence[float] | None = None):
    """The figure of :func:`inputs_figure`."""
    d = len(tr.inputs)
    unit_map = unit_map or units(names=(*tr.states, *tr.inputs))
    resets = getattr(tr, "plan_t", None) if resets is None else resets
    fig, axes = plt.subplots(d, 1, figsize=(7, 2.6 * d), sharex=True, squeeze=False)
    for j in range(d):
        ax = axes[j, 0]
        ax.step(tr.t, tr.v[:, j], where="post", color="tab:red", label="v (high level)")
        ax.plot(tr.t, tr.u[:, j], color="tab:blue", lw=0.8, label="u (low level)")
        ax.plot(tr.t, tr.w[:, j], color="k", lw=0.6, alpha=0.6, label="w = u + v")
        draw_bound_lines(ax, (bounds or {}).get(tr.inputs[j]))
        draw_reset_lines(ax, resets)
        ax.set_ylabel(axis_label(tr.inputs[j], unit_map))
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=7)
    axes[-1, 0].set_xlabel("t [s]")
    if title:
        axes[0, 0].set_title(title)
    return fig


def inputs_figure(tr, path: str | Path, *, title: str = "", unit_map: Mapping[str, str] | None = None,
                  bounds: Mapping[str, Bounds] | None = None, resets: Sequence[float] | None = None) -> Path:
    """High-level v (red, held over each planner period), low-level u (blue), total w, with
    V's bounds on v, V ⊖ K E_k, and the planner's resets."""
    return _save(draw_inputs(tr, title=title, unit_map=unit_map, bounds=bounds, resets=resets), path)


def draw_constraint(runs: Mapping[str, object], state: str, bound: float | Bounds, *, title: str = "",
                    unit_map: Mapping[str, str] | None = None, resets: Sequence[float] | None = None):
    """The figure of :func:`constraint_figure`."""
    b = bound if isinstance(bound, Bounds) else Bounds(-float(bound), float(bound), (), "bound")
    first = next(iter(runs.values()))
    unit_map = unit_map or units(names=first.states)
    resets = _resets_of(runs) if resets is None else resets
    fig, (ax, zoom) = plt.subplots(1, 2, figsize=(11, 3.6), gridspec_kw={"width_ratios": [3, 2]})
    peak_t, peak, sign = 0.0, -np.inf, 1.0
    for (label, tr), style in zip(runs.items(), _STYLES * 4, strict=False):
        i = tr.states.index(state)
        for a in (ax, zoom):
            a.plot(tr.t, tr.x[:, i], linestyle=style, label=label)
        j = int(np.argmax(np.abs(tr.x[:, i])))
        if abs(tr.x[j, i]) > peak:
            peak, peak_t, sign = abs(tr.x[j, i]), float(tr.t[j]), np.sign(tr.x[j, i]) or 1.0
    for a in (ax, zoom):
        draw_bound_lines(a, b, legend=a is zoom)
        draw_reset_lines(a, resets, legend=a is zoom)
        a.set_xlabel("t [s]")
        a.set_ylabel(axis_label(state, unit_map))
        a.grid(alpha=0.3)
    edge = b.upper if sign > 0 else b.lower
    if np.isfinite(peak) and np.isfinite(edge):
        span = max(0.1 * abs(edge), 1.5 * abs(peak - abs(edge)))
        zoom.set_xlim(max(0.0, peak_t - 0.25), peak_t + 0.25)
        zoom.set_ylim(edge - span, edge + span)
        zoom.set_title("zoom on the closest approach to the bound", fontsize=9)
    zoom.legend(loc="best", fontsize=6)
    if title:
        ax.set_title(title)
    return fig


def constraint_figure(runs: Mapping[str, object], state: str, bound: float | Bounds, path: str | Path, *,
                      title: str = "", unit_map: Mapping[str, str] | None = None,
                      resets: Sequence[float] | None = None) -> Path:
    """One state of several runs against its bounds (``bound``: |state| <= bound, or a
    :class:`Bounds` with the tightened bounds), with a zoom on the closest approach."""
    return _save(draw_constraint(runs, state, bound, title=title, unit_map=unit_map, resets=resets), path)


def draw_error(tr, *, title: str = "", resets: Sequence[float] | None = None):
    """The figure of :func:`error_figure`."""
    resets = getattr(tr, "plan_t", None) if resets is None else resets
    fig, ax = plt.subplots(figsize=(7, 2.8))
    ax.plot(tr.t, tr.h_e, lw=0.8, label="h_e")
    ax.axhline(0.0, color="k", lw=1, label="h_e = 0 (boundary of S_e)")
    draw_reset_lines(ax, resets)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(f"h_e(x - x_bar) [{NO_UNIT}]")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=7)
    if title:
        ax.set_title(title)
    return fig


def error_figure(tr, path: str | Path, *, title: str = "", resets: Sequence[float] | None = None) -> Path:
    """h_e(x - x_bar) over time: Property 2 holds while it stays >= 0."""
    return _save(draw_error(tr, title=title, resets=resets), path)


def design_figures(runs: Mapping[str, object], design, directory: str | Path, *,
                   stem: str) -> list[Path]:
    """States, inputs (first run), error and, when X_d bounds a state, the constraint figure."""
    directory = Path(directory)
    first = next(iter(runs.values()))
    unit_map = units(design)
    sb = state_bounds(design)
    out = [states_figure(runs, directory / f"{stem}_states.png", title=design.name, unit_map=unit_map,
                         bounds=sb),
           inputs_figure(first, directory / f"{stem}_inputs.png", title=design.name, unit_map=unit_map,
                         bounds=input_bounds(design))]
    if np.any(np.isfinite(first.h_e)) and not np.all(np.isnan(first.gamma)):
        out.append(error_figure(first, directory / f"{stem}_h_e.png", title=design.name))
    for i, name in enumerate(design.states):
        lo, hi = _box_of(design.X_d.A, design.X_d.b, i)
        if not (np.isfinite(lo) or np.isfinite(hi)):
            continue
        bound = min(abs(v) for v in (lo, hi) if np.isfinite(v))
        closest = max(float(np.max(np.abs(tr.x[:, i]))) for tr in runs.values())
        if closest >= 0.9 * bound:  # a zoom on the constraint only where a run comes close
            out.append(constraint_figure(runs, name, sb.get(name, Bounds(-bound, bound, (), "X_d")),
                                         directory / f"{stem}_{name}.png", title=design.name,
                                         unit_map=unit_map))
    return out


def tube_sections_figure(sections: Mapping[str, list], axes: tuple[str, str], path: str | Path, *,
                         bounds: Mapping[str, float] | None = None, title: str = "",
                         unit_map: Mapping[str, str] | None = None) -> Path:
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
        label = f"|{name}| <= {b:g}"
        if name == axes[0]:
            ax.axvline(b, color="k", ls=":", label=label), ax.axvline(-b, color="k", ls=":")
        elif name == axes[1]:
            ax.axhline(b, color="k", ls=":", label=label), ax.axhline(-b, color="k", ls=":")
    unit_map = unit_map or units(names=axes)
    ax.set_xlabel(f"e_{axis_label(axes[0], unit_map)}"), ax.set_ylabel(f"e_{axis_label(axes[1], unit_map)}")
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title, fontsize=9)
    return _save(fig, path)
