"""The observed driveline mode from the installed node: a bundled bag replayed into it.

The node runs on sim time and hears ``chatter_replay`` play the bundled chatter session; the
test listens to the six ``~/driveline/observed/*`` topics and /diagnostics as any other
subscriber would.
"""

from __future__ import annotations

import math
import os
import subprocess
import threading
import time
from pathlib import Path

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from node_harness import DISCOVERY_TIMEOUT_S, NODE
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64

from chatter_monitor.bag import AnalysisSettings
from chatter_monitor.bag.end_to_end import write_parameters
from chatter_monitor.bag.live import INPUT_TOPICS, executable, stop_process
from chatter_monitor.bag.pipeline import read_setup
from chatter_monitor.bag.reader import BagReader
from chatter_monitor.driveline_status import OBSERVED_KEYS, OBSERVED_TOPICS, STATUS_NAME

BAGS = Path(__file__).resolve().parents[2] / "bags"
BAG = BAGS / "braking_turn_chatter"
STABLE_BAG = BAGS / "braking_turn_stable"
ERROR = 2
KEY_OF = dict(OBSERVED_KEYS)


class Listener:
    """The observed topics and /diagnostics, recorded in arrival order."""

    def __init__(self, domain_id: int) -> None:
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node("observed_listener", context=self.context)
        self.lock = threading.Lock()
        self.figures: dict[str, list[float]] = {name: [] for _, name in OBSERVED_TOPICS}
        self.diagnostics: list[tuple[int, str, dict[str, str]]] = []
        qos = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE)
        for suffix, name in OBSERVED_TOPICS:
            self.node.create_subscription(
                Float64, f"/{NODE}/{suffix}",
                lambda msg, name=name: self._figure(name, msg.data), qos)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._diagnostic, qos)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while not self._stop.is_set() and self.context.ok():
            self.executor.spin_once(timeout_sec=0.05)

    def _figure(self, name: str, value: float) -> None:
        with self.lock:
            self.figures[name].append(value)

    def _diagnostic(self, msg: DiagnosticArray) -> None:
        for st in msg.status:
            if st.name == STATUS_NAME:
                with self.lock:
                    self.diagnostics.append((st.level[0], st.message,
                                             {kv.key: kv.value for kv in st.values}))

    def hears_the_node(self) -> bool:
        return (all(self.node.count_subscribers(t) >= 1 for t in INPUT_TOPICS)
                and self.node.count_publishers(f"/{NODE}/{OBSERVED_TOPICS[0][0]}") >= 1)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5.0)
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


@pytest.fixture
def listener(domain_id):
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    side = Listener(domain_id)
    try:
        yield side
    finally:
        side.close()


def replay_into_node(bag, listener, start_node, domain_id, tmp_path):
    """Play ``bag`` into a fresh node on sim time; (figures by field, diagnostics) it sent."""
    if not (bag / "metadata.yaml").is_file():
        pytest.skip("bundled bag missing (make bags)")
    with BagReader(bag) as reader:  # the session's own motorcycle, as the bag analysis takes
        setup, _ = read_setup(reader)
    motorcycle = tmp_path / "motorcycle_parameters.yaml"
    assert write_parameters(motorcycle, AnalysisSettings.load().parameters_for(setup, bag))
    # the bundled node parameters: the wheel spin comes from the suspension's JointState
    node = start_node({"use_sim_time": True, "qos.reliability": "reliable", "qos.depth": 1000,
                       "rate_hz": 50.0, "motorcycle_params": str(motorcycle)})
    deadline = time.monotonic() + DISCOVERY_TIMEOUT_S
    while not listener.hears_the_node():
        assert time.monotonic() < deadline, node.log()[-2000:]
        time.sleep(0.1)
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    with (tmp_path / "replay.log").open("w") as out:
        # slower than the bag's time: the node keeps up on a loaded machine too
        replay = subprocess.Popen([str(executable("chatter_replay")), str(bag), "--rate",
                                   "0.4", "--wait-for", *INPUT_TOPICS, "/clock"],
                                  env=env, stdout=out, stderr=subprocess.STDOUT)
        try:
            replay.wait(timeout=240.0)
        finally:
            assert stop_process(replay) == 0, (tmp_path / "replay.log").read_text()[-2000:]
    time.sleep(1.5)  # the last cycles' messages
    with listener.lock:
        return ({name: list(values) for name, values in listener.figures.items()},
                list(listener.diagnostics))


def test_the_observed_mode_is_nan_with_a_reason_until_the_window_fills_then_finite(
        listener, start_node, domain_id, tmp_path):
    figures, diagnostics = replay_into_node(BAG, listener, start_node, domain_id, tmp_path)

    counts = {name: len(values) for name, values in figures.items()}
    assert len(set(counts.values())) == 1, counts  # every topic every cycle
    n = counts["frequency_hz"]
    assert n > 0.9 * 50.0 * 11.0, counts  # the session's 11.5 s at 50 cycles/s
    # before the window (4 s) is full: NaN, and the status says why
    early = [d for d in diagnostics
             if d[2].get("observed mode", "").startswith("window not full")]
    assert early, [d[2].get("observed mode") for d in diagnostics[:5]]
    assert all(math.isnan(float(d[2][KEY_OF["frequency_hz"]])) for d in early)
    assert all(math.isnan(v) for values in figures.values() for v in values[:50])
    # once the window holds the chatter: finite figures with their standard errors
    late = {name: values[-25:] for name, values in figures.items()}
    statuses = [d[2].get("observed mode") for d in diagnostics[-5:]]
    for name, values in late.items():
        assert all(math.isfinite(v) for v in values), (name, statuses)
    assert all(17.0 <= f <= 22.0 for f in late["frequency_hz"])
    assert all(se > 0.0 for name in ("frequency_hz_se", "damping_ratio_se", "real_part_se")
               for se in late[name])
    for zeta, omega_re in zip(late["damping_ratio"], late["real_part"], strict=True):
        assert math.copysign(1.0, zeta) == -math.copysign(1.0, omega_re)  # Re = -zeta omega_n
    values = diagnostics[-1][2]
    assert values["observed mode"] == "ok"
    for name, key in OBSERVED_KEYS:
        if name in figures:  # the key-values carry the published figures in full precision
            assert float(values[key]) in figures[name], key
    assert float(values[KEY_OF["amplitude"]]) > 0.0
    # the limit cycle rings on to the end, whatever the model says: chatter observed, held
    first = next(i for i, d in enumerate(diagnostics) if d[1].startswith("chatter observed"))
    assert all(d[0] == ERROR and d[1].startswith("chatter observed")
               for d in diagnostics[first:]), [d[1] for d in diagnostics[first:]]


def test_a_stable_session_replayed_raises_no_chatter_and_no_error(
        listener, start_node, domain_id, tmp_path):
    _, diagnostics = replay_into_node(STABLE_BAG, listener, start_node, domain_id,
                                      tmp_path)
    assert diagnostics
    assert not [d[1] for d in diagnostics if d[0] == ERROR or "chatter observed" in d[1]]
    usable = [d for d in diagnostics if d[2].get("observed mode") == "ok"]
    assert usable  # the verdict had estimates to judge
    assert all(float(d[2][KEY_OF["damping_ratio"]]) > -3 * float(
        d[2][KEY_OF["damping_ratio_se"]]) for d in usable)
