"""Fault injection into the installed chatter_monitor_node over real DDS.

NaN and inf inside messages, duplicated and out-of-order stamps, time going back (a replay
looping), a burst of 10,000 messages, a publisher of the wrong message type, a publisher
that dies (SIGKILL) and comes back, stamps ahead of the node's clock, and a bad motorcycle
parameter file at start and at run time. In every case the node keeps running, its
diagnostics say what is wrong, and it recovers when good data return.

No timing is asserted: every wait is a bounded poll with a generous timeout, so a loaded CI
box makes the tests slower, not red.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import rclpy
import yaml
from node_harness import (
    DISCOVERY_TIMEOUT_S,
    EXIT_TIMEOUT_S,
    Feeder,
    RosSide,
    speed_message,
    stable_point,
    with_yaw_rate,
)
from rclpy.context import Context
from rosgraph_msgs.msg import Clock

from chatter_monitor.config_paths import reference_parameters_path
from chatter_monitor.online import CycleResult
from chatter_monitor.ros.node import ChatterMonitorNode

OK, WARN, ERROR, STALE = 0, 1, 2, 3
ROLES = ("speed", "roll", "suspension", "tyre_force")
WAIT_S = 30.0
FAST = {"rate_hz": 20.0, "diagnostics_period": 0.5}
OP_KEYS = ("operating point speed (m/s)", "operating point roll (rad)",
           "operating point swingarm angle (rad)", "operating point fx (N)",
           "operating point fy (N)", "operating point fz (N)")


def wait_for_diagnostic(ros, predicate, since, what, timeout=WAIT_S):
    """The first diagnostic from index ``since`` on that satisfies ``predicate``."""
    return ros.wait_for(lambda: next((d for d in ros.diagnostics_since(since) if predicate(d)),
                                     None), timeout, what)


def count(d, key):
    return int(d.values[key])


def mark(ros):
    return len(ros.diagnostics_since(0))


def assert_alive(node):
    assert node.popen.poll() is None, node.log


def assert_clean_exit(node):
    assert node.stop() == 0, node.log
    assert "Traceback" not in node.log, node.log
    assert "unexpected error" not in node.log, node.log


@pytest.fixture
def op(region, params):
    return with_yaw_rate(stable_point(region), params)


# -- bad values and stamps -------------------------------------------------------------------

def test_nan_and_inf_in_messages_are_refused_named_and_the_node_recovers(ros, start_node, op):
    node = start_node(FAST)
    spoil: dict[str, float] = {}
    Feeder(ros, op, disturbance=lambda channel, t: spoil.get(channel, 0.0))
    ros.wait_for_level(OK, timeout=DISCOVERY_TIMEOUT_S)

    since = mark(ros)
    spoil["fz"] = math.nan  # the tyre force sensor breaks: every wrench carries a NaN Fz
    stale = ros.wait_for_level(STALE, since=since)
    assert "tyre_force" in stale.message
    assert "refused" in stale.message
    assert "fz = nan is not a finite number" in stale.message
    d = wait_for_diagnostic(ros, lambda d: d.level == STALE and count(
        d, "tyre_force input rejected messages") > 10, since, "a count of refused wrenches")
    assert "fz = nan" in d.values["tyre_force input last problem"]
    assert count(d, "speed input rejected messages") == 0
    assert all(math.isfinite(d.number(k)) for k in OP_KEYS)  # no NaN reached the estimate

    since = mark(ros)
    spoil.clear()
    spoil["speed"] = math.inf
    d = wait_for_diagnostic(  # the wrenches good again, the speed not
        ros, lambda d: d.level == STALE and "speed (" in d.message
        and "tyre_force" not in d.message, since, "the speed input stale with the reason")
    assert "speed = inf is not a finite number" in d.message

    since = mark(ros)
    spoil.clear()
    ok = ros.wait_for_level(OK, since=since)
    assert all(math.isfinite(ok.number(k)) for k in OP_KEYS)
    assert_alive(node)
    log = node.log
    assert log.count("tyre_force input message refused (said once") == 1, log
    assert log.count("speed input message refused (said once") == 1, log
    assert_clean_exit(node)


def test_duplicated_and_out_of_order_stamps_are_counted_and_the_rest_taken(
        ros, start_node, op):
    node = start_node(FAST)
    feeder = Feeder(ros, op)
    ros.wait_for_level(OK, timeout=DISCOVERY_TIMEOUT_S)
    publisher = feeder._pubs["speed"]
    # through the feeder's own publisher: after the originals in its writer's order
    for k in range(10):
        last = feeder.last_stamp_ns
        publisher.publish(speed_message(op.speed, last))  # a duplicate
        publisher.publish(speed_message(op.speed, last - 20_000_000 - k * 1_000_000))  # late
        time.sleep(0.01)
    since = mark(ros)
    d = wait_for_diagnostic(ros, lambda d: count(d, "speed input rejected messages") >= 15,
                            since, "the refused speed messages counted")
    assert count(d, "estimator out-of-order samples") >= 15
    problem = d.values["speed input last problem"]
    assert "duplicate" in problem or "out of order" in problem, problem
    assert count(d, "estimator resets") == 0
    ros.wait_for_level(OK, since=since)  # the good samples between were taken all along
    assert_clean_exit(node)


class LoopingClock:
    """/clock from the test's node, one sim second a wall second; loop() jumps back to the start."""

    def __init__(self, ros, start_ns, period_s=0.01):
        self.start_ns = self.now_ns = start_ns
        self._loop = threading.Event()
        self._period_ns = round(period_s * 1e9)
        self._pub = ros.node.create_publisher(Clock, "/clock", 10)
        self._timer = ros.node.create_timer(period_s, self._tick)

    def loop(self):
        self._loop.set()

    def _tick(self):
        if self._loop.is_set():
            self._loop.clear()
            self.now_ns = self.start_ns
        else:
            self.now_ns += self._period_ns
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = divmod(self.now_ns, 1_000_000_000)
        self._pub.publish(msg)


