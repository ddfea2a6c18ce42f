"""The closed loop: hybrid simulator, its record and files, and monitors of Properties 1-4."""

from mrverify.loop.hybrid import simulate
from mrverify.loop.properties import PropertyResult, all_passed, monitor_properties
from mrverify.loop.trajectory import (
    TRAJECTORY_FORMATS,
    Event,
    Trajectory,
    csv_columns,
    read_table,
    trajectory_format,
)

__all__ = ["TRAJECTORY_FORMATS", "Event", "PropertyResult", "Trajectory", "all_passed",
           "csv_columns", "monitor_properties", "read_table", "simulate", "trajectory_format"]
