"""Issue 6, item 4: the live node under load, against bare rclpy subscribers.

Not written yet: it lands with the live node (a load publisher in another process sending
the four inputs at 1 kHz each, the node at ``rate_hz`` 100, and in the same run bare
subscribers on the single-threaded and the events executor; ``make bench`` runs 60 s of
it, ``make soak`` 10 minutes). Until then :func:`run` says so and the bench reports these
figures as null with that reason.
"""

from __future__ import annotations

from typing import Any

from chatter_monitor.bench.common import PartUnavailable, Row, Settings

__all__ = ["KEYS", "ROWS", "TITLE", "run"]

TITLE = "live node under a 4 x 1 kHz load (issue 6 item 4)"
KEYS = ("node_messages_lost", "node_missed_cycles", "node_latency_p99_ms",
        "node_cpu_ratio_to_bare", "node_rss_growth_mb")
ROWS = (
    Row("node_messages_lost", "messages lost", "", "== 0"),
    Row("node_missed_cycles", "cycles missed", "", "== 0"),
    Row("node_latency_p99_ms", "input to published margin, p99", "ms", "< 5"),
    Row("node_cpu_ratio_to_bare", "node CPU / best bare subscriber's", "x", "<= 1.5"),
    Row("node_rss_growth_mb", "RSS growth over the run", "MB", "< 5"),
)


def run(settings: Settings | None = None) -> dict[str, Any]:
    """Not available yet (see the module docstring)."""
    raise PartUnavailable("the node-under-load benchmark is not written yet: it lands with "
                          "the live node (issue 6 item 4)")
