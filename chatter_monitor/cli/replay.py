"""``chatter_replay``: play a session bag into ROS 2 with its original timing, and /clock.

    chatter_replay BAG [--rate R] [--loop] [--start S] [--duration D] [--topics T ...]
                   [--remap OLD:=NEW ...] [--clock-hz HZ] [--delay S] [--qos POLICY]
                   [--wait-for TOPIC ...] [--wait-timeout S] [--ros-args ...]

Reads the bag with rosbags (:mod:`chatter_monitor.bag.reader`) and publishes each
message's raw CDR as recorded (rclpy's ``Publisher.publish`` takes serialised bytes: no
conversion), on its topic or its remapped name, at its log time scaled by ``--rate``;
publishes rosgraph_msgs/Clock on /clock in bag time so that a node run with
``use_sim_time:=true`` (``chatter_monitor_node``) lives in bag time. With ``--loop`` the
bag starts over when it ends and the clock jumps back to its start (the node's estimator
restarts on a jump back). A progress line is drawn when stdout is a terminal.

``--wait-for`` holds the start until each named topic (as published, /clock included) has
a matched subscriber, and then ``MATCH_SETTLE_S`` more, so that nothing is lost to
discovery: DDS tells a publisher when it has matched a subscriber, not when the subscriber
has matched it back, and until then a volatile subscriber drops what it is sent (Fast DDS:
a first /clock tick lost on a loaded machine).

A damaged bag (a chunk with a bad CRC, a storage file cut short, :mod:`chatter_monitor.
bag.reader`) is played as far as it can be read: past a damaged chunk, up to where a file
breaks off; what could not be played (time range, messages per topic) is printed on stderr
at the end. An empty bag plays nothing.

Exit status: 0 played to the end (or stopped by SIGINT/SIGTERM); 2 bad usage or input (not
a bag, unknown topic, bad remapping, nobody subscribed within ``--wait-timeout``); 3 the bag
is damaged or empty: what could be read was played, what could not is listed.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
import time
from typing import Any

from chatter_monitor.bag.errors import BagInputError, IncompleteBagError
from chatter_monitor.bag.playback import (
    CLOCK_TOPIC,
    Pacer,
    ReplayOptions,
    parse_remap,
    playback_events,
    select_topics,
    unplayed,
)
from chatter_monitor.bag.reader import BagReader

__all__ = ["EXIT_BAD_INPUT", "EXIT_INCOMPLETE", "EXIT_OK", "MATCH_SETTLE_S", "main"]

EXIT_OK = 0
EXIT_BAD_INPUT = 2
EXIT_INCOMPLETE = 3
_ACK_TIMEOUT_S = 2.0  # how long the last reliable messages may take to be acknowledged
MATCH_SETTLE_S = 0.5
"""wall seconds --wait-for waits once its publishers see their subscribers, for the
subscribers to see the publishers (the other half of discovery, which no API reports)"""

_PROG = "chatter_replay"
_HEARTBEAT_S = 0.01  # wall seconds between /clock ticks while waiting for a late message
_PROGRESS_S = 0.25  # wall seconds between progress-line updates


def _say(text: str) -> None:
    print(f"{_PROG}: {text}", file=sys.stderr)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=_PROG,
        description="Publish a session bag's messages on their topics with their original "
                    "timing, and /clock in bag time, for nodes run with use_sim_time.",
        epilog="Exit status: 0 played (or stopped by a signal); 2 bad usage or input; "
               "3 the bag is damaged (a bad chunk, a file cut short) or empty: what could be "
               "read was played, what could not is listed on stderr. ROS arguments go after "
               "--ros-args.",
    )
    p.add_argument("bag", metavar="BAG", help="rosbag2 folder or .mcap file")
    p.add_argument("--rate", type=float, default=1.0,
                   help="playback speed: bag seconds per wall second (default 1)")
    p.add_argument("--loop", action="store_true",
                   help="start over at the end (the clock jumps back to the start)")
    p.add_argument("--start", type=float, default=0.0, metavar="S",
                   help="start S seconds into the bag (default 0)")
    p.add_argument("--duration", type=float, default=None, metavar="D",
                   help="play D seconds of the bag from the start offset (default: to the end)")
    p.add_argument("--topics", nargs="+", default=[], metavar="T",
                   help="publish only these topics (default: all)")
    p.add_argument("--remap", action="append", default=[], metavar="OLD:=NEW",
                   help="publish the bag's topic OLD as NEW (repeatable)")
    p.add_argument("--clock-hz", type=float, default=1000.0, metavar="HZ",
                   help="most /clock messages per second of bag time; 0: no /clock "
                        "(default 1000)")
    p.add_argument("--delay", type=float, default=0.0, metavar="S",
                   help="wait S wall seconds after creating the publishers (discovery) "
                        "before playing (default 0)")
    p.add_argument("--wait-for", nargs="+", default=[], metavar="TOPIC",
                   help="before playing, wait until each of these published topics (/clock "
                        f"too) has a matched subscriber, then {MATCH_SETTLE_S:g} s for the "
                        "subscribers' side of discovery")
    p.add_argument("--wait-timeout", type=float, default=30.0, metavar="S",
                   help="give up (exit 2) if --wait-for is not met within S seconds "
                        "(default 30)")
    p.add_argument("--qos", choices=("reliable", "best_effort"), default="reliable",
                   help="reliability of the publishers (default reliable; a best-effort "
                        "subscriber takes either)")
    return p


def _options(args: argparse.Namespace) -> ReplayOptions:
    if args.rate <= 0.0:
        raise ValueError(f"--rate must be > 0, got {args.rate}")
    if args.start < 0.0:
        raise ValueError(f"--start must be >= 0, got {args.start}")
    if args.duration is not None and args.duration <= 0.0:
        raise ValueError(f"--duration must be > 0, got {args.duration}")
    if args.clock_hz < 0.0:
        raise ValueError(f"--clock-hz must be >= 0, got {args.clock_hz}")
    remaps = dict(parse_remap(r) for r in args.remap)
    topics = tuple("/" + t.lstrip("/") for t in args.topics)
    return ReplayOptions(rate=args.rate, loop=args.loop, start_s=args.start,
                         duration_s=args.duration, topics=topics, remaps=remaps,
                         clock_hz=args.clock_hz)


class _ProgressLine:
    def __init__(self, total_s: float, enabled: bool) -> None:
        self.total_s = total_s
        self.enabled = enabled
        self.last = 0.0

    def show(self, bag_s: float, loop: int, sent: int, force: bool = False) -> None:
        now = time.monotonic()
        if not self.enabled or (not force and now - self.last < _PROGRESS_S):
            return
        self.last = now
        pct = 100.0 * bag_s / self.total_s if self.total_s > 0 else 100.0
        text = (f"\r{_PROG}: {bag_s:8.2f} / {self.total_s:.2f} s ({pct:5.1f} %), "
                f"{sent} messages" + (f", loop {loop}" if loop > 1 else ""))
        sys.stdout.write(text)
        sys.stdout.flush()

    def end(self) -> None:
        if self.enabled:
            sys.stdout.write("\n")
            sys.stdout.flush()


def _play(args: argparse.Namespace, ros_args: list[str]) -> int:
    try:
        options = _options(args)
    except ValueError as err:
        _say(f"error: {err}")
        return EXIT_BAD_INPUT
    try:
        bag = BagReader(args.bag)
        bag.open()
    except BagInputError as err:
        _say(f"error: {err}")
        return EXIT_BAD_INPUT
    except IncompleteBagError as err:  # a storage rosbags cannot open (sqlite3 cut short)
        _say(f"error: {err}")
        return EXIT_INCOMPLETE
    try:
        for problem in bag.problems:
            _say(f"warning: {problem}")
        if bag.info.message_count == 0:
            _say(f"error: {bag.path}: the bag holds no messages: nothing to play")
            return EXIT_INCOMPLETE
        return _publish(bag, options, args, ros_args)
    finally:
        bag.close()


def _publish(bag: BagReader, options: ReplayOptions, args: argparse.Namespace,
             ros_args: list[str]) -> int:
    import rclpy
    from rclpy.duration import Duration
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.signals import SignalHandlerOptions
    from rosgraph_msgs.msg import Clock

    from chatter_monitor.ros.errors import NodeConfigError
    from chatter_monitor.ros.node import message_class

    info = bag.info
    try:
        plan = select_topics(info, options.topics, options.remaps)
    except BagInputError as err:
        _say(f"error: {err}")
        return EXIT_BAD_INPUT
    classes: dict[str, Any] = {}
    for topic, (_, msgtype) in plan.items():
        try:
            classes[topic] = message_class(msgtype)
        except NodeConfigError as err:
            _say(f"warning: not publishing {topic}: {err}")
    if not classes:
        _say(f"error: no topic of {info.path} has an installed message type")
        return EXIT_BAD_INPUT

    stop = threading.Event()  # set by SIGINT or SIGTERM: the replay ends after this message
    rclpy.init(args=[_PROG, "--ros-args", *ros_args] if ros_args else None,
               signal_handler_options=SignalHandlerOptions.NO)
    old = {s: signal.signal(s, lambda signum, frame: stop.set())
           for s in (signal.SIGINT, signal.SIGTERM)}
    reliability = (ReliabilityPolicy.RELIABLE if args.qos == "reliable"
                   else ReliabilityPolicy.BEST_EFFORT)
    try:
        node = rclpy.create_node("chatter_replay")
        pubs = {}
        for topic, cls in classes.items():
            once = info.topics[topic].count <= 1  # e.g. /session/setup: latched
            qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1 if once else 100,
                             reliability=reliability,
                             durability=(DurabilityPolicy.TRANSIENT_LOCAL if once
                                         else DurabilityPolicy.VOLATILE))
            pubs[topic] = node.create_publisher(cls, plan[topic][0], qos)
        clock_pub = (node.create_publisher(Clock, CLOCK_TOPIC, QoSProfile(depth=10))
                     if options.clock_hz > 0 else None)
        by_name = {plan[t][0]: pub for t, pub in pubs.items()}
        if clock_pub is not None:
            by_name[CLOCK_TOPIC] = clock_pub
        missing = _wait_for(by_name, ["/" + t.lstrip("/") for t in args.wait_for],
                            args.wait_timeout, stop)
        if missing:
            _say(f"error: no subscriber on {', '.join(missing)} after {args.wait_timeout:g} s")
            return EXIT_BAD_INPUT
        if args.wait_for:
            time.sleep(MATCH_SETTLE_S)
        if args.delay > 0:
            time.sleep(args.delay)
        code = _loop(bag, options, pubs, clock_pub, Clock, stop)
        # reliable messages still in flight would die with the process: let them land
        for pub in by_name.values():
            pub.wait_for_all_acked(Duration(seconds=_ACK_TIMEOUT_S))
        return code
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)
        rclpy.try_shutdown()


def _wait_for(publishers: dict[str, Any], topics: list[str], timeout_s: float,
              stop: threading.Event) -> list[str]:
    """Wait until each topic's publisher has a matched subscription; the ones that have not."""
    unknown = [t for t in topics if t not in publishers]
    if unknown:
        return [f"{t} (not published)" for t in unknown]
    end = time.monotonic() + timeout_s
    while not stop.is_set():
        missing = [t for t in topics if publishers[t].get_subscription_count() < 1]
        if not missing or time.monotonic() > end:
            return missing
        time.sleep(0.05)
    return []


