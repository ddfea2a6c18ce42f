"""``mrverify sets DESIGN --export FILE.mat|FILE.json``: every set as an H-representation.

The file holds S_e_bar, each tube set E_k (k = 0..N), the tightened state and input
constraints for each k, and X_F, each as ``{A, b}`` with ``{x : A x <= b}``:

- ``.mat`` (``scipy.io.savemat``, MATLAB 5 format; ``b`` as a column) for MPT3::

      d = load('sets.mat');
      S = Polyhedron('A', d.S_e_bar.A, 'b', d.S_e_bar.b);
      E3 = Polyhedron('A', d.E{4}.A, 'b', d.E{4}.b);     % E_3 (cells count from 1)

- ``.json`` (schema ``mrverify-sets/1``), every number a double written to round trip.

E_k is the outer polytope of its support in template directions (the coordinate axes
both ways, the facets of S_e_bar and the state-constraint rows) with certified upper
bounds (``tube_support(..., sound=True)``): it contains E_k by construction
(``--export-minkowski``: the exact Minkowski sums instead, for a polytopic S_e_bar). The
tightened input constraints bound the applied input v_k + K x_k (docs/design-files.md,
"Conventions"). X_F is written only when its invariance was proved; otherwise
``X_F`` is absent (``.mat``) or null (``.json``) and ``X_F_status`` says why.
A design file reads any of these sets back, exactly as stored
(``X_d = { file = "sets.json", set = "X_F" }``, see :mod:`mrverify.design.load_sets`).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from mrverify.errors import SetResult, UsageError
from mrverify.io import atomic_open, atomic_write_text

__all__ = ["EXPORT_FORMATS", "export_sets", "export_tables", "template_directions"]

EXPORT_FORMATS = (".mat", ".json")
SCHEMA = "mrverify-sets/1"


def export_format(path: str) -> str:
    """The extension of an export path, refused unless ``.mat`` or ``.json``."""
    ext = Path(path).suffix.lower()
    if ext not in EXPORT_FORMATS:
        raise UsageError(f"--export {path}: expected a file ending in .mat or .json")
    return ext


def template_directions(ds) -> np.ndarray:
    """±e_i, the rows of S_e_bar and the state-constraint rows, normalised, duplicates removed."""
    n = ds.design.n
    rows = [np.eye(n), -np.eye(n), np.asarray(ds.S_e_outer.A, dtype=float)]
    if ds.state_rows.shape[0]:
        rows.append(np.asarray(ds.state_rows, dtype=float))
    C = np.vstack(rows)
    C = C / np.linalg.norm(C, axis=1, keepdims=True)
    _, keep = np.unique(np.round(C, 12), axis=0, return_index=True)
    return C[np.sort(keep)]


def export_tables(ds, *, minkowski: bool = False) -> dict:
    """Every set of ``ds`` (a :class:`~mrverify.tube.sets_for_design.DesignSets`) as {A, b}.

    ``minkowski=True``: E_k by exact Minkowski sums ``A_K E_{k-1} ⊕ W`` (vertex sums pruned
    by a hull, facet normals of the hull, certified support right-hand sides), as asked
    with ``--export-minkowski``; its cost grows with the vertex count (docs/performance.md).
    It needs a polytopic W (not ``S_e_outer.kind = "exact"``).
    """
    from mrverify.sets import Polytope
    from mrverify.tube.tube import tube_polytopes, tube_support

    d = ds.design
    hs = lambda A, b: {"A": np.asarray(A, dtype=float), "b": np.asarray(b, dtype=float)}  # noqa: E731
    if minkowski:
        if not isinstance(ds.W, Polytope):
            raise UsageError("--export-minkowski: E_k as exact Minkowski sums needs a polytopic "
                             "S_e_outer; this design has kind = \"exact\" (an ellipsoid)")
        E = [hs(P.A, P.b) for P in tube_polytopes(ds.A_K, ds.W, ds.horizon,
                                                  count_vertices=False)]
    else:
        C = template_directions(ds)
        H = tube_support(ds.A_K, ds.W, C, ds.horizon, sound=True)
        E = [hs(C, H[k]) for k in range(ds.horizon + 1)]
    rpi = ds.terminal
    proved = rpi.set is not None and rpi.result is SetResult.CONVERGED
    return {
        "design": d.name, "sha256": d.sha256, "states": list(d.states), "inputs": list(d.inputs),
        "planner_period": ds.period, "horizon": ds.horizon,
        "S_e_bar": hs(ds.S_e_outer.A, ds.S_e_outer.b),
        "E": E,
        "X_tightened": [hs(ds.state_rows, ds.state_rhs[k]) for k in range(ds.horizon + 1)],
        "V_tightened": [hs(ds.input_rows, ds.input_rhs[k]) for k in range(ds.horizon + 1)],
        "X_F": hs(rpi.set.A, rpi.set.b) if proved else None,
        "X_F_status": rpi.status,
    }


def _json_ready(obj):
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, dict):
        return {k: _json_ready(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_json_ready(v) for v in obj]
    return obj


def _mat_ready(tables: dict) -> dict:
    out = {}
    for key, value in tables.items():
        if value is None:
            continue
        if isinstance(value, list):
            cell = np.empty((len(value), 1), dtype=object)
            for i, v in enumerate(value):
                cell[i, 0] = v
            out[key] = cell
        else:
            out[key] = value
    return out


def export_sets(ds, path: str, *, minkowski: bool = False) -> Path:
    """Write every set of ``ds`` to ``path`` (``.mat`` or ``.json``), atomically."""
    ext = export_format(path)
    tables = export_tables(ds, minkowski=minkowski)
    if ext == ".json":
        atomic_write_text(path, json.dumps({"schema": SCHEMA, **_json_ready(tables)}) + "\n")
        return Path(path)
    from scipy.io import savemat

    with atomic_open(path, "wb") as fh:
        savemat(fh, {"schema": SCHEMA, **_mat_ready(tables)}, oned_as="column")
    return Path(path)
