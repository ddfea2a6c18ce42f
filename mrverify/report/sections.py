"""What the report shows of a certificate the checker accepted: figures and tables.

Everything is read from the certificate's JSON (the data the checker has just
verified) and converted to floats for drawing only. A section that cannot be
drawn for a certificate (no terminal set, an error set given by an expression,
a claim without evidence) says so instead of failing the report.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

from mrverify.report import figures
from mrverify.report.geometry import interval, project_ellipsoid, project_polytope
from mrverify.report.rationals import matrix, polytope, short, to_float, vector

__all__ = ["Section", "MAX_LEAVES", "set_sections", "state_sets", "assumption2_sections",
           "choose_pairs"]

logger = logging.getLogger(__name__)

#: Most leaves drawn per tree; larger trees are decimated (every open leaf kept first).
MAX_LEAVES = 4000


@dataclass
class Section:
    """A titled part of the report: paragraphs, tables (header, rows) and figures."""

    title: str
    anchor: str
    paragraphs: list[str] = field(default_factory=list)
    #: (header, rows) or (header, rows, attributes per row)
    tables: list[tuple] = field(default_factory=list)
    figures: list[figures.Figure] = field(default_factory=list)


def _claim(cert: dict, cid: str) -> dict | None:
    return next((c for c in cert["claims"] if c["id"] == cid), None)


def _tightening(cert: dict) -> dict[tuple[str, int], np.ndarray]:
    """(set, row) -> the stated supports s_0..s_N of the tube claim (floats)."""
    tube = _claim(cert, "tube")
    out = {}
    for d in (tube or {}).get("evidence", {}).get("directions", []) or []:
        out[(d["source"]["set"], int(d["source"]["row"]))] = vector(d["support"])
    return out


def choose_pairs(cert: dict) -> list[tuple[int, int]]:
    """The projections drawn: the first two states, and the pair where the tightening binds most.

    A row a' x <= b of X or of X_F binds by s_N(a) / |b| (the share of its bound the tube
    takes at the horizon); a state's score is the largest such share over the rows, weighted
    by |a_i| / sum |a|. The pair is the two states of highest score.
    """
    n = len(cert["data"]["states"])
    if n < 2:
        return [(0, 0)]
    pairs = [(0, 1)]
    tight = _tightening(cert)
    score = np.zeros(n)
    for key in ("X", "X_F"):
        rows = polytope(cert["data"][key], n)
        if rows is None:
            continue
        for r, (a, b) in enumerate(zip(*rows, strict=True)):
            s = tight.get((key, r))
            if s is None or not np.any(a) or b == 0:
                continue
            share = s[-1] / abs(b)
            score = np.maximum(score, share * np.abs(a) / np.abs(a).sum())
    if score.max() > 0:
        best = tuple(sorted(int(i) for i in np.argsort(-score, kind="stable")[:2]))
        if best != (0, 1):
            pairs.append(best)
    return pairs


def _draw_set(a, b, pair, lower, upper):
    i, j = pair
    if i == j:
        return interval(a, b, i, lower, upper)
    return project_polytope(a, b, i, j, lower, upper)


def state_sets(cert: dict, pair: tuple[int, int]) -> dict:
    """The drawn state sets on ``pair`` (``(i, i)``: intervals of x_i), within D.

    Keys: ``X`` (X_d ∩ S_x), ``X_k`` (the tightened sets {a' x <= b - s_k(a)}, k = 0..N),
    ``X_F`` and ``X_F_N`` (X_F tightened by s_N); each vertices, an interval or ``None``.
    """
    data = cert["data"]
    n = len(data["states"])
    lower, upper = vector(data["domain"]["lower"]), vector(data["domain"]["upper"])
    x, xf = polytope(data["X"], n), polytope(data["X_F"], n)
    tight = _tightening(cert)
    sets: dict = {"X": None, "X_F": None, "X_F_N": None, "X_k": []}
    if x is not None:
        a, b = x
        sets["X"] = _draw_set(a, b, pair, lower, upper)
        for k in range(int(data["horizon"]) + 1):
            bk = np.array([b[r] - tight[("X", r)][k] if ("X", r) in tight else b[r]
                           for r in range(len(b))])
            sets["X_k"].append(_draw_set(a, bk, pair, lower, upper))
    if xf is not None:
        h, hv = xf
        sets["X_F"] = _draw_set(h, hv, pair, lower, upper)
        hn = np.array([hv[r] - tight[("X_F", r)][-1] if ("X_F", r) in tight else hv[r]
                       for r in range(len(hv))])
        sets["X_F_N"] = _draw_set(h, hn, pair, lower, upper)
    return sets


def set_sections(cert: dict) -> list[Section]:
    """The sets (X_d ∩ S_x, the tightened sets per k, X_F, S_e, S_e_bar) and the tube."""
    data = cert["data"]
    names = tuple(data["states"])
    n = len(names)
    xf = polytope(data["X_F"], n)
    tight = _tightening(cert)
    horizon = int(data["horizon"])
    sec = Section("Sets", "sets", paragraphs=[
        f"{n} state{'s' if n != 1 else ''}, horizon N = {horizon}. State sets are drawn within the verification "
        "domain D (an unbounded set is clipped to it); projections are computed with one LP per "
        "direction of the plane, in floats, for drawing only."])
    for pair in choose_pairs(cert):
        shown = (names[pair[0]],) if pair[0] == pair[1] else (names[pair[0]], names[pair[1]])
        sets = state_sets(cert, pair)
        empty = [k for k, v in enumerate(sets["X_k"]) if v is None]
        note = (f"X_d ∩ S_x (data.X), the tightened sets {{a' x <= b - s_k(a)}} for k = 0..{horizon} "
                "(outlines, light to dark), X_F and X_F tightened by E_N, projected on "
                + " × ".join(shown) + ".")
        if empty:
            note += f" Empty or unbounded within D at k = {', '.join(map(str, empty))}."
        if xf is None:
            note += " The certificate states no terminal set X_F."
        sec.figures.append(figures.state_sets(shown, sets, note))
        s_e = None
        if data.get("Q_e") is not None:
            q = matrix(data["Q_e"])
            if pair[0] == pair[1]:
                r = float(np.sqrt(np.linalg.inv(q)[pair[0], pair[0]]))
                s_e = (-r, r)
            else:
                s_e = project_ellipsoid(q, *pair)
        g = polytope(data["S_e_outer"], n)
        s_e_bar = _draw_set(g[0], g[1], pair, None, None) if g is not None else None
        err = tuple("e_" + s for s in shown)
        note = ("S_e = {e : e' Q_e e <= 1} and its outer polytope S_e_bar = {G e <= g}, "
                "projected on " + " × ".join(err) + ".")
        if data.get("Q_e") is None:
            note += " S_e is given by an expression h_e and is not drawn."
        sec.figures.append(figures.error_sets(err, s_e, s_e_bar, note))
    tube = Section("Tube", "tube")
    if tight:
        series = [(f"{s} row {r}", list(v)) for (s, r), v in sorted(tight.items())]
        tube.figures.append(figures.tube_supports(series))
        rows = [[f"{s} row {r}", f"{v[0]:.6g}", f"{v[-1]:.6g}"]
                for (s, r), v in sorted(tight.items())]
        tube.tables.append((["direction", "s_0", f"s_N (N = {horizon})"], rows))
    else:
        tube.paragraphs.append("The tube claim carries no supports (no evidence).")
    return [sec, tube]


# ---------------------------------------------------------------- Assumption 2

def _leaves(tree: list[dict]) -> tuple[list[list[list[str]]], list[str], dict[int, int]]:
    """Leaf boxes and reasons of a preorder tree, and the split count per variable."""
    boxes, reasons, splits = [], [], {}
    for node in tree:
        if "leaf" in node:
            boxes.append(node["box"])
            reasons.append(node["leaf"])
        else:
            splits[int(node["split"])] = splits.get(int(node["split"]), 0) + 1
    return boxes, reasons, splits


def _decimate(count: int, reasons: list[str]) -> list[int]:
    """Indices of the leaves drawn: all when at most :data:`MAX_LEAVES`, else every open
    leaf (up to the limit) and an even stride through the others."""
    if count <= MAX_LEAVES:
        return list(range(count))
    opened = [i for i, r in enumerate(reasons) if r == "open"][:MAX_LEAVES]
    rest = [i for i, r in enumerate(reasons) if r != "open"]
    room = MAX_LEAVES - len(opened)
    if room > 0 and rest:
        step = len(rest) / room
        opened += [rest[int(k * step)] for k in range(room)]
    return sorted(opened)


def _tree_figure(tree: list[dict], variables: list[str], title: str) -> figures.Figure | None:
    boxes, reasons, splits = _leaves(tree)
    if not boxes:
        return None
    return _boxes_figure(boxes, reasons, splits, variables, title)


def _boxes_figure(boxes: list, reasons: list[str], splits: dict[int, int], variables: list[str],
                  title: str, root: list | None = None) -> figures.Figure:
    """Boxes (rational strings) projected on the two most split variables, decimated; with
    ``root`` (the root box) drawn at its scale, on the two variables where the boxes'
    centres spread most across it."""
    dims = len(boxes[0])
    if root is not None and not splits:
        lo = np.array([to_float(r[0]) for r in root])
        width = np.maximum(np.array([to_float(r[1]) for r in root]) - lo, 1e-300)
        centres = np.array([[(to_float(b[0]) + to_float(b[1])) / 2 for b in box]
                            for box in boxes[:MAX_LEAVES]])
        spread = (centres.max(axis=0) - centres.min(axis=0)) / width
        splits = {i: float(v) for i, v in enumerate(spread)}
    order = sorted(range(dims), key=lambda i: (-splits.get(i, 0), i))
    pair = sorted(order[:2]) if dims >= 2 else [0]
    keep = _decimate(len(boxes), reasons)
    arr = np.zeros((len(keep), 2, 2))
    for m, idx in enumerate(keep):
        box = boxes[idx]
        arr[m, 0] = [to_float(box[pair[0]][0]), to_float(box[pair[0]][1])]
        arr[m, 1] = ([to_float(box[pair[1]][0]), to_float(box[pair[1]][1])] if len(pair) == 2
                     else [0.0, 1.0])
    names = (variables[pair[0]] if pair[0] < len(variables) else f"z_{pair[0]}",
             (variables[pair[1]] if pair[1] < len(variables) else f"z_{pair[1]}")
             if len(pair) == 2 else "(one variable)")
    limits = None
    if root is not None:
        limits = np.array([[to_float(root[pair[0]][0]), to_float(root[pair[0]][1])],
                           [to_float(root[pair[1]][0]), to_float(root[pair[1]][1])]
                           if len(pair) == 2 else [0.0, 1.0]])
    logger.info("report: drawing %d of %d leaves of %s", len(keep), len(boxes), title)
    return figures.tree_leaves(names, arr, [reasons[i] for i in keep], len(boxes), title, limits)


def _degree(basis: list[list[int]]) -> int:
    return max((sum(m) for m in basis), default=0)


def _sos_table(sos: dict) -> tuple[list[str], list[list[str]]]:
    rows = []
    for r in sos.get("rows", []):
        mult = r.get("multipliers", [])
        rows.append([r["row"], str(len(r["sigma0"]["basis"])), str(2 * _degree(r["sigma0"]["basis"])),
                     ", ".join(f"{m['g']} ({len(m['basis'])}×{len(m['basis'])})" for m in mult)
                     or "none", str(len(r.get("lambda", [])))])
    return (["row", "sigma0 basis size", "sigma0 degree", "multipliers (Gram size)",
             "lambda terms"], rows)


def _parse(text: str, variables: list[str]):
    import sympy

    symbols = {v: sympy.Symbol(v) for v in variables}
    return sympy.parse_expr(text, local_dict=symbols, evaluate=True)


def _witness(label: str, w: dict, cond: dict, section: Section) -> None:
    """A point witness as a table of psi and a per row; a segment also as a figure."""
    import sympy

    variables = cond["variables"]
    syms = [sympy.Symbol(v) for v in variables]
    rows = cond.get("rows", [])
    if w["kind"] == "point":
        z = vector(w["z"])
        section.tables.append((["variable", f"{label} z"],
                               [[v, f"{x:.6g}"] for v, x in zip(variables, z, strict=False)]))
        vals = []
        for r in rows:
            subs = dict(zip(syms, z, strict=False))
            psi = float(_parse(r["psi"], variables).evalf(subs=subs))
            a = [float(_parse(t, variables).evalf(subs=subs)) for t in r["a"]]
            vals.append([r["name"], f"{psi:.6g}", ", ".join(f"{x:.6g}" for x in a)])
        section.tables.append((["row", "psi at z", "a = L_g h at z"], vals))
        return
    z0, z1 = vector(w["z0"]), vector(w["z1"])
    section.tables.append((["variable", f"{label} z0", "z1"],
                           [[v, f"{a:.6g}", f"{b:.6g}"]
                            for v, a, b in zip(variables, z0, z1, strict=False)]))
    row = next((r for r in rows if r["name"] == w["row"]), None)
    if row is None:
        return
    t = np.linspace(0.0, 1.0, 201)
    zs = z0[None, :] + t[:, None] * (z1 - z0)[None, :]
    psi_f = sympy.lambdify(syms, _parse(row["psi"], variables), "numpy")
    a_f = sympy.lambdify(syms, _parse(row["a"][0], variables), "numpy")
    psi = np.broadcast_to(np.asarray(psi_f(*zs.T), dtype=float), t.shape)
    a = np.broadcast_to(np.asarray(a_f(*zs.T), dtype=float), t.shape)
    section.figures.append(figures.witness_segment(label, t, psi, a, w["row"]))


def assumption2_sections(cert: dict) -> list[Section]:
    """Assumption 2 (tree, SOS, witnesses), its envelope and the sampled-data margin."""
    out = []
    claim = _claim(cert, "assumption_2")
    ev = (claim or {}).get("evidence") or {}
    sec = Section("Assumption 2", "assumption-2")
    cond = ev.get("condition")
    if claim is None or not ev:
        sec.paragraphs.append("The claim carries no evidence"
                              + (f": {claim['remaining']}" if claim and claim.get("remaining")
                                 else "."))
        out.append(sec)
    else:
        variables = cond["variables"] if cond else []
        if cond:
            sec.paragraphs.append(f"Variables: {', '.join(variables)}; rows: "
                                  f"{', '.join(r['name'] for r in cond['rows'])}.")
        if ev.get("counts"):
            counts = ev["counts"]
            sec.tables.append((list(counts), [[str(v) for v in counts.values()]]))
        if ev.get("tree"):
            fig = _tree_figure(ev["tree"], variables, "Assumption 2 bisection tree")
            if fig:
                sec.figures.append(fig)
        if ev.get("open_region"):
            region = ev["open_region"]
            sec.paragraphs.append(f"Open region: {len(region)} boxes where the bisection did "
                                  "not close.")
            if not ev.get("tree"):
                sec.figures.append(_boxes_figure(region, ["open"] * len(region), {}, variables,
                                                 "open region", cond.get("box") if cond else None))
        if ev.get("sos"):
            sos = ev["sos"]
            sec.paragraphs.append(f"SOS proof over {', '.join(sos.get('variables', []))}: u has "
                                  f"{len(sos.get('u', []))} terms of degree at most "
                                  f"{max((sum(t[0]) for t in sos.get('u', [])), default=0)}"
                                  f"; {len(sos.get('denominators') or [])} rows with a "
                                  f"denominator; trig bounds: "
                                  f"{', '.join(sorted(sos.get('trig_box') or {})) or 'none'}.")
            sec.tables.append(_sos_table(sos))
        for key, label in (("witness", "witness"), ("at_rest_witness", "at-rest witness")):
            if ev.get(key) and cond:
                _witness(label, ev[key], cond, sec)
        if ev.get("domain"):
            sec.paragraphs.append(f"Domain: {ev['domain'].get('holds')} "
                                  f"({ev['domain'].get('reason', '')}).")
        out.append(sec)
    env = _claim(cert, "assumption_2_envelope")
    if env is not None:
        eev = env.get("evidence") or {}
        esec = Section("Assumption 2 envelope", "envelope")
        esec.tables.append((["quantity", "value"], [
            ["scaled variables", ", ".join(eev.get("scaled", [])) or "—"],
            ["s (largest scaling shown to hold)", short(eev.get("s_proved"))],
            ["s (least scaling refuted or not decided)", short(eev.get("s_failed"))],
            ["refuted at s", short((eev.get("refuted") or {}).get("s"))]]))
        if eev.get("ranges"):
            esec.tables.append((["variable", "range at s"], [
                [k, f"[{short(v[0])}, {short(v[1])}]"] for k, v in eev["ranges"].items()]))
        tree = (eev.get("proof") or {}).get("tree")
        if tree:
            ec = eev.get("condition") or {}
            fig = _tree_figure(tree, ec.get("variables", []), "envelope bisection tree")
            if fig:
                esec.figures.append(fig)
        if eev.get("witness") and eev.get("condition"):
            _witness("envelope witness", eev["witness"], eev["condition"], esec)
        out.append(esec)
    sd = _claim(cert, "sampled_data")
    if sd is not None:
        sev = sd.get("evidence") or {}
        ssec = Section("Sampled data", "sampled-data")
        if not sev:
            ssec.paragraphs.append("No evidence" + (f": {sd['remaining']}"
                                                    if sd.get("remaining") else "."))
        else:
            ssec.tables.append((["quantity", "value"], [
                ["low-level period dt", short(sev.get("dt"))], ["u_max", short(sev.get("u_max"))],
                ["cells per side", str(sev.get("cells"))],
                ["nu per row", ", ".join(f"{k}: {short(q)}" for k, q in
                                          (sev.get("nu") or {}).items()) or "—"],
                ["low-level margin", short(sev.get("low_level_margin"))]]))
            if sev.get("tree") and cond:
                fig = _tree_figure(sev["tree"], cond["variables"], "sampled-data tree")
                if fig:
                    ssec.figures.append(fig)
        out.append(ssec)
    return out
