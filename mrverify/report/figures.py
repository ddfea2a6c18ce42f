"""The report's figures: matplotlib (Agg) drawn to PNG and embedded as ``data:`` URIs.

Each function takes plain float data (built by :mod:`mrverify.report.sections`
from the certificate) and returns a :class:`Figure` (the URI, its alternative
text and a caption). No figure decides anything: the verdicts are the checker's.
"""

from __future__ import annotations

import base64
import io
import logging
from dataclasses import dataclass

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.patches import FancyBboxPatch, Polygon, Rectangle  # noqa: E402

__all__ = ["Figure", "VERDICT_COLOURS", "REASON_COLOURS", "claim_graph", "state_sets",
           "error_sets", "tube_supports", "tree_leaves", "witness_segment", "trajectory"]

logger = logging.getLogger(__name__)

#: Fill colour per verdict (the claims table uses the same).
VERDICT_COLOURS = {"proved": "#a5d6a7", "failed": "#ef9a9a", "inconclusive": "#ffe082",
                   "rejected": "#b39ddb", "withheld": "#e0e0e0"}
#: Fill colour per reason a leaf of the bisection tree closed.
REASON_COLOURS = {"u": "#66bb6a", "gain": "#26a69a", "sign": "#42a5f5", "outside_S_e": "#bdbdbd",
                  "outside_S_x": "#8d6e63", "open": "#e53935"}
DPI = 90


@dataclass(frozen=True)
class Figure:
    """One embedded image: ``uri`` (``data:image/png;base64,...``), ``alt``, ``caption``."""

    uri: str
    alt: str
    caption: str


def _png(fig, alt: str, caption: str) -> Figure:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return Figure("data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii"),
                  alt, caption)


def claim_graph(nodes: list[dict], edges: list[tuple[str, str]]) -> Figure:
    """The claim graph, layered by dependency depth (a claim right of what it rests on).

    ``nodes``: dicts with ``id``, ``verdict``, ``method``, ``seconds``, ``caveats`` (a count).
    ``edges``: (dependency, claim) pairs.
    """
    deps: dict[str, list[str]] = {n["id"]: [] for n in nodes}
    for d, c in edges:
        deps[c].append(d)
    depth: dict[str, int] = {}

    def level(c: str, seen: tuple = ()) -> int:
        if c not in depth:
            depth[c] = 0 if not deps[c] or c in seen else 1 + max(
                level(d, seen + (c,)) for d in deps[c])
        return depth[c]

    for n in nodes:
        level(n["id"])
    layers: dict[int, list[dict]] = {}
    for n in nodes:
        layers.setdefault(depth[n["id"]], []).append(n)
    tall = max(len(v) for v in layers.values())
    width, height = 3.4, 1.25
    fig, ax = plt.subplots(figsize=(max(8.0, 3.3 * len(layers)), max(3.0, 1.05 * tall + 0.6)))
    pos = {}
    for lv, members in layers.items():
        top = (tall - len(members)) / 2
        for r, n in enumerate(members):
            pos[n["id"]] = (lv * (width + 1.2), -(top + r) * (height + 0.25))
    for d, c in edges:
        (x0, y0), (x1, y1) = pos[d], pos[c]
        ax.annotate("", xy=(x1, y1 + height / 2), xytext=(x0 + width, y0 + height / 2),
                    arrowprops={"arrowstyle": "->", "color": "#607d8b", "lw": 0.8,
                                "shrinkA": 2, "shrinkB": 2})
    for n in nodes:
        x, y = pos[n["id"]]
        ax.add_patch(FancyBboxPatch((x, y), width, height, boxstyle="round,pad=0.02",
                                    fc=VERDICT_COLOURS.get(n["verdict"], "#ffffff"), ec="#37474f",
                                    lw=0.8))
        method = n["method"] if len(n["method"]) <= 34 else n["method"][:33] + "…"
        caveats = f"{n['caveats']} taken on trust" if n["caveats"] else "nothing taken on trust"
        ax.text(x + 0.08, y + height - 0.12, n["id"], fontsize=9, fontweight="bold", va="top")
        ax.text(x + 0.08, y + height - 0.42, f"{n['verdict']} · {n['seconds']:.3f} s",
                fontsize=8, va="top")
        ax.text(x + 0.08, y + height - 0.68, method, fontsize=6.5, va="top", color="#263238")
        ax.text(x + 0.08, y + height - 0.93, caveats, fontsize=6.5, va="top", color="#455a64")
    xs = [p[0] for p in pos.values()]
    ys = [p[1] for p in pos.values()]
    ax.set_xlim(min(xs) - 0.2, max(xs) + width + 0.2)
    ax.set_ylim(min(ys) - 0.2, max(ys) + height + 0.2)
    ax.axis("off")
    handles = [Rectangle((0, 0), 1, 1, fc=c, ec="#37474f") for c in VERDICT_COLOURS.values()]
    ax.legend(handles, list(VERDICT_COLOURS), loc="upper left", bbox_to_anchor=(0, -0.01),
              ncol=len(VERDICT_COLOURS), fontsize=8, frameon=False)
    return _png(fig, "claim graph",
                "Claims layered by dependency depth (an arrow points from a claim to one that "
                "rests on it), coloured by the checker's verdict; each box gives the method, the "
                "checker's time and the number of items the checker says the claim takes on trust.")


