"""Flow maps over one low-level period: the true system and the planning model.

True system, ``x_dot = f(x) + g(x) w`` with ``w = u + v`` held constant over
the period ``dt`` (zero-order hold):

* ``"rk4"``: classical fourth-order Runge-Kutta, ``substeps`` equal steps per
  period (default 2, h = dt / 2 = 0.5 ms for the Segway). Local error
  O(h^5) per step, global O(h^4). Measured on the Segway (500 periods of
  random ZOH inputs |w| <= 5 from x0 = (0, 1, 0.6, 2), |x| up to 8) against
  ``solve_ivp(DOP853)`` integrated period by period: max state error 4e-13
  with 2 sub-steps (6e-12 with 1, 2e-14 with 4: the ratio 16 of a fourth-order
  method), local error per period below 1e-14. ``tests/loop/test_integrate.py``
  asserts agreement to 1e-9 with the reference at ``rtol=1e-10`` and the
  step-doubling ratio.
* ``"euler10"``: forward Euler, 10 steps per period, as the authors' published
  code did (local error O(h^2), h = dt / 10; 7e-4 max error in the same test).
  Provided to compare with the stored data of that code, not for accuracy.

The step is generated once as straight-line Python for the design's n and d,
with the right-hand side (common subexpressions eliminated, ``math`` module)
inlined into every stage: no function call or array per stage, several times
faster than numpy for n = 4.

Planning model, ``x_bar_dot = A x_bar + B v``: exact discretisation over one
low-level period, ``x_bar_{i+1} = A_d x_bar_i + B_d v`` with
``[[A_d, B_d], [0, I]] = expm([[A, B], [0, 0]] dt)``; over a planner period of
m samples (v held) all m + 1 values are one matrix product with precomputed
``A_d^k`` and ``sum_{j<k} A_d^j B_d``.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import scipy.linalg as sla
import sympy

from mrverify.control.low_level.lie import ScalarPrinter, compile_scalars
from mrverify.design.schema import Design
from mrverify.design.symbolic import make_symbols

__all__ = ["PlanningFlow", "compile_rhs", "make_step", "INTEGRATORS"]

INTEGRATORS = ("rk4", "euler10")

Step = Callable[[tuple, tuple], tuple]


def compile_rhs(design: Design) -> Callable[..., list]:
    """``rhs(*x, *w) -> f(x) + g(x) w`` as a list of floats.

    Examples
    --------
    >>> from mrverify.design import load_embedded
    >>> compile_rhs(load_embedded())(0.0, 0.0, 0.0, 0.0, 0.0)
    [0.0, 0.0, 0.0, 0.0]
    """
    x = make_symbols(design.states)
    w = tuple(sympy.Dummy(f"w_{s}", real=True) for s in design.inputs)
    field = design.f + design.g * sympy.Matrix(w)
    return compile_scalars(x + w, list(field))


def _field_code(design: Design, general: bool = False) -> tuple[list[str], list[str]]:
    """Straight-line code for ``f(y) + g(y) w`` in locals ``y0..``, ``w0..`` (and, ``general``,
    the parameters of ``[system.parameters]`` as locals ``q0..``): (lines, outputs)."""
    ys = sympy.symbols(f"y0:{design.n}", real=True)
    ws = sympy.symbols(f"w0:{design.d}", real=True)
    repl = dict(zip(make_symbols(design.states), ys, strict=True))
    f, g = design.f, design.g
    if general and design.parameters is not None:
        f, g = design.parameters.f, design.parameters.g
        names = design.parameters.names
        repl.update(zip(make_symbols(names), sympy.symbols(f"q0:{len(names)}", real=True), strict=True))
    field = (f + g * sympy.Matrix(ws)).xreplace(repl)
    repl, reduced = sympy.cse(list(field), symbols=sympy.numbered_symbols("_t"))
    printer = ScalarPrinter()
    return ([f"{sym} = {printer.doprint(e)}" for sym, e in repl],
            [printer.doprint(e) for e in reduced])


def _source(design: Design, integrator: str, substeps: int, general: bool = False) -> str:
    """``step(x, w)``: the integrator unrolled around the inlined right-hand side.

    ``general``: ``step(x, w, q, dt)`` with the parameter values ``q`` (one per
    name of ``[system.parameters]``) and the interval ``dt`` as arguments; the
    step sizes are computed from ``dt`` by the same floating-point operations
    that give the literals of the fixed step, so with ``dt`` the design's
    period and nominal ``q`` the two agree to rounding of the parameters.
    """
    n, d, dt = design.n, design.d, design.low_level_period
    body, outs = _field_code(design, general)
    X = [f"x{i}" for i in range(n)]
    head = "def step(x, w, q, dt):" if general else "def step(x, w):"
    lines = [head, f"    {', '.join(X)}, = x", f"    {', '.join(f'w{j}' for j in range(d))}, = w"]
    n_q = len(design.parameters.names) if general and design.parameters is not None else 0
    if n_q:
        lines.append(f"    {', '.join(f'q{j}' for j in range(n_q))}, = q")
    steps = 10 if integrator == "euler10" else substeps
    if general:
        lines.append(f"    h = dt / {steps}")
        h, h2, h6 = "h", "h2", "h6"
        lines.append("    h2, h6 = h / 2, h / 6")
    else:
        hv = dt / steps
        h, h2, h6 = repr(hv), repr(hv / 2), repr(hv / 6)
    lines.append(f"    for _ in range({steps}):")

    def stage(at: list[str], k: str) -> None:
        """Evaluate the field at the points ``at`` into ``k0..`` (``k`` is the prefix)."""
        lines.extend(f"        y{i} = {at[i]}" for i in range(n))
        lines.extend(f"        {ln}" for ln in body)
        lines.extend(f"        {k}{i} = {outs[i]}" for i in range(n))

    if integrator == "euler10":
        stage(X, "k")
        lines.extend(f"        {X[i]} = {X[i]} + {h} * k{i}" for i in range(n))
    else:
        stage(X, "k1_")
        for s, c in ((2, h2), (3, h2), (4, h)):
            stage([f"{X[i]} + {c} * k{s - 1}_{i}" for i in range(n)], f"k{s}_")
        lines.extend(f"        {X[i]} = {X[i]} + {h6} * (k1_{i} + 2.0 * (k2_{i} + k3_{i}) + k4_{i})"
                     for i in range(n))
    lines.append(f"    return ({', '.join(X)},)")
    return "\n".join(lines) + "\n"


def make_step(design: Design, *, integrator: str = "rk4", substeps: int = 2,
              general: bool = False) -> Step:
    """The flow map over one low-level period, ``step(x, w) -> x(t + dt)``.

    Compiled once per (f, g, names, dt, integrator, substeps) and cached, so
    repeated simulations of one design pay the sympy cost once.

    Parameters
    ----------
    design : Design
    integrator : {"rk4", "euler10"}
    substeps : int
        RK4 steps per low-level period (ignored by ``"euler10"``, which always
        takes 10 Euler steps).
    general : bool
        ``step(x, w, q, dt) -> x(t + dt)`` instead: the plant with the
        parameter values ``q`` (in the order of ``design.parameters.names``;
        ``()`` without ``[system.parameters]``) over an interval ``dt`` (the
        zero-order hold of a jittered sample), for :mod:`mrverify.loop.batch`.

    Examples
    --------
    >>> from mrverify.design import load_embedded
    >>> step = make_step(load_embedded())
    >>> [round(v, 9) for v in step((0.0, 0.0, 0.0, 0.0), (1.0,))]
    [2.68e-07, 0.000534963, -1.009e-06, -0.002017788]
    >>> make_step(load_embedded(), general=True)((0.0,) * 4, (1.0,), (), 0.001) == step((0.0,) * 4, (1.0,))
    True
    """
    if integrator not in INTEGRATORS:
        raise ValueError(f"integrator must be one of {', '.join(INTEGRATORS)}, got {integrator!r}")
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise ValueError(f"substeps must be a positive integer, got {substeps!r}")
    substeps = substeps if integrator == "rk4" else 10
    params = design.parameters
    key = (sympy.ImmutableMatrix(design.f), sympy.ImmutableMatrix(design.g), tuple(design.states),
           tuple(design.inputs), float(design.low_level_period), integrator, substeps, bool(general),
           None if params is None or not general else
           (params.names, sympy.ImmutableMatrix(params.f), sympy.ImmutableMatrix(params.g)))
    step = _STEPS.get(key)
    if step is None:
        namespace = dict(vars(math))
        namespace.update(abs=abs, min=min, max=max)
        exec(_source(design, integrator, substeps, general), namespace)  # noqa: S102
        step = namespace["step"]
        step.__doc__ = (f"{integrator} ({substeps} sub-steps) over "
                        f"{'dt (an argument)' if general else f'dt = {design.low_level_period} s'}")
        if len(_STEPS) >= 32:
            _STEPS.pop(next(iter(_STEPS)))
        _STEPS[key] = step
    return step


_STEPS: dict[tuple, Step] = {}


class PlanningFlow:
    """Exact flow of ``x_bar_dot = A x_bar + B v`` sampled every ``dt``, v held ``steps`` samples.

    Examples
    --------
    >>> flow = PlanningFlow(np.zeros((1, 1)), np.ones((1, 1)), 0.1, 3)
    >>> flow.sequence(np.zeros(1), np.ones(1)).ravel().round(3).tolist()
    [0.0, 0.1, 0.2, 0.3]
    """

    def __init__(self, A: np.ndarray, B: np.ndarray, dt: float, steps: int) -> None:
        A = np.asarray(A, dtype=float)
        B = np.asarray(B, dtype=float).reshape(A.shape[0], -1)
        n, d = B.shape
        M = np.zeros((n + d, n + d))
        M[:n, :n], M[:n, n:] = A * dt, B * dt
        E = sla.expm(M)
        self.A_d, self.B_d = E[:n, :n], E[:n, n:]
        self.steps = int(steps)
        powers = np.empty((self.steps + 1, n, n))
        inputs = np.empty((self.steps + 1, n, d))
        powers[0], inputs[0] = np.eye(n), np.zeros((n, d))
        for k in range(self.steps):
            powers[k + 1] = self.A_d @ powers[k]
            inputs[k + 1] = self.A_d @ inputs[k] + self.B_d
        self._powers, self._inputs = powers, inputs
        self._M = M / dt                       # [[A, B], [0, 0]]

    def shifted(self, xbar: np.ndarray, v: np.ndarray, offsets: np.ndarray) -> np.ndarray:
        """``x_bar(t + tau)`` from ``x_bar(t)`` with ``v`` held, for small offsets ``tau``.

        ``xbar`` has shape (L, r, n), ``v`` (L, d) and ``offsets`` (L, r) (seconds,
        of either sign; a jittered sample's offset from its grid time). The
        exponential series of ``[[A, B], [0, 0]] tau`` is summed until its terms
        vanish in double precision (``expm`` per offset when ``|M| tau > 1/2``).

        Examples
        --------
        >>> flow = PlanningFlow(np.zeros((1, 1)), np.ones((1, 1)), 0.1, 3)
        >>> flow.shifted(np.zeros((1, 2, 1)), np.ones((1, 1)), np.array([[0.0, -0.02]])).ravel().tolist()
        [0.0, -0.02]
        """
        xbar = np.asarray(xbar, dtype=float)
        L, r, n = xbar.shape
        tau = np.asarray(offsets, dtype=float).reshape(L, r, 1)
        z = np.concatenate([xbar, np.broadcast_to(np.asarray(v, float)[:, None, :], (L, r, v.shape[-1]))],
                           axis=2)
        M = self._M
        if np.abs(M).sum(axis=1).max(initial=0.0) * np.abs(tau).max(initial=0.0) > 0.5:
            out = np.empty_like(xbar)
            for a in range(L):
                for b in range(r):
                    out[a, b] = (sla.expm(M * tau[a, b, 0]) @ z[a, b])[:n]
            return out
        out, term = z.copy(), z
        for k in range(1, 60):
            term = (term @ M.T) * (tau / k)
            out = out + term
            if not np.any(np.abs(term) > 1e-18 * (1.0 + np.abs(out))):
                break
        return out[:, :, :n]

    def sequence(self, xbar0: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``x_bar`` at samples 0..steps from ``xbar0`` with ``v`` held, shape (steps + 1, n)."""
        n, d = self._inputs.shape[1:]
        return self.sequences(np.asarray(xbar0, dtype=float).reshape(1, n),
                              np.asarray(v, dtype=float).reshape(1, d))[0]

    def sequences(self, xbar0: np.ndarray, v: np.ndarray) -> np.ndarray:
        """:meth:`sequence` of L starts at once: ``xbar0`` (L, n), ``v`` (L, d) -> (L, steps + 1, n).

        Summed term by term in a fixed order (elementwise, no matrix product), so that each
        row is the same floats whatever L: a trial's plan does not depend on its batch.

        Examples
        --------
        >>> flow = PlanningFlow(np.zeros((1, 1)), np.ones((1, 1)), 0.1, 2)
        >>> flow.sequences(np.zeros((2, 1)), np.array([[1.0], [2.0]]))[:, :, 0].round(3).tolist()
        [[0.0, 0.1, 0.2], [0.0, 0.2, 0.4]]
        """
        P, Q = self._powers, self._inputs
        n, d = Q.shape[1:]
        X = np.asarray(xbar0, dtype=float)
        V = np.asarray(v, dtype=float)
        out = P[None, :, :, 0] * X[:, None, None, 0]
        for j in range(1, n):
            out = out + P[None, :, :, j] * X[:, None, None, j]
        for j in range(d):
            out = out + Q[None, :, :, j] * V[:, None, None, j]
        return out
