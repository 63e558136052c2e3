"""``chatter_monitor_node`` with a probe on its analysis cycle, for the node benchmark.

``python -m bench.nodeprobe --probe-out FILE --ros-args ...`` runs the node's own ``main()``
and notes, per cycle, the wall clock (``time.time_ns()``, the load's clock) at its start and
end and the stamp of the newest input its estimate holds, and each garbage collection. On
SIGINT it writes ``FILE`` (JSON: those, the messages received per role, the executor).
"""

from __future__ import annotations

import gc
import json
import sys
import time
from array import array
from pathlib import Path

__all__ = ["main"]


def main(argv: list[str] | None = None) -> int:
    """Run the probed node (see the module docstring)."""
    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) < 2 or args[0] != "--probe-out":
        print("usage: python -m bench.nodeprobe --probe-out FILE "
              "[--ros-args ...]", file=sys.stderr)
        return 2
    out = Path(args[1])
    rest = args[2:]

    from chatter_monitor.ros import node as node_module

    cls = node_module.ChatterMonitorNode
    original = cls._cycle
    starts, ends, newest = array("q"), array("q"), array("q")
    nodes: list[object] = []
    clock = time.time_ns

    def probed(self: node_module.ChatterMonitorNode, t_ns: int) -> None:
        t0 = clock()
        original(self, t_ns)
        t1 = clock()
        starts.append(t0)
        ends.append(t1)
        est = self._estimate
        stamp = -1
        if est is not None and est.now_ns is not None:
            ages = [a for a in est.ages.values() if a is not None]
            if ages:
                stamp = est.now_ns - round(min(ages) * 1e9)
        newest.append(stamp)
        if not nodes:
            nodes.append(self)

    gc_pauses: list[tuple[int, int, int]] = []  # (generation, start ns, duration ns)
    gc_start = [0]

    def on_gc(phase: str, info: dict[str, int]) -> None:
        if phase == "start":
            gc_start[0] = time.perf_counter_ns()
        else:
            gc_pauses.append((info["generation"], time.time_ns(),
                              time.perf_counter_ns() - gc_start[0]))

    gc.callbacks.append(on_gc)
    cls._cycle = probed  # type: ignore[method-assign]
    try:
        status = node_module.main(["chatter_monitor_node", *rest])
    finally:
        cls._cycle = original  # type: ignore[method-assign]
        node = nodes[0] if nodes else None
        dispatcher = getattr(node, "_dispatcher", None)
        out.write_text(json.dumps({
            "cycle_start_ns": list(starts), "cycle_end_ns": list(ends),
            "newest_input_ns": list(newest),
            **{counts: dict(getattr(dispatcher, counts, {}) or {})
               for counts in ("received", "rejected", "unreadable")},
            "executor": getattr(node, "executor_name", None),
            "gc_pauses": gc_pauses,
        }))
    return status


if __name__ == "__main__":
    raise SystemExit(main())