def _poly(ax, verts, **kw) -> None:
    if verts is None or len(verts) == 0:
        return
    if len(verts) < 3:
        ax.plot(verts[:, 0], verts[:, 1], marker="o", **{k: v for k, v in kw.items()
                                                         if k in ("color", "lw", "label")})
        return
    ax.add_patch(Polygon(verts, closed=True, **kw))


def state_sets(names: tuple[str, str] | tuple[str], sets: dict, note: str) -> Figure:
    """X_d ∩ S_x, the tightened sets per k, X_F and X_F tightened by E_N.

    ``sets`` (2-D): ``X``, ``X_F``, ``X_F_N`` vertex arrays or None, ``X_k`` a list of them.
    (1-D): the same keys with ``(lo, hi)`` intervals.
    """
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    cmap = plt.get_cmap("viridis")
    tight = sets["X_k"]
    if len(names) == 2:
        _poly(ax, sets["X"], fc="#eceff1", ec="#37474f", lw=1.5, label="X_d ∩ S_x")
        for k, v in enumerate(tight):
            _poly(ax, v, fill=False, ec=cmap(k / max(1, len(tight) - 1)), lw=1.0, zorder=3,
                  label=f"tightened, k = {k}" if k in (0, len(tight) - 1) else None)
        _poly(ax, sets["X_F"], fc="#90caf9", ec="#1565c0", alpha=0.3, lw=1.2, label="X_F")
        _poly(ax, sets["X_F_N"], fill=False, ec="#0d47a1", ls="--", lw=1.2, zorder=4,
              label="X_F tightened by E_N")
        ax.set_xlabel(names[0])
        ax.set_ylabel(names[1])
        ax.autoscale_view()
    else:
        rows = [("X_d ∩ S_x", sets["X"], "#90a4ae")]
        rows += [(f"k = {k}", v, cmap(k / max(1, len(tight) - 1))) for k, v in enumerate(tight)]
        rows += [("X_F", sets["X_F"], "#1565c0"), ("X_F ⊖ E_N", sets["X_F_N"], "#0d47a1")]
        for r, (_label, iv, colour) in enumerate(rows):
            if iv is not None:
                ax.plot(iv, [r, r], color=colour, lw=6, solid_capstyle="butt")
        ax.set_yticks(range(len(rows)), [r[0] for r in rows])
        ax.invert_yaxis()
        ax.set_xlabel(names[0])
    ax.grid(alpha=0.3)
    if len(names) == 2:
        ax.legend(fontsize=7, loc="best")
    title = " × ".join(names)
    ax.set_title(f"state sets on {title}", fontsize=10)
    return _png(fig, f"state sets on {title}", note)