def test_a_looping_replay_restarts_the_estimator_once_and_says_so(ros, start_node, op):
    t0 = 1_000 * 1_000_000_000
    node = start_node({**FAST, "use_sim_time": True})
    clock = LoopingClock(ros, t0)
    Feeder(ros, op, stamp_ns=lambda: clock.now_ns)  # bag-stamped, as a replay's messages are
    ros.wait_for_level(OK, timeout=DISCOVERY_TIMEOUT_S)
    ros.wait_for(lambda: clock.now_ns > t0 + 3_000_000_000, WAIT_S, "3 s of bag time")

    since = mark(ros)
    clock.loop()  # the bag starts over: /clock and the messages' stamps go back 3 s and more
    d = wait_for_diagnostic(
        ros, lambda d: count(d, "estimator resets") >= 1 and d.stamp_ns < t0 + 1_500_000_000,
        since, "the estimator's restart in a diagnostic of the new loop")
    assert "went back" in d.values["estimator last reset"]
    ros.wait_for_level(OK, since=since)  # a verdict again on the new loop's data
    later = wait_for_diagnostic(ros, lambda x: x.stamp_ns > d.stamp_ns + 1_500_000_000, since,
                                "a diagnostic 1.5 s later")
    assert count(later, "estimator resets") == 1  # once, not once per input
    log = node.log
    assert log.count("the estimator restarted") == 1, log
    assert_clean_exit(node)


def test_a_clock_that_leaps_runs_the_cycles_it_passed_and_drops_only_the_old(ros, start_node):
    """On sim time a late timer (a stalled node, a leaping /clock) runs each passed cycle.

    At 20 Hz, cycles up to CATCH_UP_S (1 s: 20 cycles) overdue still run, late; older ones
    are dropped and counted. A ROS timer alone would run one cycle per leap.
    """
    t0 = 1_000 * 1_000_000_000
    ms = 1_000_000
    node = start_node({"use_sim_time": True, "rate_hz": 20.0, "diagnostics_period": 1.0})
    clock = ros.node.create_publisher(Clock, "/clock", 10)
    ros.wait_for(lambda: ros.node.count_subscribers("/clock") >= 1, DISCOVERY_TIMEOUT_S,
                 "the node's /clock subscription")
    ros.wait_until_the_node_hears_us()  # the status at t0 is published once: it must be heard

    def tick(t_ns):
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = divmod(t_ns, 1_000_000_000)
        clock.publish(msg)

    def status_at(t_ns):
        def published():
            tick(t_ns)  # again and again: the same time changes nothing, and the first may
            # have gone out before the subscription matched
            return next((d for d in ros.diagnostics_since(0) if d.stamp_ns == t_ns), None)
        return ros.wait_for(published, WAIT_S, f"the status at {(t_ns - t0) * 1e-9} s past t0")

    first = status_at(t0)  # the cycle grid starts at the first clock reading
    assert count(first, "analysis cycles") == 1
    # 60 cycles passed (t0 + 50 ms ... t0 + 3 s): the 20 newest run, 19 of them late
    leap = status_at(t0 + 3_010 * ms)
    assert (count(leap, "analysis cycles"), count(leap, "analysis cycles dropped"),
            count(leap, "analysis cycles run late")) == (21, 40, 19), leap.values
    # then t0 + 3.05 s ... t0 + 4 s: 20 cycles, all but the last late, none dropped
    later = status_at(t0 + 4_000 * ms)
    assert (count(later, "analysis cycles"), count(later, "analysis cycles dropped"),
            count(later, "analysis cycles run late")) == (41, 40, 38), later.values
    assert_clean_exit(node)


