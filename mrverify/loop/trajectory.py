"""The record of one closed-loop run: :class:`Trajectory` and :class:`Event`.

One row per low-level sample ``i`` at ``t_i = i dt``: the state just after any
reset at that time (the trajectory is right-continuous), the planner state,
and the inputs held over ``[t_i, t_i + dt)``. One entry per planner solve
``k`` at ``t_k``: the left limit ``x^-(t_k)``, the reset state ``x^+ =
Delta(x^-)``, the planner's ``x_bar^+`` and what the planner reported. All
arrays are read-only.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, fields
from pathlib import Path
from typing import IO

import numpy as np

from mrverify.design.schema import Design
from mrverify.errors import BadInput
from mrverify.io import atomic_open
from mrverify.loop._csv import write_table

__all__ = ["TRAJECTORY_FORMATS", "Event", "Trajectory", "csv_columns", "read_table",
           "trajectory_format"]


@dataclass(frozen=True)
class Event:
    """Something the run should not hide.

    ``kind`` is one of ``"qp_infeasible"``, ``"qp_nonfinite"``, ``"qp_error"``,
    ``"planner_failure"``, ``"planner_fallback"``, ``"reset_outside_X_d"``,
    ``"reset_outside_X_c"``, ``"v_outside_V"``, ``"nonfinite_state"``;
    ``state`` is the true state x at ``t``.
    """

    t: float
    kind: str
    message: str
    state: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "state", _freeze(np.array(self.state, dtype=float)))


def _freeze(value):
    if isinstance(value, np.ndarray):
        value = value.copy()
        value.flags.writeable = False
    return value


@dataclass(frozen=True)
class Trajectory:
    """A closed-loop run (see the module docstring for the timing convention).

    Attributes
    ----------
    states, inputs : tuple of str
    t : (M,) sample times; x, xbar : (M, n); u, v, w : (M, d) with w = u + v
    h_e : (M,) ``h_e(x - x_bar)``; h_x : (M,) or None
    gamma : (M,) CLF slack (nan without a low level)
    qp_ok : (M,) bool; qp_status : (M,) str (``"none"`` without a low level)
    qp_solve_time : (M,) seconds per low-level call (coefficients + solve)
    plan_t, plan_index : (K,) reset times and their sample index
    plan_status, plan_note : (K,) str; plan_ok : (K,) bool
    plan_solve_time, plan_wall_time : (K,) as the planner reported them
    plan_call_time : (K,) seconds of the ``plan`` call measured by the simulator
    x_minus, xbar_minus : (K, n) left limits at t_k (row 0: x0 and nan)
    x_plus, xbar_plus, v_plan : (K, n), (K, n), (K, d) after the reset
    h_e_minus : (K,) ``h_e`` at the left limits (nan at k = 0)
    t_end, x_end, xbar_end, h_e_end : the left limit at the end of the run
    events : tuple of Event
    integrator : str; low_level_period, planner_period : float
    stopped : bool (the run ended early); stop_reason : str
    wall_time : float, seconds for the whole run
    engine : str, who ran the low-level flow (``"numba"``: the compiled kernel, or ``"python"``)
    engine_note : str, why the compiled kernel did not run (``""`` when it did)
    """

    states: tuple[str, ...]
    inputs: tuple[str, ...]
    t: np.ndarray
    x: np.ndarray
    xbar: np.ndarray
    u: np.ndarray
    v: np.ndarray
    w: np.ndarray
    h_e: np.ndarray
    h_x: np.ndarray | None
    gamma: np.ndarray
    qp_ok: np.ndarray
    qp_status: np.ndarray
    qp_solve_time: np.ndarray
    plan_t: np.ndarray
    plan_index: np.ndarray
    plan_status: np.ndarray
    plan_ok: np.ndarray
    plan_solve_time: np.ndarray
    plan_wall_time: np.ndarray
    plan_call_time: np.ndarray
    plan_note: np.ndarray
    x_minus: np.ndarray
    xbar_minus: np.ndarray
    x_plus: np.ndarray
    xbar_plus: np.ndarray
    v_plan: np.ndarray
    h_e_minus: np.ndarray
    t_end: float
    x_end: np.ndarray
    xbar_end: np.ndarray
    h_e_end: float
    events: tuple[Event, ...]
    integrator: str
    low_level_period: float
    planner_period: float
    stopped: bool
    stop_reason: str
    wall_time: float
    engine: str = "python"
    engine_note: str = ""

    def __post_init__(self) -> None:
        for f in fields(self):
            object.__setattr__(self, f.name, _freeze(getattr(self, f.name)))
        object.__setattr__(self, "events", tuple(self.events))

    def __repr__(self) -> str:
        return (f"Trajectory(samples={len(self.t)}, resets={len(self.plan_t)}, "
                f"t=[0, {self.t_end:g}], events={len(self.events)}, integrator={self.integrator!r}, "
                f"stopped={self.stopped})")

    def events_of(self, kind: str) -> tuple[Event, ...]:
        """The events of one kind."""
        return tuple(e for e in self.events if e.kind == kind)

    def table(self, design: Design) -> tuple[list[str], np.ndarray]:
        """The trajectory columns (docs/cli.md) of ``design`` and their ``(M, C)`` values.

        Columns: ``t``; the state names; ``xbar_<state>``; ``u, v, w`` (or
        ``u_1..u_d, v_1..v_d, w_1..w_d`` when d > 1); ``h_e``; ``h_x`` when the
        design has one.
        """
        if tuple(design.states) != self.states or tuple(design.inputs) != self.inputs:
            raise ValueError(f"design {design.name!r} has states {design.states} and inputs "
                             f"{design.inputs}; the trajectory has {self.states} and {self.inputs}")
        has_hx = design.h_x is not None
        if has_hx and self.h_x is None:
            raise ValueError(f"design {design.name!r} has h_x but the trajectory has no h_x column")
        cols = [self.t[:, None], self.x, self.xbar, self.u, self.v, self.w, self.h_e[:, None]]
        if has_hx:
            cols.append(self.h_x[:, None])
        return csv_columns(design), np.hstack(cols).astype(float, copy=False)

    def save(self, path: str | os.PathLike, design: Design) -> Path:
        """Write the trajectory atomically in the format of ``path``'s extension; returns the path.

        ``.csv``: :meth:`to_csv`; ``.npz``: :meth:`to_npz` (binary, cheaper for long runs).
        Any other extension is a :class:`~mrverify.errors.BadInput` (see
        :func:`trajectory_format`), raised before anything is written.
        """
        writer = {".csv": self.to_csv, ".npz": self.to_npz}[trajectory_format(path)]
        return writer(path, design)

    def to_csv(self, path: str | os.PathLike, design: Design) -> Path:
        """Write the trajectory CSV (docs/cli.md) atomically; returns the path.

        One row per low-level sample, the columns of :meth:`table`. Numbers are
        written with 17 significant digits in a fixed width
        (``+2.8100000000000003e-001``; reading them back gives the same floats),
        the whole table formatted by array operations
        (:func:`mrverify.loop._csv.write_table`). The file is written to a
        temporary file in the same directory and moved into place, so a
        failure never leaves a partial file.
        """
        columns, table = self.table(design)
        path = Path(path)
        with atomic_open(path, "wb") as fh:
            _write_rows(fh, ",".join(columns), table)
        return path

    def to_npz(self, path: str | os.PathLike, design: Design) -> Path:
        """Write the trajectory columns as an uncompressed numpy ``.npz``, atomically.

        One float64 array per column of :meth:`table`, under the column's name,
        and ``columns``, the names in order: ``np.load(path)["theta"]``. The
        values are the floats themselves (no decimal conversion).
        """
        columns, table = self.table(design)
        if "columns" in columns:
            raise ValueError(f"design {design.name!r}: a column named 'columns' would hide the "
                             "npz entry that lists the column names; rename it or write a .csv")
        path = Path(path)
        arrays = {name: np.ascontiguousarray(table[:, j]) for j, name in enumerate(columns)}
        with atomic_open(path, "wb") as fh:
            np.savez(fh, columns=np.array(columns), **arrays)
        return path


#: Trajectory file formats by extension (:meth:`Trajectory.save`).
TRAJECTORY_FORMATS = (".csv", ".npz")


def trajectory_format(path: str | os.PathLike) -> str:
    """The format (``".csv"`` or ``".npz"``) that ``path``'s extension asks for.

    Examples
    --------
    >>> trajectory_format("run.NPZ")
    '.npz'
    >>> trajectory_format("run.txt")
    Traceback (most recent call last):
    ...
    mrverify.errors.BadInput: trajectory file 'run.txt': expected the extension .csv or .npz, got '.txt'
    """
    suffix = Path(path).suffix.lower()
    if suffix not in TRAJECTORY_FORMATS:
        raise BadInput(f"trajectory file {str(path)!r}: expected the extension "
                       f"{' or '.join(TRAJECTORY_FORMATS)}, got {suffix or 'none'!r}")
    return suffix


def read_table(path: str | os.PathLike) -> tuple[list[str], np.ndarray]:
    """The columns and ``(M, C)`` values of a trajectory file written by :meth:`Trajectory.save`."""
    path = Path(path)
    if trajectory_format(path) == ".npz":
        with np.load(path, allow_pickle=False) as data:
            columns = [str(c) for c in data["columns"]]
            return columns, np.column_stack([data[c] for c in columns])
    with open(path, newline="", encoding="utf-8") as fh:
        columns = fh.readline().strip().split(",")
        table = np.loadtxt(fh, delimiter=",", ndmin=2)
    return columns, table.reshape(-1, len(columns))


def csv_columns(design: Design) -> list[str]:
    """The trajectory CSV header of ``design`` (docs/cli.md).

    Examples
    --------
    >>> from mrverify.design import load_embedded
    >>> ",".join(csv_columns(load_embedded()))
    't,p_x,v_x,theta,omega,xbar_p_x,xbar_v_x,xbar_theta,xbar_omega,u,v,w,h_e'
    """
    d = design.d
    cols = ["t", *design.states, *(f"xbar_{s}" for s in design.states)]
    for name in ("u", "v", "w"):
        cols += [name] if d == 1 else [f"{name}_{j + 1}" for j in range(d)]
    cols.append("h_e")
    if design.h_x is not None:
        cols.append("h_x")
    return cols


def _write_rows(fh: IO[bytes], header: str, table: np.ndarray) -> None:
    """The header line, then every row, all columns formatted at once (:mod:`._csv`)."""
    fh.write(header.encode("utf-8") + b"\n")
    write_table(fh, table)