def error_sets(names: tuple[str, ...], s_e, s_e_bar, note: str) -> Figure:
    """S_e (an ellipse or an interval, or None) and S_e_bar (vertices or an interval)."""
    fig, ax = plt.subplots(figsize=(5.2, 4.4))
    if len(names) == 2:
        _poly(ax, s_e_bar, fc="#fff3e0", ec="#e65100", lw=1.3, label="S_e_bar")
        if s_e is not None:
            ax.plot(s_e[:, 0], s_e[:, 1], color="#1b5e20", lw=1.5, label="S_e")
        ax.set_xlabel(names[0])
        ax.set_ylabel(names[1])
        ax.set_aspect("equal", adjustable="datalim")
        ax.autoscale_view()
        ax.legend(fontsize=8)
    else:
        for r, (_label, iv, colour) in enumerate((("S_e", s_e, "#1b5e20"),
                                                 ("S_e_bar", s_e_bar, "#e65100"))):
            if iv is not None:
                ax.plot(iv, [r, r], color=colour, lw=6, solid_capstyle="butt")
        ax.set_yticks([0, 1], ["S_e", "S_e_bar"])
        ax.set_ylim(-0.5, 1.5)
        ax.set_xlabel(names[0])
    ax.grid(alpha=0.3)
    title = " × ".join(names)
    ax.set_title(f"error sets on {title}", fontsize=10)
    return _png(fig, f"error sets on {title}", note)


def tube_supports(series: list[tuple[str, list[float]]]) -> Figure:
    """s_k(c) against k, one line per tightened direction."""
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for label, s in series:
        ax.plot(range(len(s)), s, marker=".", lw=1.0, label=label if len(series) <= 12 else None)
    ax.set_xlabel("step k")
    ax.set_ylabel("support s_k(c) (units of the row)")
    ax.grid(alpha=0.3)
    if len(series) <= 12:
        ax.legend(fontsize=7, ncol=2)
    ax.set_title(f"tube supports, {len(series)} directions", fontsize=10)
    return _png(fig, "tube supports over k",
                "The stated support s_k(c) of the tube E_k along each tightening direction "
                "(a row of X, of V through K, or of X_F), for k = 0..N; the checker verified "
                "s_k(c) >= h(E_k, c) for each.")


