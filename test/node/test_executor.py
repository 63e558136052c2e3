"""The executor: EventsExecutor with spin_once(timeout) (its spin() defect), and the fallback.

This wheel's EventsExecutor never runs callbacks from ``spin()`` (it busy-loops), while
``spin_once(timeout_sec=...)`` in a loop works; the node spins the second way and checks the
executor before keeping it. The defect itself is shown in a subprocess (a busy-looping
``spin()`` cannot be stopped, so that process is ended with ``os._exit``).
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import threading
import time

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from bench.ros_domains import lease_domain_id
from chatter_monitor.ros.executor import make_executor, runs_callbacks, spin_until


@pytest.fixture
def node(domain_id):
    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    node = rclpy.create_node("executor_test", context=context)
    try:
        yield node
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def events_available():
    try:
        from rclpy.experimental import EventsExecutor  # noqa: F401
    except ImportError:
        return False
    return True


class SilentExecutor:
    """An executor whose spin_once waits and never runs anything (a broken one)."""

    def __init__(self, context):
        self.context = context
        self.removed = self.shut_down = False

    def add_node(self, node):
        pass

    def remove_node(self, node):
        self.removed = True

    def spin_once(self, timeout_sec=None):
        time.sleep(min(timeout_sec or 0.05, 0.05))

    def shutdown(self, timeout_sec=None):
        self.shut_down = True


def count_callbacks_while_spinning(choice, node, seconds=0.5):
    ticks = []
    stop = threading.Event()
    node.create_timer(0.01, lambda: ticks.append(1))
    stopper = node.create_timer(seconds, stop.set)
    spin_until(choice.executor, stop)
    node.destroy_timer(stopper)
    return len(ticks)


@pytest.mark.skipif(not events_available(), reason="this rclpy has no EventsExecutor")
def test_the_events_executor_runs_callbacks_in_a_spin_once_loop(node):
    choice = make_executor(node, "events")
    try:
        assert choice.name == "events", choice.reason
        assert count_callbacks_while_spinning(choice, node) >= 10
    finally:
        choice.executor.shutdown(timeout_sec=1.0)


def test_a_broken_events_executor_is_replaced_by_the_single_threaded_one(node):
    made = []

    def factory(context):
        made.append(SilentExecutor(context))
        return made[0]

    choice = make_executor(node, "auto", events_factory=factory)
    try:
        assert choice.name == "single_threaded"
        assert isinstance(choice.executor, SingleThreadedExecutor)
        assert "did not run a callback" in choice.reason
        assert made[0].removed
        assert made[0].shut_down
        assert count_callbacks_while_spinning(choice, node) >= 10
    finally:
        choice.executor.shutdown(timeout_sec=1.0)


def test_a_missing_events_executor_is_replaced_by_the_single_threaded_one(node):
    def factory(context):
        raise ImportError("No module named 'rclpy.experimental'")

    choice = make_executor(node, "auto", events_factory=factory)
    try:
        assert choice.name == "single_threaded"
        assert "unavailable" in choice.reason
    finally:
        choice.executor.shutdown(timeout_sec=1.0)


def test_single_threaded_on_request(node):
    choice = make_executor(node, "single_threaded")
    try:
        assert choice.name == "single_threaded"
        assert runs_callbacks(choice.executor, node)
    finally:
        choice.executor.shutdown(timeout_sec=1.0)


def test_an_unknown_executor_is_refused(node):
    with pytest.raises(ValueError, match="executor must be one of"):
        make_executor(node, "multi_threaded")


PROBE = textwrap.dedent("""
    import os, sys, threading, time
    import rclpy
    from rclpy.experimental import EventsExecutor

    rclpy.init(domain_id=int(sys.argv[1]))
    node = rclpy.create_node("spin_defect_probe")
    ticks = []
    node.create_timer(0.01, lambda: ticks.append(1))
    executor = EventsExecutor()
    executor.add_node(node)
    end = time.monotonic() + 0.5
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
    print("spin_once", len(ticks), flush=True)
    ticks.clear()
    threading.Thread(target=executor.spin, daemon=True).start()
    time.sleep(0.5)
    print("spin", len(ticks), flush=True)
    os._exit(0)  # spin() may busy-loop for ever: end the process here
""")


@pytest.fixture(scope="module")
def spin_probe(tmp_path_factory):
    """Callbacks run in 0.5 s by spin_once(timeout) and by spin(), in a process of its own."""
    if not events_available():
        pytest.skip("this rclpy has no EventsExecutor")
    script = tmp_path_factory.mktemp("spin_probe") / "probe.py"
    script.write_text(PROBE)
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    with lease_domain_id() as domain:
        done = subprocess.run([sys.executable, str(script), str(domain)], env=env,
                              capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 0, done.stderr
    return {kind: int(n) for kind, n in (line.split() for line in done.stdout.splitlines())}


def test_events_executor_spin_once_with_a_timeout_runs_callbacks(spin_probe):
    assert spin_probe["spin_once"] >= 10


@pytest.mark.xfail(reason="known defect of this rclpy wheel's EventsExecutor: spin() never "
                          "runs callbacks (the node spins with spin_once(timeout) instead)",
                   strict=False)
def test_events_executor_spin_runs_callbacks(spin_probe):
    assert spin_probe["spin"] >= 10
