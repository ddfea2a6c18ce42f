"""Properties 1-4 of your design in your own test suite (pytest + hypothesis).

Strategies draw what Theorem 1 covers (:mod:`mrverify.falsify.attack`):
initial states in ``X_d ∩ S_x`` from which the MPC is feasible, initial
errors in S_e and a point of ``{x_bar^-} ⊕ S_e`` at one reset; and, when the
design file has an ``[uncertainty]`` table (:mod:`mrverify.design.uncertainty`),
what it declares: an input disturbance and the plant's parameters in their
ranges, and the trial's seed for its sensor noise and jitter (so a failing
example hypothesis shrinks and prints replays bit for bit).
:func:`assert_properties` simulates one trial and fails with the property,
the constraint, the time and the margin. A passing test is evidence about
the trials hypothesis drew, not a proof. Trials run the low-level flow compiled
with numba wherever it applies, as campaigns do (``engine="auto"`` of
:func:`~mrverify.falsify.evaluate.campaign_engine`), else in Python.

Example (``examples/testing/test_my_design.py``)::

    from hypothesis import given, settings
    from mrverify.testing import assert_properties, trials

    DESIGN = "my_design.toml"

    @settings(max_examples=10, deadline=None)
    @given(trials(DESIGN, duration=1.0))
    def test_properties_1_to_4(trial):
        assert_properties(DESIGN, trial, duration=1.0)
"""

from __future__ import annotations

import os
from pathlib import Path

from mrverify.falsify.attack import TrialInput
from mrverify.falsify.evaluate import Evaluator, Setup, default_attacked
from mrverify.falsify.robustness import Robustness, robustness
from mrverify.loop.properties import DEFAULT_TOL

__all__ = ["assert_properties", "initial_states", "trials"]

_EVALUATORS: dict[Setup, Evaluator] = {}


_ENGINES: dict[tuple, str] = {}


def _engine(path: str, controller: str) -> str:
    """The campaigns' ``auto`` engine for the design file (numba wherever the compiled flow
    applies: :func:`mrverify.falsify.evaluate.campaign_engine`), once per file version."""
    from mrverify.design import load_design
    from mrverify.falsify.evaluate import campaign_engine

    st = os.stat(path)
    key = (os.path.abspath(path), st.st_mtime_ns, st.st_size, controller)
    if key not in _ENGINES:
        _ENGINES[key] = campaign_engine(load_design(path), controller, "auto")
    return _ENGINES[key]


def _evaluator(design, controller: str, duration: float | None, errors: bool | None,
               tol: float = DEFAULT_TOL, attacked=None, box=None) -> Evaluator:
    path = str(getattr(design, "path", design))
    if not Path(path).is_file():
        raise ValueError(f"design: expected a design file path (or a Design loaded from one), "
                         f"got {path!r}")
    if duration is None:
        from mrverify.design import load_design

        duration = load_design(path).duration
    setup = Setup(os.fspath(path), controller, float(duration), 1, float(tol),
                  tuple(attacked) if attacked else default_attacked(controller), errors,
                  None if box is None else (tuple(map(float, box[0])), tuple(map(float, box[1]))),
                  engine=_engine(path, controller))
    ev = _EVALUATORS.get(setup)
    if ev is None:
        ev = _EVALUATORS[setup] = Evaluator(setup)
    return ev


def trials(design, *, controller: str = "proposed", duration: float | None = None,
           errors: bool | None = None, box=None):
    """A hypothesis strategy of :class:`~mrverify.falsify.attack.TrialInput` for ``design``.

    Parameters
    ----------
    design : path or Design
        The design file (a Design must have been loaded from a file).
    controller : {"proposed", "linear-mpc"}
    duration : float, optional
        Seconds per trial (the number of resets a reset error may hit); default the design's.
    errors : bool, optional
        Draw an initial error and a reset point too (default: for ``"proposed"``).
    box : (lower, upper), optional
        Draw initial states in this box only (intersected with X_d and the design's
        verification domain): the region your test is about.
    """
    from hypothesis import strategies as st

    ev = _evaluator(design, controller, duration, errors, box=box)
    dim = ev.space.dim
    unit = st.floats(min_value=0.0, max_value=1.0, allow_nan=False)
    return st.lists(unit, min_size=dim, max_size=dim).map(ev.space.decode)


def initial_states(design, *, controller: str = "proposed", box=None):
    """A hypothesis strategy of initial states (tuples) in ``X_d ∩ S_x`` with the MPC feasible
    (and in ``box``, when given)."""
    return trials(design, controller=controller, errors=False, box=box).map(lambda t: t.x0)


def assert_properties(design, trial: TrialInput | tuple | None = None, *,
                      controller: str = "proposed", duration: float | None = None,
                      properties: tuple[str, ...] | None = None,
                      tol: float = DEFAULT_TOL) -> Robustness:
    """Simulate one trial and assert Properties 1-4 (or ``properties``) hold along it.

    Parameters
    ----------
    design : path or Design
    trial : TrialInput or initial state, optional
        Default: the design's ``simulation.initial_state`` with no error (and
        none of the ``[uncertainty]`` table: only a TrialInput carries it).
    controller, duration
        As for :func:`trials`.
    properties : tuple of str, optional
        Default: 1-4 for the proposed strategy, 1 and 3 for a baseline.
    tol : float
        A margin below ``-tol`` fails.

    Returns
    -------
    Robustness
        The margins (so a test can also assert how large they are).

    Raises
    ------
    AssertionError
        Naming the first violated property, its constraint, time and margin.
    """
    ev = _evaluator(design, controller, duration, None, tol, properties)
    n = ev.design.n
    if trial is None:
        trial = TrialInput(tuple(float(v) for v in ev.design.initial_state), (0.0,) * n, None, None)
    elif not isinstance(trial, TrialInput):
        trial = TrialInput(tuple(float(v) for v in trial), (0.0,) * n, None, None)
    (traj,) = ev.simulate([trial], vector_min=4)     # one trial: the scalar loop, faster
    rob = robustness(traj, ev.design, tol=tol, attacked=ev.setup.attacked)
    first = rob.first_violation()
    if first is not None:
        raise AssertionError(
            f"{first.name} violated ({ev.label}, {ev.design.name}): first at t = {first.first_t} s "
            f"({first.first_where}); worst margin {first.margin:.6g} at t = {first.t} s "
            f"({first.where}); trial {trial}")
    return rob
