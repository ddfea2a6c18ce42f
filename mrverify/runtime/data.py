"""A certificate's exact data as the plan monitor's table and the planner's float data.

Everything here is read from the certificate (:func:`mrverify.format.read_certificate`) as
exact rationals (:class:`fractions.Fraction`); the one quantity the certificate does not state,
``B_K = T_r B_bar``, is taken from the independent checker's own ball enclosure
(:func:`mrverify.check.enclose.enclose`, from the certificate's exact ``A``, ``B``, ``period``,
``reset.T`` and ``K``), the one the checker propagates the certified initial plan with.

Conversions to doubles are directed (``mrverify/runtime/MONITOR.md``):

* interval data (``A_K``, ``B_K``, ``K``, row coefficients): ``[round_down(lo), round_up(hi)]``;
* right-hand sides: computed exactly, ``b - s_k(c)`` with the certified support ``s_k(c)`` of the
  ``tube`` claim, then rounded **down** (the support is thus rounded up);
* the planner's point data (:class:`PlannerData`): ``A_K``, ``B_K``, ``K`` and the rows rounded to
  nearest (the planner only proposes; the monitor decides), the right-hand sides the table's,
  lowered by the planner's back-off.

:func:`monitor_table` is the one function that builds the row table; the runtime's monitor
reads it and the export serialises it, so both check the same rows in the same order.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from mrverify.control.planner.mpc_sets import MpcSets
from mrverify.errors import BadInput
from mrverify.exact import arb_to_fraction, parse_q
from mrverify.exact import float_down as round_down
from mrverify.exact import float_up as round_up

__all__ = ["Interval", "MonitorTable", "PlannerData", "Row", "certificate_data", "monitor_table",
           "planner_data", "round_down", "round_up"]

#: Row kinds, in the order they appear at each step k.
KINDS = ("state", "input", "terminal")

Interval = tuple[float, float]


def _point(r: Fraction) -> Interval:
    return (round_down(r), round_up(r))


@dataclass(frozen=True)
class Row:
    """One tightened constraint of the FTOCP: ``hi(coefficients · vector) <= rhs``.

    Attributes
    ----------
    k : int
        The step (0..N); terminal rows have ``k = N``.
    kind : {"state", "input", "terminal"}
        ``state``: ``c x_bar_k``, rows of ``X`` (X_d ∩ S_x); ``input``: ``a (v_k + K x_bar_k)``,
        rows of ``V``; ``terminal``: ``f x_bar_N``, rows of ``X_F``.
    index : int
        The row's index in its set (``X``, ``V`` or ``X_F`` of the certificate's ``data``).
    coeffs : tuple of (float, float)
        The coefficients as intervals of doubles.
    rhs : float
        ``round_down(b - s_k(c))``.
    coeffs_exact : tuple of Fraction
    rhs_exact : Fraction
        ``b - s_k(c)`` exactly.
    """

    k: int
    kind: str
    index: int
    coeffs: tuple[Interval, ...]
    rhs: float
    coeffs_exact: tuple[Fraction, ...]
    rhs_exact: Fraction

    @property
    def label(self) -> str:
        """``"k=3 state row 1"``."""
        return f"k={self.k} {self.kind} row {self.index}"


@dataclass(frozen=True)
class MonitorTable:
    """Everything the plan monitor reads (``mrverify/runtime/MONITOR.md``), built once.

    Attributes
    ----------
    n, d, horizon : int
    inputs : int
        How many inputs a plan has (``horizon + 1``: ``v_N`` is constrained at ``k = N``).
    A_K, B_K, K : tuple of tuple of (float, float)
        Interval matrices (row-major), shapes (n, n), (n, d), (d, n).
    rows : tuple of Row
        In the order they are checked: for k = 0..N the state rows then the input rows, then
        the terminal rows (k = N).
    certificate_sha256, design_sha256 : str
        The certificate file's SHA-256 and the design's, as the certificate records it.
    A_K_exact, B_K_exact : tuple of tuple of (Fraction, Fraction)
        The exact ends the intervals were rounded from (``A_K``: the certificate's center ±
        radius; ``B_K``: the checker's enclosure).
    K_exact : tuple of tuple of Fraction
    """

    n: int
    d: int
    horizon: int
    inputs: int
    A_K: tuple[tuple[Interval, ...], ...]
    B_K: tuple[tuple[Interval, ...], ...]
    K: tuple[tuple[Interval, ...], ...]
    rows: tuple[Row, ...]
    certificate_sha256: str
    design_sha256: str
    A_K_exact: tuple[tuple[tuple[Fraction, Fraction], ...], ...]
    B_K_exact: tuple[tuple[tuple[Fraction, Fraction], ...], ...]
    K_exact: tuple[tuple[Fraction, ...], ...]

    def __repr__(self) -> str:
        return (f"MonitorTable(n={self.n}, d={self.d}, N={self.horizon}, inputs={self.inputs}, "
                f"rows={len(self.rows)})")


@dataclass(frozen=True)
class CertificateData:
    """The parts of a certificate the runtime uses, as exact rationals."""

    file: str
    sha256: str
    cert: dict
    X: tuple[tuple[tuple[Fraction, ...], ...], tuple[Fraction, ...]]
    V: tuple[tuple[tuple[Fraction, ...], ...], tuple[Fraction, ...]]
    X_F: tuple[tuple[tuple[Fraction, ...], ...], tuple[Fraction, ...]] | None
    K: tuple[tuple[Fraction, ...], ...]
    A_K: tuple[tuple[tuple[Fraction, Fraction], ...], ...]
    B_K: tuple[tuple[tuple[Fraction, Fraction], ...], ...]
    supports: dict[tuple[str, int], tuple[Fraction, ...]]
    horizon: int
    period: Fraction
    nu: Fraction | None
    #: ``(x(0), v_0..v_N)`` of the verified ``mpc_initial_feasibility`` claim, when proved
    initial_plan: tuple[tuple[Fraction, ...], tuple[tuple[Fraction, ...], ...]] | None = None


def _number(text: Any, what: str, file: str) -> Fraction:
    """The certificate's rational at ``what`` (its ``"p/q"`` text, read by :func:`parse_q`)."""
    try:
        return parse_q(text if isinstance(text, str) else str(text))
    except (TypeError, ValueError):
        raise BadInput(f"{file}: {what}: expected a rational, got {text!r}") from None


def _mat(rows: Any, what: str, file: str) -> tuple[tuple[Fraction, ...], ...]:
    return tuple(tuple(_number(x, f"{what}[{i}][{j}]", file) for j, x in enumerate(r))
                 for i, r in enumerate(rows))


def _poly(obj: Any, what: str, file: str):
    if obj is None:
        return None
    return (_mat(obj["A"], f"{what}.A", file),
            tuple(_number(x, f"{what}.b[{i}]", file) for i, x in enumerate(obj["b"])))


def _arb_ends(x: Any, what: str, file: str) -> tuple[Fraction, Fraction]:
    if not x.is_finite():
        raise BadInput(f"{file}: {what}: the checker's enclosure is not finite")
    mid, rad = arb_to_fraction(x.mid()), arb_to_fraction(x.rad())
    return (mid - rad, mid + rad)


def certificate_data(path: str | Path) -> CertificateData:
    """Read ``path`` (:func:`mrverify.format.read_certificate`) into exact data.

    Does not verify the certificate (:func:`mrverify.runtime.controller.load_certified` does).

    Raises
    ------
    BadInput
        Naming the file: unreadable, invalid, or without the data the runtime needs (the
        ``tube`` claim's supports, a terminal set).
    """
    from mrverify.check.enclose import enclose
    from mrverify.format import CertificateFormatError, read_certificate

    file = str(path)
    try:
        cert = read_certificate(path)
        raw = Path(path).read_bytes()
    except CertificateFormatError as exc:
        raise BadInput(f"{file}: {exc}") from None
    except OSError as exc:
        raise BadInput(f"{file}: cannot be read: {exc.strerror or exc}") from None
    data = cert["data"]
    X = _poly(data["X"], "data.X", file)
    V = _poly(data["V"], "data.V", file)
    X_F = _poly(data.get("X_F"), "data.X_F", file)
    K = _mat(data["K"], "data.K", file)
    center = _mat(data["A_K"]["center"], "data.A_K.center", file)
    radius = _mat(data["A_K"]["radius"], "data.A_K.radius", file)
    A_K = tuple(tuple((c - r, c + r) for c, r in zip(cr, rr, strict=True))
                for cr, rr in zip(center, radius, strict=True))
    A = _mat(data["A"], "data.A", file)
    B = _mat(data["B"], "data.B", file)
    period = _number(data["period"], "data.period", file)
    enc = enclose(A, B, period, _mat(data["reset"]["T"], "data.reset.T", file), K)
    B_K = tuple(tuple(_arb_ends(enc.B_K[i, j], f"B_K[{i}][{j}]", file)
                      for j in range(enc.B_K.ncols())) for i in range(enc.B_K.nrows()))
    horizon = int(data["horizon"])
    claims = {c["id"]: c for c in cert["claims"]}
    tube = claims.get("tube")
    if tube is None or tube.get("status") != "proved":
        raise BadInput(f"{file}: claim 'tube' is not proved: the runtime needs its certified supports")
    supports: dict[tuple[str, int], tuple[Fraction, ...]] = {}
    for i, entry in enumerate(tube["evidence"].get("directions", [])):
        src = entry["source"]
        s = tuple(_number(x, f"claims.tube.directions[{i}].support", file) for x in entry["support"])
        if len(s) != horizon + 1:
            raise BadInput(f"{file}: claims.tube.directions[{i}].support: expected {horizon + 1} "
                           f"values, got {len(s)}")
        supports[(src["set"], int(src["row"]))] = s
    nu = None
    sd = claims.get("sampled_data")
    if sd is not None and isinstance(sd.get("evidence"), dict) and sd["evidence"].get("nu"):
        nu = max(_number(v, f"claims.sampled_data.evidence.nu.{k}", file)
                 for k, v in sd["evidence"]["nu"].items())
    initial = None
    mif = claims.get("mpc_initial_feasibility")
    if mif is not None and mif.get("status") == "proved" and mif["evidence"].get("inputs"):
        initial = (tuple(_number(x, "data.initial_state", file) for x in data["initial_state"]),
                   _mat(mif["evidence"]["inputs"], "claims.mpc_initial_feasibility.inputs", file))
    return CertificateData(file, hashlib.sha256(raw).hexdigest(), cert, X, V, X_F, K, A_K, B_K,
                           supports, horizon, period, nu, initial)


def _support(cd: CertificateData, kind: str, row: int, k: int) -> Fraction:
    try:
        return cd.supports[(kind, row)][k]
    except KeyError:
        raise BadInput(f"{cd.file}: claims.tube.directions: no support for the {kind} row "
                       f"{row}") from None


def monitor_table(cd: CertificateData | str | Path) -> MonitorTable:
    """The plan monitor's table of ``cd`` (a :class:`CertificateData` or a certificate path).

    Rows, in the order checked: for ``k = 0..N``, the rows of ``X`` (``state``, rhs
    ``b_i - s_k(X.A_i)``) then the rows of ``V`` (``input``, rhs ``b_j - s_k(K' V.A_j)``); then
    the rows of ``X_F`` (``terminal``, ``k = N``, rhs ``h_i - s_N(X_F.A_i)``), as the SPEC's
    ``tube`` section states the planner's tightened constraints.

    Raises
    ------
    BadInput
        When the certificate has no terminal set or lacks a support.

    Examples
    --------
    >>> from pathlib import Path
    >>> import mrverify
    >>> t = monitor_table(Path(mrverify.__file__).parents[1] / "certificates" / "scalar-floor.json")
    >>> t.n, t.d, t.horizon, t.inputs, len(t.rows)
    (1, 1, 5, 6, 35)
    >>> t.rows[0].label, t.rows[0].rhs
    ('k=0 state row 0', 1.0)
    """
    if not isinstance(cd, CertificateData):
        cd = certificate_data(cd)
    if cd.X_F is None:
        raise BadInput(f"{cd.file}: data.X_F is null: without a terminal set there is no "
                       "certified plan to monitor")
    N = cd.horizon
    rows: list[Row] = []

    def add(k: int, kind: str, i: int, coeffs: tuple[Fraction, ...], rhs: Fraction) -> None:
        rows.append(Row(k, kind, i, tuple(_point(c) for c in coeffs), round_down(rhs),
                        coeffs, rhs))

    (XA, Xb), (VA, Vb), (FA, Fb) = cd.X, cd.V, cd.X_F
    for k in range(N + 1):
        for i, (a, b) in enumerate(zip(XA, Xb, strict=True)):
            add(k, "state", i, a, b - _support(cd, "X", i, k))
        for j, (a, b) in enumerate(zip(VA, Vb, strict=True)):
            add(k, "input", j, a, b - _support(cd, "V", j, k))
    for i, (a, b) in enumerate(zip(FA, Fb, strict=True)):
        add(N, "terminal", i, a, b - _support(cd, "X_F", i, N))
    outward = lambda ends: (round_down(ends[0]), round_up(ends[1]))  # noqa: E731
    return MonitorTable(
        n=len(cd.A_K), d=len(cd.K), horizon=N, inputs=N + 1,
        A_K=tuple(tuple(outward(e) for e in r) for r in cd.A_K),
        B_K=tuple(tuple(outward(e) for e in r) for r in cd.B_K),
        K=tuple(tuple(_point(c) for c in r) for r in cd.K),
        rows=tuple(rows), certificate_sha256=cd.sha256,
        design_sha256=str(cd.cert["design"]["sha256"]),
        A_K_exact=cd.A_K, B_K_exact=cd.B_K, K_exact=cd.K)


@dataclass(frozen=True)
class PlannerData:
    """The planner's float data: the FTOCP the runtime's tube MPC solves.

    ``sets.state_rhs`` (N + 1, m_x), ``sets.input_rhs`` (N + 1, m_v) and ``sets.terminal_rhs``
    (m_F,) are the monitor table's right-hand sides lowered by ``backoff``; the model is the certified one
    rounded to nearest (``A_K`` the certificate's center, ``B_K`` the checker's midpoint).
    """

    #: the FTOCP's model, rows and (backed-off) right-hand sides, in the tube MPC's own record
    sets: MpcSets
    backoff: float
    period: float
    #: the certified plan at the design's initial state (``mpc_initial_feasibility``), as doubles
    initial_state: np.ndarray | None = None
    initial_inputs: np.ndarray | None = None


#: The planner's default back-off of every right-hand side (absolute, plus the same relative):
#: an optimal plan solved to the solvers' tolerances (~1e-9 on active rows) then lies strictly
#: inside the monitor's rows. Its effect on a plan is of the same size.
BACKOFF = 1e-7


def planner_data(cd: CertificateData | str | Path, *, backoff: float = BACKOFF) -> PlannerData:
    """The planner's float data of ``cd``: each rhs ``r`` becomes ``r - backoff (1 + |r|)``.

    Examples
    --------
    >>> from pathlib import Path
    >>> import mrverify
    >>> p = planner_data(Path(mrverify.__file__).parents[1] / "certificates" / "scalar-floor.json")
    >>> p.sets.state_rhs.shape, p.sets.input_rhs.shape, p.sets.terminal_rhs.shape
    ((6, 3), (6, 2), (5,))
    """
    if not isinstance(cd, CertificateData):
        cd = certificate_data(cd)
    backoff = float(backoff)
    if not (math.isfinite(backoff) and backoff >= 0):
        raise BadInput(f"backoff must be a finite number >= 0, got {backoff!r}")
    t = monitor_table(cd)
    N = t.horizon

    def rhs(kind: str, k: int) -> list[float]:
        return [r.rhs - backoff * (1.0 + abs(r.rhs)) for r in t.rows if r.kind == kind and r.k == k]

    n, d = t.n, t.d

    def flt(M, cols: int) -> np.ndarray:
        return np.array([[float(x) for x in r] for r in M], dtype=float).reshape(len(M), cols)

    def mid(M, cols: int) -> np.ndarray:
        return np.array([[float((lo + hi) / 2) for lo, hi in r] for r in M],
                        dtype=float).reshape(len(M), cols)

    def steps(kind: str, m: int) -> np.ndarray:
        return np.array([rhs(kind, k) for k in range(N + 1)], dtype=float).reshape(N + 1, m)

    sets = MpcSets(
        A_K=mid(cd.A_K, n), B_K=mid(cd.B_K, d), K=flt(cd.K, n),
        state_rows=flt(cd.X[0], n), state_rhs=steps("state", len(cd.X[0])),
        input_rows=flt(cd.V[0], d), input_rhs=steps("input", len(cd.V[0])),
        terminal_rows=flt(cd.X_F[0], n),
        terminal_rhs=np.array(rhs("terminal", N), dtype=float).reshape(len(cd.X_F[0])))
    return PlannerData(
        sets=sets, backoff=backoff, period=float(cd.period),
        initial_state=None if cd.initial_plan is None else np.array(
            [float(x) for x in cd.initial_plan[0]]),
        initial_inputs=None if cd.initial_plan is None else flt(cd.initial_plan[1], d))
