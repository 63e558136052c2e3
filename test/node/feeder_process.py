"""A publisher of the node's four inputs in a process of its own, for a test to kill.

``python feeder_process.py DOMAIN_ID OPERATING_POINT_JSON`` publishes the operating point as
the harness's :class:`node_harness.Feeder` does (100 Hz, wall-clock stamps) in ROS domain
DOMAIN_ID until SIGINT or SIGTERM (or SIGKILL, which is the point), and prints ``ready`` once
its publishers exist.
"""

from __future__ import annotations

import json
import signal
import sys
import threading
from pathlib import Path
from types import SimpleNamespace

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

sys.path.insert(0, str(Path(__file__).resolve().parent))

from node_harness import Feeder

from chatter_monitor.model import OperatingPoint


def main() -> int:
    domain, op = int(sys.argv[1]), OperatingPoint(**json.loads(sys.argv[2]))
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    context = Context()
    rclpy.init(context=context, domain_id=domain,
               signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = rclpy.create_node("chatter_monitor_test_feeder", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    Feeder(SimpleNamespace(node=node), op)
    print("ready", flush=True)
    try:
        while not stop.is_set() and context.ok():
            executor.spin_once(timeout_sec=0.05)
    finally:
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    return 0


if __name__ == "__main__":
    sys.exit(main())
