"""The bench's tools: the tiled long session, the bare read, the node figures, the children.

Smoke and correctness tests only: no timing assertions.
"""

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from bench import longbag, node
from bench.bagread import read_all
from bench.procs import proc_cpu_s, proc_rss_kb, ros_env, run_measured
from chatter_monitor.bag.reader import BagReader

REPO = Path(__file__).resolve().parents[2]

pytestmark = pytest.mark.skipif(not (longbag.SOURCE_BAG / "metadata.yaml").is_file(),
                                reason="the bundled session is missing")

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


@pytest.fixture(scope="module")
def source():
    return longbag.load_source()


def _stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def test_shift_stamp_moves_the_header_stamp_and_nothing_else(source):
    shift = 3 * longbag.tile_period_ns(source) + 987_654_321
    seen = set()
    for m in source.messages:
        if m.msgtype not in longbag._STAMPED or m.msgtype in seen:
            continue
        seen.add(m.msgtype)
        before = TYPESTORE.deserialize_cdr(m.raw, m.msgtype)
        after = TYPESTORE.deserialize_cdr(longbag.shift_stamp(m.raw, shift), m.msgtype)
        assert _stamp_ns(after) == _stamp_ns(before) + shift
        after.header.stamp = before.header.stamp
        assert repr(after) == repr(before)
    assert seen == longbag._STAMPED


def test_tiles_are_in_log_time_order_with_the_source_rates(source):
    period = longbag.tile_period_ns(source)
    assert period % longbag.TILE_STEP_NS == 0
    assert period > source.end_ns - source.start_ns
    duration = 2.5 * period * 1e-9
    tiled = list(longbag.tiled_messages(source, duration))
    times = [m.log_time_ns for m in tiled]
    assert times == sorted(times)
    assert times[-1] <= source.start_ns + round(duration * 1e9)
    # three copies (the last one cut short), the setup once
    setup = [m for m in tiled if m.msgtype == "std_msgs/msg/String"]
    assert len(setup) == 1
    per_topic = {}
    for m in tiled:
        per_topic.setdefault(m.topic, []).append(m)
    src_topic = {}
    for m in source.messages:
        src_topic.setdefault(m.topic, []).append(m)
    for topic, ms in per_topic.items():
        if topic == "/session/setup":
            continue
        n = len(src_topic[topic])
        assert 2 * n < len(ms) < 3 * n
        # the second copy is the first shifted by one tile period, stamps too
        assert ms[n].log_time_ns == ms[0].log_time_ns + period
        if ms[0].msgtype in longbag._STAMPED:
            first = TYPESTORE.deserialize_cdr(ms[0].raw, ms[0].msgtype)
            second = TYPESTORE.deserialize_cdr(ms[n].raw, ms[n].msgtype)
            assert _stamp_ns(second) == _stamp_ns(first) + period


def test_tiled_bag_is_written_once_and_read_back(tmp_path):
    path = longbag.tiled_bag(20.0, cache_dir=tmp_path)
    again = longbag.tiled_bag(20.0, cache_dir=tmp_path)
    assert again == path
    with BagReader(path) as bag:
        info = bag.info
        assert info.storage == "mcap"
        assert 19.9 < info.duration_s <= 20.0
        assert longbag.SOURCE_BAG.name in info.custom_data["chatter_monitor.setup"]
        assert "chatter_monitor.bench.tiled" in info.custom_data
        count = sum(1 for _ in bag.messages())
    assert count == info.message_count
    n, seconds = read_all(path)
    assert n == count
    assert seconds > 0.0
    with AnyReader([path]) as reader:  # zstd chunks, as the bundled bags
        assert reader.message_count == count


def test_bagread_command_prints_one_json_line(tmp_path):
    path = longbag.tiled_bag(12.0, cache_dir=tmp_path)
    m = run_measured([sys.executable, "-m", "bench.bagread", str(path)], cwd=REPO,
                     timeout_s=120)
    assert m.returncode == 0, m.stderr
    record = json.loads(m.stdout.strip().splitlines()[-1])
    assert record["messages"] > 20000
    assert m.max_rss_kb > 0
    assert m.wall_s > 0.0


def test_run_measured_kills_a_child_past_its_deadline():
    with pytest.raises(TimeoutError):
        run_measured([sys.executable, "-c", "import time; time.sleep(60)"], timeout_s=0.5)


def test_ros_env_keeps_discovery_on_loopback():
    env = ros_env(17)
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert env["ROS_DOMAIN_ID"] == "17"
    assert "_ROS_WHEELS_BOOTSTRAP_COMPLETE" not in env


def test_proc_readings_of_this_process():
    assert proc_cpu_s(__import__("os").getpid()) > 0.0
    assert proc_rss_kb(__import__("os").getpid()) > 1000


def test_missed_cycles_count_the_gaps():
    period = 10_000_000
    t = np.arange(100, dtype=np.int64) * period
    assert node._missed(t, period) == 0
    assert node._missed(np.delete(t, [10, 11, 50]), period) == 3
    jittered = t + np.tile([0, 3_000_000], 50)
    assert node._missed(jittered, period) == 0


def test_node_figures_from_a_synthetic_session():
    period = 10_000_000
    w0 = 1_000_000_000_000
    starts = w0 + np.arange(1, 101) * period
    newest = starts - 400_000  # the newest input 0.4 ms before each cycle
    ends = starts + 600_000
    margin = starts + 800_000  # arrives 0.8 ms after the cycle started
    session = {
        "result": {"cycle_start_ns": starts.tolist(), "cycle_end_ns": ends.tolist(),
                   "newest_input_ns": newest.tolist(), "executor": "events",
                   "received": {"speed": 1000, "roll": 1000, "suspension": 1000,
                                "tyre_force": 999}},
        "observer": {"speed_margin": margin.tolist(), "real_part": (margin + 1000).tolist()},
        "load": {"start_ns": w0, "end_ns": w0 + 101 * period, "achieved_rate_hz": 1000.0,
                 "sent": {"speed": 1000, "roll": 1000, "suspension": 1000,
                          "tyre_force": 1000}},
        "cpu_share": 0.4, "rss_warm_kb": 100_000, "rss_end_kb": 101_024,
    }
    f = node._node_figures(session)
    assert f["node_messages_lost"] == 1
    assert f["node_missed_cycles"] == 0
    assert f["node_latency_p50_ms"] == pytest.approx(1.2)
    assert f["node_latency_p99_ms"] == pytest.approx(1.2)
    assert f["node_cycle_ms_p50"] == pytest.approx(0.6)
    assert f["node_cycle_jitter_p99_ms"] == pytest.approx(0.0)
    assert f["node_rss_growth_mb"] == pytest.approx(1.0)
    assert f["node_cpu_percent"] == pytest.approx(40.0)
