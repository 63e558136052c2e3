"""``make bench``: the performance figures, each measured beside its floor in one process.

Each part (``bench.<part>``, :data:`PARTS`) has ``TITLE``, ``KEYS`` (headline figures, null
when it cannot run), ``ROWS`` (:class:`~bench.common.Row`) and ``run(settings) -> dict`` (or
:class:`~bench.common.PartUnavailable`). docs/performance.md says what each measures.
"""

import chatter_monitor  # noqa: F401  (first: one BLAS thread, as the node and the tools run)
from bench.common import PartUnavailable, Row, Settings

__all__ = ["PARTS", "PartUnavailable", "Row", "Settings"]

PARTS = ("online", "batched", "bag_analysis", "node")
"""The parts, in the order they run."""
