"""The node benchmark's bare rclpy subscribers, each in a process of its own.

``python -m bench.baresub --executor events|single_threaded --out FILE``: the floor, taking
the load with the node's input QoS and no processing, each callback noting the latency
(receive time minus the header stamp), beside an empty timer at :data:`RATE_HZ`.

``python -m bench.baresub --observe --out FILE``: the observer, noting the wall-clock arrival
(``time.time_ns()``, the load's clock) of each message on :data:`NODE_TOPICS`; it prints
``READY`` once both have their publisher.

Each spins as the node does (:mod:`chatter_monitor.ros.executor`) and on SIGINT or SIGTERM
writes ``FILE`` (JSON) and exits.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
import time
from array import array
from functools import partial
from pathlib import Path

__all__ = ["NODE_TOPICS", "RATE_HZ", "main"]

RATE_HZ = 100.0
"""The empty timer's rate: the node's default ``rate_hz``."""
NODE_TOPICS = {"speed_margin": "/chatter_monitor/speed_margin",
               "real_part": "/chatter_monitor/driveline/real_part"}
"""What the observer notes: the node's figures."""
WAIT_TIMEOUT_S = 60.0
"""The observer's longest wait for the node's publishers."""


def main(argv: list[str] | None = None) -> int:
    """Subscribe until signalled, then write what was received (see the module docstring)."""
    ap = argparse.ArgumentParser(prog="python -m bench.baresub")
    mode = ap.add_mutually_exclusive_group(required=True)
    mode.add_argument("--executor", choices=("events", "single_threaded"))
    mode.add_argument("--observe", action="store_true")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)

    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.signals import SignalHandlerOptions
    from std_msgs.msg import Float64

    from bench.loadpub import default_inputs
    from chatter_monitor.ros.executor import make_executor, spin_until
    from chatter_monitor.ros.node import input_qos

    stop = threading.Event()
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, lambda *_: stop.set())
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("chatter_bench_observer" if args.observe else "chatter_bench_bare")
    clock = time.time_ns
    status = 0
    if args.observe:
        arrivals = {name: array("q") for name in NODE_TOPICS}
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        subs = [node.create_subscription(
            Float64, topic, lambda _msg, a=arrivals[name]: a.append(clock()), qos)
            for name, topic in NODE_TOPICS.items()]
        deadline = time.monotonic() + WAIT_TIMEOUT_S

        def wait_for_publishers() -> None:
            nonlocal status
            if all(s.get_publisher_count() > 0 for s in subs):
                print("READY", flush=True)
                waiting.cancel()
            elif time.monotonic() > deadline:
                print("the node's topics have no publisher", file=sys.stderr)
                status = 2
                stop.set()

        waiting = node.create_timer(0.05, wait_for_publishers)
        executor = make_executor(node).executor
    else:
        inputs = default_inputs()
        counts = dict.fromkeys(inputs, 0)
        latency_ns = array("q")

        def on_message(role: str, msg: object) -> None:
            counts[role] += 1
            h = msg.header.stamp  # type: ignore[attr-defined]
            latency_ns.append(clock() - (h.sec * 1_000_000_000 + h.nanosec))

        qos = input_qos("best_effort", 100)
        subs = [node.create_subscription(cls, topic, partial(on_message, role), qos)
                for role, (topic, cls) in inputs.items()]
        node.create_timer(1.0 / RATE_HZ, lambda: None)
        executor, executor_name, _ = make_executor(node, args.executor)
    try:
        spin_until(executor, stop)
    finally:
        record: dict[str, object]
        if args.observe:
            record = {k: list(v) for k, v in arrivals.items()}
        else:
            record = {"executor": executor_name, "received": counts,
                      "latency_us": [round(x / 1000.0, 1) for x in latency_ns]}
        Path(args.out).write_text(json.dumps(record))
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
        rclpy.try_shutdown()
    return status


if __name__ == "__main__":
    raise SystemExit(main())
