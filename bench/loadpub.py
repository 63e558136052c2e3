"""The node benchmark's load: the four inputs at a fixed rate each, from a process of its own.

``python -m bench.loadpub --rate 1000 --duration 60 --warmup 10`` publishes the node's default
inputs (the suspension's JointState with the rear wheel's spin too) on an absolute schedule (a
stall over 0.1 s restarts it), each stamped with its send time (``time.time_ns()``) and holding
the reference region's middle point with small noise. Once every topic has a subscriber (and
:data:`SETTLE_S` more) it prints ``READY``, ``START <ns>``, ``WARM <ns>``, ``END <ns>``, then
a JSON line: messages sent per role, schedule restarts and the gaps between ticks.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from array import array

__all__ = ["default_inputs", "main"]

WAIT_TIMEOUT_S = 60.0
"""Longest wait for a subscriber on every topic."""
SETTLE_S = 1.0
"""Seconds between matching the subscriber and the load (its side of discovery)."""


def default_inputs() -> dict[str, tuple[str, type]]:
    """The node's default inputs (the optional wheel speed is off): role -> (topic, type)."""
    from chatter_monitor.node_config import config_from_values
    from chatter_monitor.ros.node import message_class

    return {i.role: (i.topic, message_class(i.type_name))
            for i in config_from_values({}).inputs}


def main(argv: list[str] | None = None) -> int:
    """Publish the load (see the module docstring)."""
    ap = argparse.ArgumentParser(prog="python -m bench.loadpub")
    ap.add_argument("--rate", type=float, default=1000.0, help="messages per second per topic")
    ap.add_argument("--duration", type=float, default=60.0, help="seconds of load")
    ap.add_argument("--warmup", type=float, default=10.0, help="seconds to the WARM line")
    args = ap.parse_args(argv)
    import numpy as np
    import rclpy
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    from bench.common import reference_inputs

    _, region = reference_inputs()
    op = region[len(region) // 2]
    yaw_rate = 9.81 * math.tan(op.roll) / op.speed  # the steady turn's (SAE)
    rng = np.random.default_rng(7)
    noise = rng.standard_normal((4096, 6)).tolist()  # cycled: no RNG call per message

    rclpy.init()
    node = rclpy.create_node("chatter_bench_load")
    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)
    inputs = default_inputs()
    pubs = [node.create_publisher(cls, topic, qos) for topic, cls in inputs.values()]
    speed, imu, joint, wrench = msgs = [cls() for _, cls in inputs.values()]
    sends = [(msg, pub.publish) for msg, pub in zip(msgs, pubs, strict=True)]
    joint.name = ["swingarm", "rear_wheel"]  # the wheel spin feeds the mode estimator
    wheel_speed = op.speed / 0.32  # rad/s: about a racing rear tyre's rolling radius
    imu.orientation.x, imu.orientation.w = math.sin(op.roll / 2.0), math.cos(op.roll / 2.0)
    force = wrench.wrench.force
    try:
        deadline = time.monotonic() + WAIT_TIMEOUT_S
        while any(p.get_subscription_count() < 1 for p in pubs):
            if time.monotonic() > deadline:
                print("no subscriber on every topic within the wait timeout", file=sys.stderr)
                return 2
            time.sleep(0.02)
        print("READY", flush=True)
        time.sleep(SETTLE_S)

        period_ns = round(1e9 / args.rate)
        clock = time.time_ns
        sent = 0
        late = 0
        ticks = array("q")  # when each tick's sends began
        start = clock()
        warm_at = start + round(args.warmup * 1e9)
        end_at = start + round(args.duration * 1e9)
        warned = False
        print(f"START {start}", flush=True)
        next_ns = start
        while True:
            now = clock()
            if now >= end_at:
                break
            if not warned and now >= warm_at:
                print(f"WARM {now}", flush=True)
                warned = True
            if now < next_ns:
                time.sleep((next_ns - now) * 1e-9)
                continue
            if now - next_ns > 100_000_000:  # a stall: start the schedule again from now
                late += 1
                next_ns = now
            n = noise[sent & 4095]
            speed.twist.linear.x = op.speed + 0.05 * n[0]
            imu.angular_velocity.z = -(yaw_rate + 0.002 * n[1])
            joint.position = [op.swingarm_angle + 2e-5 * n[2], 0.0]
            joint.velocity = [0.0, wheel_speed + 0.02 * n[0]]
            force.x, force.y, force.z = (op.fx + 2.0 * n[3], -(op.fy + 2.0 * n[4]),
                                         -(op.fz + 2.0 * n[5]))
            ticks.append(clock())
            for msg, publish in sends:  # each stamped with its own send time
                h = msg.header.stamp
                h.sec, h.nanosec = divmod(clock(), 1_000_000_000)
                publish(msg)
            sent += 1
            next_ns += period_ns
        stop = clock()
        print(f"END {stop}", flush=True)
        gaps = np.diff(ticks)
        print(json.dumps({"sent": dict.fromkeys(inputs, sent), "late_restarts": late,
                          "start_ns": start, "end_ns": stop, "rate_hz": args.rate,
                          "achieved_rate_hz": sent / ((stop - start) * 1e-9),
                          "send_gap_p99_ms": float(np.percentile(gaps, 99)) * 1e-6
                          if len(gaps) else None,
                          "send_gap_max_ms": float(gaps.max()) * 1e-6 if len(gaps) else None,
                          "send_gaps_over_2ms": int(np.sum(gaps > 2_000_000))}),
              flush=True)
        time.sleep(0.5)  # let the last reliable samples go out before the writers vanish
    except KeyboardInterrupt:
        return 130
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