def _loop(bag: BagReader, options: ReplayOptions, pubs: dict[str, Any], clock_pub: Any,
          clock_type: Any, stop: threading.Event) -> int:
    info = bag.info
    start_ns = info.start_ns + round(options.start_s * 1e9)
    end_ns = info.end_ns if options.duration_s is None else min(
        info.end_ns, start_ns + round(options.duration_s * 1e9))
    progress = _ProgressLine(max(0.0, (end_ns - start_ns) * 1e-9), sys.stdout.isatty())
    sent, loop = 0, 0
    played: dict[str, int] = {}
    last_clock = [start_ns]

    def tick(bag_ns: int) -> None:
        if clock_pub is None:
            return
        msg = clock_type()
        msg.clock.sec, msg.clock.nanosec = divmod(bag_ns, 1_000_000_000)
        clock_pub.publish(msg)
        last_clock[0] = bag_ns

    try:
        while not stop.is_set():
            loop += 1
            pacer = Pacer(start_ns, options.rate)
            for ev in playback_events(bag, options, tuple(pubs)):
                due = pacer.wall_at(ev.bag_ns)
                while not stop.is_set():
                    now = time.monotonic()
                    if now >= due:
                        break
                    if clock_pub is not None and due - now > _HEARTBEAT_S:
                        time.sleep(_HEARTBEAT_S)
                        tick(min(pacer.bag_at(time.monotonic()), ev.bag_ns))
                    else:
                        time.sleep(due - now)
                if stop.is_set():
                    break
                if ev.topic == CLOCK_TOPIC:
                    tick(ev.bag_ns)
                else:
                    pubs[ev.topic].publish(ev.raw)
                    sent += 1
                    if loop == 1:
                        played[ev.topic] = played.get(ev.topic, 0) + 1
                progress.show((ev.bag_ns - start_ns) * 1e-9, loop, sent)
            if not options.loop:
                break
        progress.show((last_clock[0] - start_ns) * 1e-9, loop, sent, force=True)
    except IncompleteBagError as err:
        progress.end()
        _say(f"error: {err}")
        return EXIT_INCOMPLETE
    progress.end()
    whole = (not stop.is_set() and options.start_s == 0.0 and options.duration_s is None
             and len(pubs) == len(info.topics))
    lines = unplayed(info, bag.lost, played, whole)
    if bag.unattributed:
        lines.append(f"not played: {bag.unattributed} messages on channels no surviving "
                     "channel record names")
    for line in lines:
        _say(line)
    if lines:
        _say(f"the bag is damaged: played {sent} messages, what could be read")
        return EXIT_INCOMPLETE
    return EXIT_OK


def main(argv: list[str] | None = None) -> int:
    """Run the command; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args: list[str] = []
    if "--ros-args" in argv:
        i = argv.index("--ros-args")
        argv, ros_args = argv[:i], argv[i + 1:]
    args = _parser().parse_args(argv)
    return _play(args, ros_args)


if __name__ == "__main__":
    sys.exit(main())
