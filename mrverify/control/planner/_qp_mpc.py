"""The FTOCP of Rosolia & Ames (eq. ftocp) as a QP built once, two backends.

Decision variables are the nominal states and inputs of one prediction,
``z = [x_0, ..., x_N, v_0, ..., v_N]`` (the paper's cost sums to ``t + N``, so
there are ``N + 1`` inputs; ``v_N`` enters only the cost and its constraint).
The applied input of step ``k`` is ``u_k = v_k + K x_k``.

    min  J_c(x, v)
    s.t. x_0 = x,   x_{k+1} = A_K x_k + B_K v_k          (k < N)
         state_rows @ x_k <= state_rhs[k]                (k <= N)
         input_rows @ (v_k + K x_k) <= input_rhs[k]      (k <= N)
         terminal_rows @ x_N <= terminal_rhs             (when given)

with ``||y||_M = y' M y`` as in the paper and the cost ``J_c`` of the
convention ``c`` (:attr:`MpcWeights.convention`):

``"paper"`` (eq. ftocp read literally; R weighs the correction ``v_k``)
    ``sum_{k=0}^{N} (||x_k - x_g||_Q + ||v_k||_R) + ||x_N - x_g||_{Q_F}``
``"published"`` (the authors' code; R weighs the applied input)
    ``sum_{k=0}^{N-1} (||x_k - x_g||_Q + ||v_k + K x_k||_R) + ||x_N - x_g||_{Q_F}
    + ||v_N + K x_N||_R``.
    The published code has no ``v_N``. Here ``v_N`` moves no state, so it is
    kept charged by ``||v_N + K x_N||_R``: for every ``x_N`` the choice
    ``v_N = -K x_N`` makes that term zero, so whenever ``0`` meets the step-N
    input constraint (``input_rhs[N] >= 0``) the optimum, its value and its
    ``x, v_0..v_{N-1}`` are those of the published cost, the step-N input
    constraint is then inactive (the published code has none), and ``v_N``
    is unique (``R > 0``) so the QP stays strictly convex in it.
    The published code had ``x_g = 0``; with another goal the R term pulls
    towards ``u = 0``, not towards the goal's equilibrium input.

The constraints are the same in both conventions (the published code imposes
its state and input constraints for ``k = 0..N-1`` only and has no terminal
set; the steps ``k = N`` and ``X_F`` are kept here).

Backends
--------
``"clarabel"``
    Sparse ``P, q, A, b`` assembled once (:func:`assemble_qp`, the one assembly
    every direct solver reads); the state ``x`` enters ``b`` only and
    is changed with Clarabel's data update (presolve is disabled so that the
    update is allowed; otherwise the solver is rebuilt from the cached matrices).
    The same matrices condensed to the inputs are solved by DAQP in
    :mod:`mrverify.control.planner.qp_dense` (chosen by ``solver=``, see
    :mod:`mrverify.control.planner.qp_dense_choice`).
``"cvxpy"``
    The same problem written independently with cvxpy expressions, ``x`` a
    ``cp.Parameter`` (DPP), solved by Clarabel through cvxpy. Kept as the
    cross-check of the hand-assembled matrices and for the benchmarks.

Only Clarabel's ``Solved`` and cvxpy's ``optimal`` count as a solution; every
other status is returned with ``ok=False`` and no primal values.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import clarabel
import cvxpy as cp
import numpy as np
from scipy import sparse

from mrverify.control.planner.mpc_sets import MpcSets
from mrverify.errors import SolverError, SolverStatus

__all__ = ["CONVENTIONS", "ClarabelMpcQp", "CvxpyMpcQp", "MpcWeights", "QpData", "QpSolution",
           "assemble_qp", "build_cvxpy_problem", "check_convention", "make_qp", "prediction_matrices",
           "project_onto_polytope", "projector"]

BACKENDS = ("clarabel", "cvxpy")
CONVENTIONS = ("paper", "published")


def check_convention(convention: Any) -> str:
    """``convention`` if it is one of :data:`CONVENTIONS`, else a ValueError naming them."""
    if convention == "paper":
        return "paper"
    elif convention == "published":
        return "published"
    else:
        raise ValueError(f"unknown cost convention {convention!r}; accepted: "
                         f"{', '.join(CONVENTIONS)}")


def _psd(M: Any, name: str, size: int) -> np.ndarray:
    arr = np.array(np.atleast_2d(np.asarray(M, dtype=float)))
    if arr.shape != (size, size):
        raise ValueError(f"weight {name} must have shape ({size}, {size}), got {arr.shape}")
    if not np.allclose(arr, arr.T, rtol=0.0, atol=1e-12 * max(1.0, np.abs(arr).max())):
        raise ValueError(f"weight {name} must be symmetric")
    if np.linalg.eigvalsh(arr).min() < -1e-12 * max(1.0, np.abs(arr).max()):
        raise ValueError(f"weight {name} must be positive semidefinite")
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True)
class MpcWeights:
    """Cost weights, goal and cost convention of the FTOCP.

    ``Q`` (n, n), ``R`` (d, d), ``Q_F`` (n, n), the goal ``x_g`` (n,) and the
    ``convention``, ``"paper"`` or ``"published"`` (see the module docstring).
    Build it with :meth:`checked`; the convention is checked on any construction.

    Examples
    --------
    >>> w = MpcWeights.checked(1.0, 2.0, 3.0, [0.0], n=1, d=1, convention="published")
    >>> w.convention, w.stage_steps(10)
    ('published', range(0, 10))
    """

    Q: np.ndarray
    R: np.ndarray
    Q_F: np.ndarray
    goal: np.ndarray
    convention: str = "paper"

    def __post_init__(self) -> None:
        object.__setattr__(self, "convention", check_convention(self.convention))

    @classmethod
    def checked(cls, Q: Any, R: Any, Q_F: Any, goal: Any, *, n: int, d: int,
                convention: str = "paper") -> MpcWeights:
        g = np.array(goal, dtype=float).reshape(-1)
        if g.shape != (n,) or not np.all(np.isfinite(g)):
            raise ValueError(f"goal must be a finite vector of length {n}, got shape {np.shape(goal)}")
        g.flags.writeable = False
        return cls(_psd(Q, "Q", n), _psd(R, "R", d), _psd(Q_F, "Q_F", n), g, convention)

    def stage_steps(self, horizon: int) -> range:
        """The steps ``k`` whose state carries the stage weight ``Q``: 0..N or 0..N-1."""
        if self.convention == "paper":
            return range(horizon + 1)
        elif self.convention == "published":
            return range(horizon)
        else:  # unreachable: checked on construction
            raise ValueError(f"unknown cost convention {self.convention!r}")

    def charges_applied_input(self) -> bool:
        """True when ``R`` weighs the applied input ``v + K x`` (not ``v`` alone)."""
        return self.convention == "published"


@dataclass(frozen=True)
class QpSolution:
    """One solve: ``x`` (N + 1, n) and ``v`` (N + 1, d) only when ``ok``.

    ``solve_time``: seconds of the data update and solve (direct Clarabel, DAQP),
    or the solver time cvxpy reports (without its canonicalisation). ``solver``
    names the solver whose result this is (``"clarabel"``, ``"daqp"``,
    ``"cvxpy"``); ``note`` says why another solver's answer was not used.
    """

    status: str
    ok: bool
    x: np.ndarray | None
    v: np.ndarray | None
    objective: float
    solve_time: float
    solver: str = "clarabel"
    note: str = ""


@dataclass(frozen=True)
class QpData:
    """The FTOCP's matrices, assembled once (the one copy both direct backends read).

    ``min 0.5 z' P z + q' z + const`` subject to ``A[:n_eq] z = b[:n_eq]`` and
    ``A[n_eq:] z <= b[n_eq:]``, ``z = [x_0..x_N, v_0..v_N]``; ``P`` is the full
    symmetric matrix (sparse CSC). The state ``x`` enters ``b[:n]`` only (``x_0 = x``),
    and :attr:`b` holds zeros there.
    """

    P: sparse.csc_matrix
    q: np.ndarray
    A: sparse.csc_matrix
    b: np.ndarray
    n_eq: int
    const: float
    shape: tuple[int, int, int]  # (N + 1, n, d)


def assemble_qp(sets: MpcSets, weights: MpcWeights) -> QpData:
    """The sparse ``P, q, A, b`` of the FTOCP (module docstring) for ``sets`` and ``weights``."""
    s, w = sets, weights
    n, d, N1 = s.n, s.d, s.horizon + 1
    nx = N1 * n
    I_N1 = sparse.identity(N1, format="csc")
    last = sparse.csc_matrix(([1.0], ([N1 - 1], [N1 - 1])), shape=(N1, N1))
    stage = np.zeros(N1)
    stage[list(w.stage_steps(s.horizon))] = 1.0
    Px = sparse.kron(sparse.diags(stage), w.Q) + sparse.kron(last, w.Q_F)
    # input term sum_k ||v_k + Kc x_k||_R, Kc = K (applied input) or 0 (v alone)
    Kc = s.K if w.charges_applied_input() else np.zeros_like(s.K)
    RK = w.R @ Kc
    P = 2.0 * sparse.bmat([[Px + sparse.kron(I_N1, Kc.T @ RK), sparse.kron(I_N1, RK.T)],
                           [sparse.kron(I_N1, RK), sparse.kron(I_N1, w.R)]])
    qx = np.kron(stage, w.Q @ w.goal)
    qx[-n:] += w.Q_F @ w.goal
    q = np.concatenate([-2.0 * qx, np.zeros(N1 * d)])
    const = float(stage.sum() * w.goal @ w.Q @ w.goal + w.goal @ w.Q_F @ w.goal)
    sub = sparse.eye(N1, N1, k=-1, format="csc")
    Aeq = sparse.hstack([sparse.kron(I_N1, sparse.identity(n)) - sparse.kron(sub, s.A_K),
                         -sparse.kron(sub, s.B_K)])
    GK = s.input_rows @ s.K
    blocks = [sparse.hstack([sparse.kron(I_N1, s.state_rows),
                             sparse.csc_matrix((N1 * s.state_rows.shape[0], N1 * d))]),
              sparse.hstack([sparse.kron(I_N1, GK), sparse.kron(I_N1, s.input_rows)])]
    rhs = [s.state_rhs.ravel(), s.input_rhs.ravel()]
    if s.terminal_rows is not None:
        m_f = s.terminal_rows.shape[0]
        blocks.append(sparse.hstack([sparse.csc_matrix((m_f, nx - n)), s.terminal_rows,
                                     sparse.csc_matrix((m_f, N1 * d))]))
        rhs.append(s.terminal_rhs)
    A = sparse.vstack([Aeq, *blocks], format="csc")
    b = np.concatenate([np.zeros(nx)] + rhs)
    for arr in (q, b):
        arr.flags.writeable = False
    return QpData(sparse.csc_matrix(P), q, A, b, nx, const, (N1, n, d))


def prediction_matrices(A_K: np.ndarray, B_K: np.ndarray, N1: int) -> tuple[np.ndarray, np.ndarray]:
    """``(Sx, Su)`` with the states ``x_0 .. x_{N1-1}`` of ``x_{k+1} = A_K x_k + B_K v_k``
    stacked as ``Sx x_0 + Su V``, ``V = (v_0 .. v_{N1-1})`` (``v_{N1-1}`` enters no state).

    Examples
    --------
    >>> Sx, Su = prediction_matrices(np.array([[2.0]]), np.array([[1.0]]), 3)
    >>> Sx.ravel().tolist(), Su.tolist()
    ([1.0, 2.0, 4.0], [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 1.0, 0.0]])
    """
    n, d = B_K.shape
    Sx = np.zeros((N1 * n, n))
    Su = np.zeros((N1 * n, N1 * d))
    Sx[:n] = np.eye(n)
    for k in range(1, N1):
        rows, prev = slice(k * n, (k + 1) * n), slice((k - 1) * n, k * n)
        Sx[rows] = A_K @ Sx[prev]
        Su[rows] = A_K @ Su[prev]
        Su[rows, (k - 1) * d:k * d] += B_K
    return Sx, Su


class ClarabelMpcQp:
    """The FTOCP assembled once as a sparse QP and solved by Clarabel directly."""

    solver = "clarabel"

    def __init__(self, sets: MpcSets, weights: MpcWeights, *, settings: dict | None = None,
                 data: QpData | None = None):
        self.data = data = assemble_qp(sets, weights) if data is None else data
        self._shape = data.shape
        nx = data.n_eq
        self._P = sparse.triu(data.P, format="csc")
        self._q = np.array(data.q)
        self._const = data.const
        self._A = data.A
        self._b = np.array(data.b)
        self._cones = [clarabel.ZeroConeT(nx)]
        if data.A.shape[0] > nx:
            self._cones.append(clarabel.NonnegativeConeT(data.A.shape[0] - nx))
        self._settings = clarabel.DefaultSettings()
        self._settings.verbose = False
        self._settings.presolve_enable = False
        for key, value in (settings or {}).items():
            if not hasattr(self._settings, key):
                raise ValueError(f"unknown Clarabel setting {key!r}")
            setattr(self._settings, key, value)
        self._solver = self._new_solver()
        self.updates_in_place = bool(self._solver.is_data_update_allowed())

    def _new_solver(self) -> clarabel.DefaultSolver:
        return clarabel.DefaultSolver(self._P, self._q, self._A, self._b, self._cones,
                                      self._settings)

    @property
    def size(self) -> tuple[int, int, int]:
        """(variables, equality rows, inequality rows)."""
        nx = self.data.n_eq
        return self._A.shape[1], nx, self._A.shape[0] - nx

    def solve(self, x0: np.ndarray) -> QpSolution:
        """Solve from the initial state ``x0`` (only ``b`` changes)."""
        N1, n, d = self._shape
        self._b[:n] = x0
        start = time.perf_counter()
        if self.updates_in_place:
            self._solver.update(b=self._b)
        else:
            self._solver = self._new_solver()
        sol = self._solver.solve()
        # measured here: Clarabel's own solve_time also counts work outside this call
        elapsed = time.perf_counter() - start
        status = str(sol.status)
        if not SolverStatus.parse(status).ok:
            return QpSolution(status, False, None, None, float("nan"), elapsed)
        z = np.asarray(sol.x)
        x = z[: N1 * n].reshape(N1, n)
        v = z[N1 * n:].reshape(N1, d)
        return QpSolution(status, True, x, v, float(sol.obj_val) + self._const, elapsed)


def _sqrt_psd(M: np.ndarray) -> np.ndarray:
    """``L`` with ``L @ L.T == M`` for a symmetric PSD ``M``."""
    lam, V = np.linalg.eigh(M)
    return V * np.sqrt(np.clip(lam, 0.0, None))


def build_cvxpy_problem(sets: MpcSets, weights: MpcWeights
                        ) -> tuple[cp.Problem, cp.Parameter, cp.Variable, cp.Variable]:
    """The FTOCP as a DPP cvxpy problem: ``(problem, x0, x, v)``.

    ``x0`` is the parameter to set; ``x`` has shape (N + 1, n), ``v`` (N + 1, d).
    The cost follows ``weights.convention``, written here independently of the
    matrices of :class:`ClarabelMpcQp`.
    """
    s, w = sets, weights
    N1, n, d = s.horizon + 1, s.n, s.d
    x = cp.Variable((N1, n), name="x")
    v = cp.Variable((N1, d), name="v")
    x0 = cp.Parameter(n, name="x0")
    g, LQ, LR = w.goal, _sqrt_psd(w.Q), _sqrt_psd(w.R)
    terminal = cp.sum_squares(_sqrt_psd(w.Q_F).T @ (x[N1 - 1] - g))
    if w.convention == "paper":
        cost = (cp.sum_squares((x - np.tile(g, (N1, 1))) @ LQ) + cp.sum_squares(v @ LR)
                + terminal)
    elif w.convention == "published":
        # no state stage term at k = N; v_N kept charged by ||v_N + K x_N||_R (module docstring)
        cost = (cp.sum_squares((x[: N1 - 1] - np.tile(g, (N1 - 1, 1))) @ LQ)
                + cp.sum_squares((v + x @ s.K.T) @ LR) + terminal)
    else:  # unreachable: MpcWeights checks it
        raise ValueError(f"unknown cost convention {w.convention!r}")
    cons = [x[0] == x0, x[1:] == x[:-1] @ s.A_K.T + v[:-1] @ s.B_K.T]
    if s.state_rows.shape[0]:
        cons.append(x @ s.state_rows.T <= s.state_rhs)
    if s.input_rows.shape[0]:
        cons.append((v + x @ s.K.T) @ s.input_rows.T <= s.input_rhs)
    if s.terminal_rows is not None:
        cons.append(s.terminal_rows @ x[N1 - 1] <= s.terminal_rhs)
    return cp.Problem(cp.Minimize(cost), cons), x0, x, v


class CvxpyMpcQp:
    """The FTOCP as a cvxpy problem built once (``x0`` a parameter), Clarabel inside."""

    solver = "cvxpy"

    def __init__(self, sets: MpcSets, weights: MpcWeights):
        self._problem, self._x0, self._x, self._v = build_cvxpy_problem(sets, weights)
        if not self._problem.is_dpp():
            raise RuntimeError("internal error: the FTOCP cvxpy problem is not DPP")

    def solve(self, x0: np.ndarray) -> QpSolution:
        self._x0.value = np.asarray(x0, dtype=float)
        return solve_cvxpy(self._problem, self._x, self._v)


def solve_cvxpy(problem: cp.Problem, x: cp.Variable, v: cp.Variable) -> QpSolution:
    """Solve a problem from :func:`build_cvxpy_problem` (parameter already set)."""
    try:
        problem.solve(solver=cp.CLARABEL)
    except cp.SolverError as exc:
        return QpSolution(f"solver_error: {exc}", False, None, None, float("nan"), float("nan"),
                          "cvxpy")
    stats = problem.solver_stats
    t = float(stats.solve_time) if stats is not None and stats.solve_time is not None else float("nan")
    if not SolverStatus.parse(problem.status).ok:
        return QpSolution(str(problem.status), False, None, None, float("nan"), t, "cvxpy")
    return QpSolution(str(problem.status), True, np.array(x.value), np.array(v.value),
                      float(problem.value), t, "cvxpy")


def make_qp(backend: str, sets: MpcSets, weights: MpcWeights) -> ClarabelMpcQp | CvxpyMpcQp:
    """The FTOCP with the named backend (``"clarabel"`` or ``"cvxpy"``)."""
    if backend == "clarabel":
        return ClarabelMpcQp(sets, weights)
    elif backend == "cvxpy":
        return CvxpyMpcQp(sets, weights)
    else:
        raise ValueError(f"unknown MPC backend {backend!r}; accepted: {', '.join(BACKENDS)}")



def project_onto_polytope(y: np.ndarray, G: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Euclidean projection of ``y`` onto ``{u : G u <= h}`` (:func:`projector`).

    Raises
    ------
    SolverError
        When the set is empty or the solve fails (a RuntimeError).

    Examples
    --------
    >>> u = project_onto_polytope(np.array([30.0]), np.array([[1.0], [-1.0]]), np.array([20.0, 20.0]))
    >>> np.round(u, 6).tolist()
    [20.0]
    """
    return projector(G, h)(y)


