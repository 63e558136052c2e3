"""The node benchmark's floor: a bare rclpy subscriber taking the same load, no processing.

``python -m bench.baresub --executor events|single_threaded --out FILE`` subscribes to the
four inputs with the node's input QoS, each callback noting the latency (receive time minus
the header stamp), beside an empty timer at :data:`RATE_HZ`, on the node's executor. On
SIGINT or SIGTERM it writes ``FILE`` (JSON: counts per topic, latencies in us, timer calls).
"""

from __future__ import annotations

import argparse
import json
import signal
import threading
import time
from array import array
from functools import partial
from pathlib import Path

__all__ = ["RATE_HZ", "main"]

RATE_HZ = 100.0
"""The empty timer's rate: the node's default ``rate_hz``."""


def main(argv: list[str] | None = None) -> int:
    """Subscribe until signalled, then write the counts (see the module docstring)."""
    ap = argparse.ArgumentParser(prog="python -m bench.baresub")
    ap.add_argument("--executor", choices=("events", "single_threaded"), required=True)
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)

    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from bench.loadpub import default_inputs
    from chatter_monitor.ros.executor import make_executor, spin_until
    from chatter_monitor.ros.node import input_qos

    stop = threading.Event()
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, lambda *_: stop.set())
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("chatter_bench_bare")
    inputs = default_inputs()
    counts = dict.fromkeys(inputs, 0)
    latency_ns = array("q")
    clock = time.time_ns

    def on_message(role: str, msg: object) -> None:
        counts[role] += 1
        h = msg.header.stamp  # type: ignore[attr-defined]
        latency_ns.append(clock() - (h.sec * 1_000_000_000 + h.nanosec))

    timer_calls = [0]

    def on_timer() -> None:
        timer_calls[0] += 1

    qos = input_qos("best_effort", 100)
    subs = [node.create_subscription(cls, topic, partial(on_message, role), qos)
            for role, (topic, cls) in inputs.items()]
    node.create_timer(1.0 / RATE_HZ, on_timer)
    executor, executor_name, _ = make_executor(node, args.executor)
    try:
        spin_until(executor, stop)
    finally:
        Path(args.out).write_text(json.dumps({
            "executor": executor_name, "received": counts, "timer_calls": timer_calls[0],
            "latency_us": [round(x / 1000.0, 1) for x in latency_ns],
            "subscriptions": len(subs)}))
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
