"""The certified runtime: the controller a certificate describes, every plan monitored.

:func:`load_certified` builds it from a certificate file (and the design file whose SHA-256 the
certificate records), refusing a certificate the independent checker does not verify or whose
theorem is not proved. :mod:`~mrverify.runtime.data` turns the certificate's exact data into
the monitor's table and the planner's float data, :mod:`~mrverify.runtime.monitor` is the plan
monitor, :mod:`~mrverify.runtime.controller` the planner, low level and fallback.
"""

from mrverify.runtime.controller import (
    REFUSED,
    CertifiedPlanner,
    CertifiedRuntime,
    MonitorCounts,
    Refusal,
    load_certified,
    monitor_counts,
)
from mrverify.runtime.data import MonitorTable, Row, monitor_table, planner_data
from mrverify.runtime.monitor import Decision, check_plan

__all__ = ["REFUSED", "CertifiedPlanner", "CertifiedRuntime", "Decision", "MonitorCounts",
           "MonitorTable", "Refusal", "Row", "check_plan", "load_certified", "monitor_counts",
           "monitor_table", "planner_data"]
