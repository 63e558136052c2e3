"""Issue 6, item 3: bag analysis against reading the bag with rosbags alone.

Not written yet: it lands with the bag tools (``chatter_analyze`` on a 30-minute simulated
session against reading and deserialising every message with rosbags in the same run;
peak memory of the 30-minute session against the 1-minute one). Until then :func:`run`
says so and the bench reports these figures as null with that reason.
"""

from __future__ import annotations

from typing import Any

from chatter_monitor.bench.common import PartUnavailable, Row, Settings

__all__ = ["KEYS", "ROWS", "TITLE", "run"]

TITLE = "bag analysis against a bare rosbags read (issue 6 item 3)"
KEYS = ("bag_ratio_to_rosbags_read", "bag_realtime_factor", "bag_memory_ratio_30_to_1")
ROWS = (
    Row("bag_ratio_to_rosbags_read", "30-min session analysis / bare rosbags read", "x",
        "<= 1.3"),
    Row("bag_realtime_factor", "session duration / analysis wall time", "x"),
    Row("bag_memory_ratio_30_to_1", "peak memory, 30-min session / 1-min session", "x",
        "<= 1.5"),
)


def run(settings: Settings | None = None) -> dict[str, Any]:
    """Not available yet (see the module docstring)."""
    raise PartUnavailable("the bag-analysis benchmark is not written yet: it lands with the "
                          "bag tools (issue 6 item 3)")