def test_a_burst_of_ten_thousand_messages_is_survived(ros, start_node, op):
    node = start_node(FAST)
    feeder = Feeder(ros, op)
    ros.wait_for_level(OK, timeout=DISCOVERY_TIMEOUT_S)
    before = wait_for_diagnostic(ros, lambda d: True, mark(ros), "a diagnostic")
    feeder.paused.add("speed")  # the burst is the speed input for a while
    publisher = feeder._pubs["speed"]
    for _ in range(10_000):
        publisher.publish(speed_message(op.speed, time.time_ns()))
    feeder.paused.discard("speed")

    since = mark(ros)
    d = wait_for_diagnostic(
        ros, lambda d: count(d, "speed input messages") >= count(
            before, "speed input messages") + 100, since, "the burst counted")
    assert count(d, "speed input rejected messages") == 0
    ros.wait_for_level(OK, since=since)
    after = wait_for_diagnostic(ros, lambda x: count(x, "analysis cycles") > count(
        d, "analysis cycles"), mark(ros), "cycles running after the burst")
    assert after.values["cycle status"] == "ok"
    assert_alive(node)
    assert_clean_exit(node)


def test_stamps_ahead_of_the_node_clock_are_reported_and_still_go_stale(ros, start_node, op):
    node = start_node({**FAST, "inputs.tyre_force.timeout": 0.3})
    feeder = Feeder(ros, op, stamp_ns=lambda: time.time_ns() + 5_000_000_000)  # a fast clock
    ros.wait_for_level(OK, timeout=DISCOVERY_TIMEOUT_S)
    d = wait_for_diagnostic(
        ros, lambda d: count(d, "tyre_force input future-stamped messages") > 0, mark(ros),
        "the future stamps counted")
    assert "ahead of the receive time" in d.values["tyre_force input last problem"]
    assert d.number("tyre_force input age (s)") >= 0.0  # from the receive time, not -5 s

    since = mark(ros)
    feeder.paused.add("tyre_force")
    stale = ros.wait_for_level(STALE, since=since)  # before the fix: never (a -5 s age)
    assert "tyre_force" in stale.message
    since = mark(ros)
    feeder.paused.clear()
    ros.wait_for_level(OK, since=since)
    log = node.log
    assert log.count("/rear_tyre/wrench (tyre_force) is stamped") == 1, log
    assert_clean_exit(node)


# -- publishers ------------------------------------------------------------------------------

def test_a_publisher_of_the_wrong_type_is_named_and_a_right_one_then_heard(
        ros, start_node, op, domain_id):
    node = start_node(FAST)  # reads /vehicle/speed as geometry_msgs/msg/TwistStamped
    Feeder(ros, op, speed_type="std_msgs/msg/Float64")  # DDS never matches it
    d = wait_for_diagnostic(  # named in the key-values, then in the STALE message too
        ros, lambda d: d.values.get("speed input other-type publishers") == "std_msgs/msg/Float64"
        and "std_msgs/msg/Float64 on /vehicle/speed" in d.message, 0,
        "the wrong-type publisher named", timeout=DISCOVERY_TIMEOUT_S)
    assert d.level == STALE
    assert "speed (never" in d.message
    assert count(d, "speed input messages") == 0
    assert d.values["speed input publishers"] == "0"
    assert d.values["tyre_force input other-type publishers"] == "none"
    assert_alive(node)

    good = RosSide(domain_id)  # another participant may publish the right type
    try:
        Feeder(good, op, paused=("roll", "suspension", "tyre_force"))
        since = mark(ros)
        ok = ros.wait_for_level(OK, since=since)
        assert count(ok, "speed input messages") > 0
    finally:
        good.close()
    log = node.log
    assert log.count("a publisher of std_msgs/msg/Float64 on /vehicle/speed") == 1, log
    assert_clean_exit(node)


@pytest.fixture
def start_feeder(domain_id, op):
    """Start test/node/feeder_process.py publishing ``op``; every process is ended."""
    started: list[subprocess.Popen] = []
    script = Path(__file__).with_name("feeder_process.py")

    def start():
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id),
                   ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
        popen = subprocess.Popen(
            [sys.executable, str(script), str(domain_id),
             json.dumps(dataclasses.asdict(op))],
            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
            text=True)
        started.append(popen)
        line = popen.stdout.readline()  # blocks until ready (or the process ends)
        assert line.strip() == "ready", line + popen.stdout.read()
        return popen

    try:
        yield start
    finally:
        for popen in started:
            if popen.poll() is None:
                popen.kill()
            popen.wait(timeout=EXIT_TIMEOUT_S)
            popen.stdout.close()