def projector(G: np.ndarray, h: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """The Euclidean projection onto ``{u : G u <= h}``, as a function of ``y``.

    When every row of ``G`` bounds one coordinate (a box, as for every
    one-input design), the projection is the clip to the box, computed in
    closed form; otherwise Clarabel solves the QP, to interior-point accuracy
    (the result may lie outside by about 1e-9). The set's analysis is done
    here, once; the function raises :class:`SolverError` when the set is empty
    or the solve fails.

    Examples
    --------
    >>> clip = projector(np.array([[1.0], [-1.0]]), np.array([20.0, 20.0]))
    >>> clip(np.array([30.0])).tolist(), clip(np.array([-3.0])).tolist()
    ([20.0], [-3.0])
    """
    G = np.array(G, dtype=float)
    h = np.array(h, dtype=float)
    box = _box_of(G, h)
    if box is not None:
        lo, hi = box
        empty = not np.all(lo <= hi)

        def clip(y: np.ndarray) -> np.ndarray:
            if empty:
                raise SolverError("the projection onto the input set", "closed form (a box)",
                                  "empty box")
            return np.minimum(np.maximum(np.asarray(y, dtype=float), lo), hi)

        return clip

    def solve(y: np.ndarray) -> np.ndarray:
        y = np.asarray(y, dtype=float)
        m = y.shape[0]
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        solver = clarabel.DefaultSolver(sparse.identity(m, format="csc") * 2.0, -2.0 * y,
                                        sparse.csc_matrix(G), h,
                                        [clarabel.NonnegativeConeT(G.shape[0])], settings)
        sol = solver.solve()
        if not SolverStatus.parse(sol.status).ok:
            raise SolverError("the projection onto the input set", "Clarabel", str(sol.status))
        return np.asarray(sol.x)

    return solve


def _box_of(G: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """``(lo, hi)`` when every row of ``G u <= h`` bounds one coordinate (zero rows: ``0 <= h``),
    else None."""
    G = np.asarray(G, dtype=float)
    h = np.asarray(h, dtype=float)
    nz = G != 0.0
    counts = nz.sum(axis=1)
    if np.any(counts > 1) or not np.all(np.isfinite(G)) or not np.all(np.isfinite(h)):
        return None
    lo, hi = np.full(G.shape[1], -np.inf), np.full(G.shape[1], np.inf)
    for r in range(G.shape[0]):
        if counts[r] == 0:
            if h[r] < 0.0:
                return np.ones(G.shape[1]), np.zeros(G.shape[1])      # empty
            continue
        i = int(np.flatnonzero(nz[r])[0])
        bound = h[r] / G[r, i]
        if G[r, i] > 0.0:
            hi[i] = min(hi[i], bound)
        else:
            lo[i] = max(lo[i], bound)
    return lo, hi
