"""Resource limits of a design file, checked on loading (README, "Design files").

Every limit keeps the work a design asks for bounded: nothing a design file
says allocates beyond the machine or runs without end. A value beyond a
limit is a :class:`~mrverify.errors.DesignError` naming the key and the limit.
"""

from __future__ import annotations

from fractions import Fraction

__all__ = ["LIMITS"]

#: The limits (expression limits are in :data:`mrverify.design.expr.LIMITS`).
LIMITS = {
    "file_bytes": 1_000_000,          # size of the design file
    # number of states: `mrverify sets` on a coupled stable chain (benchmarks/bench_states.py):
    # n = 8: 0.6 s CPU, n = 12: 4 s (122 facets of X_F), n = 16: over 200 s (not finished)
    "states": 12,
    "inputs": 4,                      # number of inputs
    "magnitude": Fraction(10**12),    # |x| of every finite number in the file
    "horizon": 500,                   # planner.horizon
    "facets": 1024,                   # sets.S_e_outer.facets
    "rows": 1000,                     # rows of a set given as {A, b}
    "planner_period": (Fraction(1, 10**4), Fraction(10**4)),    # seconds
    "low_level_period": (Fraction(1, 10**6), Fraction(10)),     # seconds
    "steps_per_period": 100_000,      # planner_period / low_level_period
    "simulation_steps": 10_000_000,   # simulation.duration / low_level_period
    "semi_axes": (Fraction(1, 10**9), Fraction(10**9)),
    "sampled_data_margin": 10**6,     # low_level.sampled_data_margin (a CBF row offset)
    "growth": Fraction(10**8),        # exp(max Re eig(A) * planner_period), see load.py
}