def tree_leaves(names: tuple[str, str], boxes: np.ndarray, reasons: list[str], total: int,
                title: str, limits: np.ndarray | None = None) -> Figure:
    """Leaf boxes of a bisection tree projected on two variables, coloured by reason.

    ``boxes``: (m, 2, 2) of [[lo_i, hi_i], [lo_j, hi_j]]; the largest are drawn first.
    ``limits`` (2, 2): the axes' extent (default: the boxes'); boxes too small to see at
    that scale are also marked at their centre.
    """
    fig, ax = plt.subplots(figsize=(6.4, 5.0))
    area = (boxes[:, 0, 1] - boxes[:, 0, 0]) * (boxes[:, 1, 1] - boxes[:, 1, 0])
    order = np.argsort(-area, kind="stable")
    by_reason: dict[str, list] = {}
    for idx in order:
        b = boxes[idx]
        by_reason.setdefault(reasons[idx], []).append(
            Rectangle((b[0, 0], b[1, 0]), b[0, 1] - b[0, 0], b[1, 1] - b[1, 0]))
    for reason, patches in by_reason.items():
        colour = REASON_COLOURS.get(reason, "#9e9e9e")
        ax.add_collection(PatchCollection(patches, fc=colour, ec="#263238", lw=0.2,
                                          alpha=0.9 if reason == "open" else 0.45))
    if limits is None:
        limits = np.array([[boxes[:, 0, 0].min(), boxes[:, 0, 1].max()],
                           [boxes[:, 1, 0].min(), boxes[:, 1, 1].max()]])
    else:
        span = np.maximum(limits[:, 1] - limits[:, 0], 1e-300)
        small = ((boxes[:, 0, 1] - boxes[:, 0, 0]) < 0.01 * span[0]) | (
            (boxes[:, 1, 1] - boxes[:, 1, 0]) < 0.01 * span[1])
        if small.any():
            centre = boxes[small].mean(axis=2)
            colours = [REASON_COLOURS.get(r, "#9e9e9e") for r, s in zip(reasons, small,
                                                                       strict=True) if s]
            ax.scatter(centre[:, 0], centre[:, 1], s=14, c=colours, edgecolors="#263238",
                       linewidths=0.4, zorder=3)
    ax.set_xlim(*limits[0])
    ax.set_ylim(*limits[1])
    ax.set_xlabel(names[0])
    ax.set_ylabel(names[1])
    handles = [Rectangle((0, 0), 1, 1, fc=REASON_COLOURS.get(r, "#9e9e9e"), ec="#263238")
               for r in by_reason]
    ax.legend(handles, [f"{r} ({len(p)})" for r, p in by_reason.items()], fontsize=7,
              loc="upper left", bbox_to_anchor=(1.01, 1.0))
    drawn = len(reasons)
    count = f"{drawn} leaves" if drawn == total else f"{drawn} of {total} leaves (decimated)"
    ax.set_title(f"{title}: {count}", fontsize=10)
    return _png(fig, f"{title} leaves", f"{title}: the leaves projected on {names[0]} × "
                f"{names[1]}, coloured by the reason each closed (open: nothing claimed there); "
                f"{count} drawn.")


def witness_segment(label: str, t: np.ndarray, psi: np.ndarray, a: np.ndarray,
                    row: str) -> Figure:
    """psi and L_g h (the row's a) along a witness segment z(t) = z0 + t (z1 - z0)."""
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    ax.plot(t, psi, color="#c62828", label="psi")
    ax.axhline(0.0, color="#212121", lw=0.6)
    ax.set_xlabel("t along the segment z0 + t (z1 - z0)")
    ax.set_ylabel(f"psi of row {row}", color="#c62828")
    ax.grid(alpha=0.3)
    right = ax.twinx()       # a is often orders of magnitude smaller than psi
    right.plot(t, a, color="#1565c0", label="a = L_g h")
    right.axhline(0.0, color="#1565c0", lw=0.6, ls=":")
    right.set_ylabel("a = L_g h", color="#1565c0")
    lines = ax.get_lines()[:1] + right.get_lines()[:1]
    ax.legend(lines, [ln.get_label() for ln in lines], fontsize=8)
    ax.set_title(f"{label}: row {row}", fontsize=10)
    return _png(fig, f"{label} psi and a along the segment",
                f"{label}: psi and a (L_g h) of row {row} along the segment (floats, for "
                "reading; the checker proved a changes sign with psi < 0 on the segment).")


def trajectory(title: str, t: np.ndarray, x: np.ndarray, names: tuple[str, ...],
               first: float | None, constraint: str) -> Figure:
    """A replayed counterexample's states against time, with its first crossing marked."""
    n = x.shape[1]
    fig, axes = plt.subplots(n, 1, figsize=(6.4, 1.6 * n + 0.6), sharex=True, squeeze=False)
    for i, ax in enumerate(axes[:, 0]):
        ax.plot(t, x[:, i], lw=1.0, color="#37474f")
        ax.set_ylabel(names[i], fontsize=8)
        ax.grid(alpha=0.3)
        if first is not None:
            ax.axvline(first, color="#c62828", lw=1.0, ls="--")
    axes[-1, 0].set_xlabel("time t (s)")
    axes[0, 0].set_title(title, fontsize=10)
    where = f"first crossing at t = {first:g} s" if first is not None else "no crossing time"
    return _png(fig, title, f"{title}: states of the replayed trial; violated constraint "
                f"{constraint}, {where} (dashed line). Simulation: evidence, not proof.")
