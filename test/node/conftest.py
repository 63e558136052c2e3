"""Fixtures of the node tests: a ROS graph of each test's own, and the node as a real process.

Every test gets a fresh ROS_DOMAIN_ID (from the worker's pid and a counter, within 1-101, one
no other test process holds) and LOCALHOST discovery. ``ros`` is the test's side of the
graph; ``start_node`` runs the installed ``chatter_monitor_node``, resolved the way ``ros2 run
chatter_monitor chatter_monitor_node`` would, with ``--ros-args``, and ends every process it
started (SIGINT, then SIGKILL after a timeout).
"""

from __future__ import annotations

import os
import signal
import subprocess

import pytest
from node_harness import (
    EXIT_TIMEOUT_S,
    NodeProcess,
    RosSide,
    node_executable,
    ros_argument,
)

from bench.ros_domains import lease_domain_id


@pytest.fixture
def domain_id():
    with lease_domain_id() as domain:
        yield domain


@pytest.fixture
def ros(domain_id):
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    side = RosSide(domain_id)
    try:
        yield side
    finally:
        side.close()


@pytest.fixture
def start_node(domain_id, tmp_path):
    """Start the installed node with ``--ros-args`` parameters; every process is ended."""
    started: list[NodeProcess] = []

    def start(params=None, params_files=()):
        args = [str(node_executable()), "--ros-args"]
        for path in params_files:
            args += ["--params-file", str(path)]
        for name, value in (params or {}).items():
            args += ros_argument(name, value)
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id),
                   ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1",
                   RCUTILS_COLORIZED_OUTPUT="0")
        log_path = tmp_path / f"node{len(started)}.log"
        with log_path.open("wb") as log:
            popen = subprocess.Popen(args, env=env, stdout=log, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL)
        process = NodeProcess(popen, log_path)
        started.append(process)
        return process

    try:
        yield start
    finally:
        for process in started:
            if process.popen.poll() is None:
                process.popen.send_signal(signal.SIGINT)
                try:
                    process.popen.wait(timeout=EXIT_TIMEOUT_S)
                except subprocess.TimeoutExpired:
                    process.popen.kill()
                    process.popen.wait(timeout=EXIT_TIMEOUT_S)