def test_a_publisher_that_dies_and_comes_back(ros, start_node, start_feeder):
    node = start_node(FAST)
    first = start_feeder()
    ros.wait_for_level(OK, timeout=DISCOVERY_TIMEOUT_S)

    since = mark(ros)
    first.send_signal(signal.SIGKILL)  # no goodbye to DDS
    first.wait(timeout=EXIT_TIMEOUT_S)
    ros.wait_for_level(STALE, since=since)
    # every input stops at once, each goes stale by its own last sample's age: the first
    # STALE status may name some of them, a later one names all
    ros.wait_for(lambda: next((d for d in ros.diagnostics_since(since) if d.level == STALE
                               and all(role in d.message for role in ROLES)), None),
                 10.0, "a STALE status naming every input")
    assert_alive(node)

    since = mark(ros)
    start_feeder()
    ok = ros.wait_for_level(OK, timeout=DISCOVERY_TIMEOUT_S, since=since)
    assert ok.values["cycle status"] == "ok"
    assert_clean_exit(node)


# -- the motorcycle parameter file -----------------------------------------------------------

def _reference():
    return yaml.safe_load(reference_parameters_path().read_text())


def _bad_files(tmp_path):
    """name -> (path, the key the message must name, or None)."""
    text = reference_parameters_path().read_text()
    cut = tmp_path / "cut_short.yaml"
    cut.write_text(text[:text.index("c_s:") + 12])  # inside a {value, sd} mapping
    missing_key = tmp_path / "missing_key.yaml"
    data = _reference()
    del data["k_c"]
    missing_key.write_text(yaml.safe_dump(data))
    negative_sd = tmp_path / "negative_sd.yaml"
    data = _reference()
    data["c_s"] = {"value": 505.0, "sd": -1.0}
    negative_sd.write_text(yaml.safe_dump(data))
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    return {"cut_short": (cut, None), "missing_key": (missing_key, "k_c"),
            "negative_sd": (negative_sd, "c_s.sd"), "empty": (empty, None),
            "directory": (tmp_path, None)}


@pytest.mark.parametrize("case", ["cut_short", "missing_key", "negative_sd", "directory"])
def test_a_bad_motorcycle_file_at_start_exits_2_naming_the_file_and_key(
        start_node, tmp_path, case):
    path, key = _bad_files(tmp_path)[case]
    node = start_node({"motorcycle_params": str(path)})
    assert node.wait() == 2, node.log
    assert "cannot start: motorcycle parameters" in node.log
    assert str(path) in node.log
    if key:
        assert key in node.log
    assert "Traceback" not in node.log


def test_a_bad_motorcycle_file_at_run_time_is_refused_keeping_the_old_set(
        ros, start_node, op, tmp_path):
    node = start_node(FAST)
    Feeder(ros, op)
    ros.wait_for_level(OK, timeout=DISCOVERY_TIMEOUT_S)
    before = wait_for_diagnostic(ros, lambda d: d.values["cycle status"] == "ok", mark(ros),
                                 "a cycle's figures")
    bad = _bad_files(tmp_path)
    for name, (path, key) in bad.items():
        [result] = ros.set_parameters(motorcycle_params=str(path))
        assert not result.successful, name
        assert str(path) in result.reason, (name, result.reason)
        if key:
            assert key in result.reason, (name, result.reason)
    assert ros.get_parameters("motorcycle_params") == [""]

    since = mark(ros)
    d = wait_for_diagnostic(ros, lambda d: d.values["cycle status"] == "ok", since,
                            "a cycle after the refusals")
    assert d.level == OK
    assert d.values["motorcycle parameters"] == str(reference_parameters_path())
    assert str(tmp_path) in d.values["last rejected parameter change"]
    assert d.number("driveline real part (1/s)") == pytest.approx(
        before.number("driveline real part (1/s)"), rel=1e-6)  # the same model as before
    assert node.log.count("parameter change rejected") == len(bad)
    assert_clean_exit(node)


# -- in process: an exception in a callback does not end the node ----------------------------

def test_an_exception_in_a_callback_is_counted_not_fatal(domain_id, op):
    context = Context()
    rclpy.init(context=context, domain_id=domain_id, args=["test"])
    node = None
    try:
        node = ChatterMonitorNode(context=context)

        def broken(estimate, observed=None):
            raise KeyError("a bug")

        node._analyzer.cycle = broken
        node._guarded("cycle timer", node._on_cycle_timer)
        assert node._result.status == "solver_failed"
        assert "internal error: KeyError" in node._result.reason
        assert node._internal_errors == 1
        node._guarded("speed input", node._on_message, "speed", object())  # not a message
        assert node._dispatcher.unreadable["speed"] == 1
        node._dispatcher.feed_raw = lambda *args: 1 / 0
        node._guarded("speed input", node._on_message, "speed", object())
        assert node._internal_errors == 2
        assert "ZeroDivisionError" in node._last_internal_error
        assert isinstance(node._result, CycleResult)
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
