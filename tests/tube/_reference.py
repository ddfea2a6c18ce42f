"""Reference data of the authors' published code (see shared/reference/README.md)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

REF = Path(__file__).resolve().parents[2].parent / "shared" / "reference" / "published-code"

# Continuous-time planning model of the published code (state p, v, theta, omega).
A_CT = np.array([[0.0, 1.0, 0.0, 0.0],
                 [0.0, (11.5 + 68.4) / (-23.7), 9.8 / (-23.7), 0.0],
                 [0.0, 0.0, 0.0, 1.0],
                 [0.0, (-58.8 - 234.5) / (-23.7), -208.3 / (-23.7), 0.0]])
B_CT = np.array([[0.0], [12.8 / 23.7], [0.0], [-47.9 / 23.7]])
STATES = ["p_x", "v_x", "theta", "omega"]


def load(period: float, name: str) -> np.ndarray:
    """One published-code matrix, or skip the test when the reference is absent."""
    path = REF / f"parameter_dt_mpc_{period}" / f"{name}.txt"
    if not path.is_file():
        pytest.skip(f"reference data not found at {path} (shared/reference is not checked out)")
    return np.atleast_1d(np.loadtxt(path))
