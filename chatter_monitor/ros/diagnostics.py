"""The ``/diagnostics`` message of the driveline status, as diagnostic_updater would publish it.

One :class:`~diagnostic_msgs.msg.DiagnosticStatus` named
:data:`~chatter_monitor.driveline_status.STATUS_NAME`: the level (OK / WARN / ERROR / STALE)
and message from :class:`chatter_monitor.health.HealthMonitor`, and the key-values of
:func:`chatter_monitor.driveline_status.driveline_key_values`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from chatter_monitor.driveline_status import STATUS_NAME

if TYPE_CHECKING:
    from builtin_interfaces.msg import Time

    from chatter_monitor.health import Level

__all__ = ["diagnostic_array"]


def diagnostic_array(
    stamp: Time,
    level: Level,
    message: str,
    hardware_id: str,
    key_values: list[tuple[str, str]],
) -> DiagnosticArray:
    """The ``/diagnostics`` message: one status, stamped ``stamp`` (the node's clock)."""
    status = DiagnosticStatus(
        level=bytes([int(level)]), name=STATUS_NAME, message=message,
        hardware_id=hardware_id,
        values=[KeyValue(key=k, value=v) for k, v in key_values])
    array = DiagnosticArray(status=[status])
    array.header.stamp = stamp
    return array
