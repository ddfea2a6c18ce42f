"""Reference data of the authors' published code (copied into ``tests/data``, see its README)."""

from __future__ import annotations

import numpy as np

from tests.data import published

# Continuous-time planning model of the published code (state p, v, theta, omega).
A_CT = np.array([[0.0, 1.0, 0.0, 0.0],
                 [0.0, (11.5 + 68.4) / (-23.7), 9.8 / (-23.7), 0.0],
                 [0.0, 0.0, 0.0, 1.0],
                 [0.0, (-58.8 - 234.5) / (-23.7), -208.3 / (-23.7), 0.0]])
B_CT = np.array([[0.0], [12.8 / 23.7], [0.0], [-47.9 / 23.7]])
STATES = ["p_x", "v_x", "theta", "omega"]


def load(period: float, name: str) -> np.ndarray:
    """One published-code matrix of ``parameter_dt_mpc_<period>/`` (a writable copy)."""
    return np.array(published.parameter(period, name))
