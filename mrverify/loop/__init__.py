"""The closed loop: hybrid simulator, its record, and monitors of Properties 1-4."""

from mrverify.loop.hybrid import simulate
from mrverify.loop.properties import PropertyResult, monitor_properties
from mrverify.loop.trajectory import Event, Trajectory, csv_columns

__all__ = ["Event", "PropertyResult", "Trajectory", "csv_columns", "monitor_properties", "simulate"]
