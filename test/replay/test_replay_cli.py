"""chatter_replay, run as the installed executable, heard by an rclpy listener in the test."""

import itertools
import os
import pty
import signal
import subprocess
import time
from pathlib import Path

import pytest
import rclpy
from ament_index_python.packages import get_package_prefix
from geometry_msgs.msg import TwistStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu

from chatter_monitor.bag import BagReader

EXE = Path(get_package_prefix("chatter_monitor")) / "lib" / "chatter_monitor" / "chatter_replay"


class Listener:
    """Raw subscriptions in a context of the test's own; every message kept with its bytes."""

    def __init__(self, topics):
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node("replay_test_listener", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.got = {t: [] for t in topics}
        qos = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE)
        for topic, cls in topics.items():
            self.node.create_subscription(cls, topic, self.got[topic].append, qos, raw=True)

    def spin_while(self, proc, timeout=60.0):
        end = time.monotonic() + timeout
        while proc.poll() is None and time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.02)
        settle = time.monotonic() + 0.5
        while time.monotonic() < settle:
            self.executor.spin_once(timeout_sec=0.02)

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


@pytest.fixture
def listener_factory():
    made = []

    def make(topics):
        made.append(Listener(topics))
        return made[-1]

    yield make
    for listener in made:
        listener.close()


def replay(*args, **kw):
    return subprocess.Popen([str(EXE), *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)


def finish(proc, timeout=30):
    try:
        out, err = proc.communicate(timeout=timeout)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    return proc.returncode, out, err


def clock_ns(raw):
    from rclpy.serialization import deserialize_message

    c = deserialize_message(raw, Clock).clock
    return c.sec * 1_000_000_000 + c.nanosec


def test_every_message_is_published_as_recorded_with_the_clock(bag, listener_factory):
    listener = listener_factory({"/vehicle/speed": TwistStamped, "/clock": Clock})
    proc = replay(bag, "--duration", 1.0, "--rate", 2.0, "--topics", "/vehicle/speed",
                  "--wait-for", "/vehicle/speed", "/clock")
    listener.spin_while(proc)
    code, out, err = finish(proc)
    assert code == 0, err
    assert out == ""  # no progress line when stdout is not a terminal
    with BagReader(bag) as reader:
        start = reader.info.start_ns
        recorded = [m.raw for m in reader.messages({"/vehicle/speed"})
                    if m.log_time_ns <= start + 1_000_000_000]
        last_log = max(m.log_time_ns for m in reader.messages({"/vehicle/speed"})
                       if m.log_time_ns <= start + 1_000_000_000)
    assert listener.got["/vehicle/speed"] == recorded  # the bag's CDR bytes, in order
    clock = [clock_ns(raw) for raw in listener.got["/clock"]]
    assert clock[0] == start
    assert clock == sorted(clock)
    assert clock[-1] >= last_log


def test_topics_subset_remap_and_start_offset(bag, listener_factory):
    listener = listener_factory({"/speed_remapped": TwistStamped, "/vehicle/imu": Imu,
                                 "/vehicle/speed": TwistStamped})
    proc = replay(bag, "--start", 2.0, "--duration", 0.5, "--rate", 2.0,
                  "--topics", "/vehicle/speed", "--remap", "/vehicle/speed:=/speed_remapped",
                  "--wait-for", "/speed_remapped")
    listener.spin_while(proc)
    code, _, err = finish(proc)
    assert code == 0, err
    from rclpy.serialization import deserialize_message

    got = [deserialize_message(raw, TwistStamped) for raw in listener.got["/speed_remapped"]]
    assert 45 <= len(got) <= 51  # 0.5 s at 100 Hz
    with BagReader(bag) as reader:
        start = reader.info.start_ns
    first = got[0].header.stamp.sec * 1_000_000_000 + got[0].header.stamp.nanosec
    assert first >= start + 2_000_000_000 - 10_000_000  # stamps lead log times by latency
    assert listener.got["/vehicle/imu"] == []
    assert listener.got["/vehicle/speed"] == []


def test_looping_starts_over_and_the_clock_jumps_back(bag, listener_factory):
    listener = listener_factory({"/clock": Clock})
    proc = replay(bag, "--loop", "--duration", 0.3, "--rate", 1.0, "--topics",
                  "/vehicle/speed", "--wait-for", "/clock")
    end = time.monotonic() + 30.0
    while time.monotonic() < end:
        listener.executor.spin_once(timeout_sec=0.02)
        clock = [clock_ns(raw) for raw in listener.got["/clock"]]
        if sum(1 for a, b in itertools.pairwise(clock) if b < a) >= 2:
            break
    proc.send_signal(signal.SIGINT)
    code, _, err = finish(proc)
    assert code == 0, err  # stopped by a signal: a clean end
    clock = [clock_ns(raw) for raw in listener.got["/clock"]]
    jumps = [(a, b) for a, b in itertools.pairwise(clock) if b < a]
    assert len(jumps) >= 2
    assert all(b == clock[0] for _, b in jumps)  # back to the start each time


def test_a_progress_line_is_drawn_on_a_terminal(bag):
    master, slave = pty.openpty()
    proc = subprocess.Popen([str(EXE), str(bag), "--duration", "0.5", "--rate", "4",
                             "--topics", "/vehicle/speed"],
                            stdout=slave, stderr=subprocess.PIPE, text=True)
    os.close(slave)
    try:
        assert proc.wait(timeout=30) == 0
        out = b""
        while True:
            try:
                chunk = os.read(master, 4096)
            except OSError:
                break
            if not chunk:
                break
            out += chunk
    finally:
        os.close(master)
        if proc.poll() is None:
            proc.kill()
        proc.communicate()
    text = out.decode()
    assert "chatter_replay:" in text
    assert "%" in text
    assert "messages" in text


@pytest.mark.parametrize(("args", "message"), [
    (["--topics", "/no/such/topic"], "no topic /no/such/topic"),
    (["--remap", "/vehicle/speed=/x"], "OLD:=NEW"),
    (["--rate", "0"], "--rate"),
    (["--wait-for", "/vehicle/speed", "--wait-timeout", "0.3", "--topics", "/vehicle/speed"],
     "no subscriber on /vehicle/speed"),
])
def test_bad_usage_exits_2_naming_the_problem(bag, args, message):
    code, _, err = finish(replay(bag, *args))
    assert code == 2
    assert message in err


def test_a_path_that_is_not_a_bag_exits_2(tmp_path):
    code, _, err = finish(replay(tmp_path))
    assert code == 2
    assert "not a bag" in err
