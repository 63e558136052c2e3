"""The node benchmark's observer: when the node's figures arrive, in a process of its own.

``python -m bench.observer --out FILE`` notes the wall-clock arrival (``time.time_ns()``) of
each ``~/speed_margin`` and ``~/driveline/real_part`` message, prints ``READY`` once both have
a publisher, and on SIGINT or SIGTERM writes ``FILE`` (JSON: the arrivals per topic).
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
import time
from array import array
from pathlib import Path

__all__ = ["TOPICS", "main"]

TOPICS = {"speed_margin": "/chatter_monitor/speed_margin",
          "real_part": "/chatter_monitor/driveline/real_part"}
WAIT_TIMEOUT_S = 60.0
"""Longest wait for the node's publishers."""


def main(argv: list[str] | None = None) -> int:
    """Observe until signalled (see the module docstring)."""
    ap = argparse.ArgumentParser(prog="python -m bench.observer")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)

    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.signals import SignalHandlerOptions
    from std_msgs.msg import Float64

    from chatter_monitor.ros.executor import make_executor

    stop = threading.Event()
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, lambda *_: stop.set())
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("chatter_bench_observer")
    arrivals = {name: array("q") for name in TOPICS}
    clock = time.time_ns
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    subs = [node.create_subscription(
        Float64, topic, lambda _msg, a=arrivals[name]: a.append(clock()), qos)
        for name, topic in TOPICS.items()]
    executor = make_executor(node).executor
    ready = False
    deadline = time.monotonic() + WAIT_TIMEOUT_S
    try:
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=0.05)
            if not ready and all(s.get_publisher_count() > 0 for s in subs):
                ready = True
                print("READY", flush=True)
            if not ready and time.monotonic() > deadline:
                print("the node's topics have no publisher", file=sys.stderr)
                return 2
    finally:
        Path(args.out).write_text(json.dumps({k: list(v) for k, v in arrivals.items()}))
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
