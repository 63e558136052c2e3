"""A bag chatter_simulate wrote is a rosbag2 MCAP bag both rosbags and mcap-ros2-support read,
with the same messages, on the node's topics and types, in REP-103 frames."""

from __future__ import annotations

import math
from collections import defaultdict

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.reader import read_ros2_messages
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from chatter_monitor.sessions.messages import OPERATING_POINT_LABEL, TOPICS
from chatter_monitor.sessions.session import SETUP_CUSTOM_DATA_KEY

START_NS = 1_700_000_000 * 10**9


def _rosbags_messages(bag):
    """topic -> list of (log_time_ns, message), read with rosbags."""
    out = defaultdict(list)
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        for conn, log_time, raw in reader.messages():
            out[conn.topic].append((log_time, reader.deserialize(raw, conn.msgtype)))
    return out, types


def _mcap_messages(bag):
    """topic -> list of (log_time_ns, message), read with mcap-ros2-support."""
    out = defaultdict(list)
    types = {}
    for m in read_ros2_messages(str(bag / f"{bag.name}.mcap")):
        out[m.channel.topic].append((m.log_time_ns, m.ros_msg))
        types[m.channel.topic] = m.schema.name
    return out, types


@pytest.fixture(scope="module")
def both(short_bag):
    return _rosbags_messages(short_bag), _mcap_messages(short_bag)


def _stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


def test_bag_is_a_rosbag2_folder_with_metadata_and_one_mcap(short_bag):
    assert sorted(p.name for p in short_bag.iterdir()) == ["metadata.yaml", "short.mcap"]
    meta = yaml.safe_load((short_bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["storage_identifier"] == "mcap"
    assert meta["relative_file_paths"] == ["short.mcap"]
    assert meta["starting_time"]["nanoseconds_since_epoch"] == START_NS
    counts = {t["topic_metadata"]["name"]: t["message_count"]
              for t in meta["topics_with_message_count"]}
    assert set(counts) == {t.name for t in TOPICS}
    assert sum(counts.values()) == meta["message_count"]
    # zstd-compressed MCAP chunks
    with (short_bag / "short.mcap").open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary.chunk_indexes
    assert {c.compression for c in summary.chunk_indexes} == {"zstd"}


def test_rosbags_and_mcap_ros2_read_the_same_topics_types_and_counts(both):
    (rb, rb_types), (mc, mc_types) = both
    assert rb_types == mc_types == {t.name: t.msgtype for t in TOPICS}
    assert {k: len(v) for k, v in rb.items()} == {k: len(v) for k, v in mc.items()}
    # 1.6 s at the default rates, both ends included
    assert {k: len(v) for k, v in rb.items()} == {
        "/vehicle/speed": 161, "/vehicle/imu": 321, "/rear_suspension/joint_states": 801,
        "/rear_tyre/wrench": 801, "/ground_truth/joint_states": 801,
        "/ground_truth/operating_point": 81, "/session/setup": 1}


def test_rosbags_and_mcap_ros2_read_the_same_field_values(both):
    (rb, _), (mc, _) = both
    for topic in rb:
        for (t_a, a), (t_b, b) in list(zip(rb[topic], mc[topic], strict=True))[::37]:
            assert t_a == t_b
            if topic == "/session/setup":
                assert a.data == b.data
            elif topic == "/ground_truth/operating_point":
                assert a.layout.dim[0].label == b.layout.dim[0].label
                assert list(a.data) == list(b.data)
            else:
                assert _stamp_ns(a) == _stamp_ns(b)
                assert a.header.frame_id == b.header.frame_id
        if topic == "/rear_tyre/wrench":
            for (_, a), (_, b) in zip(rb[topic], mc[topic], strict=True):
                fa, fb = a.wrench.force, b.wrench.force
                assert (fa.x, fa.y, fa.z) == (fb.x, fb.y, fb.z)
        if topic in ("/rear_suspension/joint_states", "/ground_truth/joint_states"):
            for (_, a), (_, b) in zip(rb[topic], mc[topic], strict=True):
                assert list(a.name) == list(b.name)
                assert list(a.position) == list(b.position)
                assert list(a.velocity) == list(b.velocity)
        if topic == "/vehicle/imu":
            for (_, a), (_, b) in zip(rb[topic], mc[topic], strict=True):
                assert (a.orientation.x, a.orientation.w, a.angular_velocity.z) == \
                    (b.orientation.x, b.orientation.w, b.angular_velocity.z)


def test_messages_are_logged_in_time_order_at_stamp_plus_latency(both):
    (rb, _), _ = both
    latency_ms = {"/vehicle/speed": 5, "/vehicle/imu": 2, "/rear_suspension/joint_states": 1,
                  "/rear_tyre/wrench": 1, "/ground_truth/joint_states": 0}
    rate_hz = {"/vehicle/speed": 100, "/vehicle/imu": 200, "/rear_suspension/joint_states": 500,
               "/rear_tyre/wrench": 500, "/ground_truth/joint_states": 500}
    for topic, ms in latency_ms.items():
        log = np.array([t for t, _ in rb[topic]])
        stamps = np.array([_stamp_ns(m) for _, m in rb[topic]])
        assert np.all(log - stamps == ms * 10**6)
        offsets = np.round(np.arange(stamps.size) * 1e9 / rate_hz[topic]).astype(np.int64)
        assert np.array_equal(stamps, START_NS + offsets)
    assert rb["/session/setup"][0][0] == START_NS


def test_sensor_topics_carry_the_ground_truth_in_rep103_frames(both):
    (rb, _), _ = both
    truth = {_stamp_ns(m): m for _, m in rb["/ground_truth/joint_states"]}
    assert list(next(iter(truth.values())).name) == ["alpha", "theta", "phi"]
    ops = [m for _, m in rb["/ground_truth/operating_point"]]
    assert ops[0].layout.dim[0].label == OPERATING_POINT_LABEL \
        == "speed,roll,swingarm_angle,fx,fy,fz,yaw_rate"
    op0 = dict(zip(OPERATING_POINT_LABEL.split(","), ops[0].data, strict=True))
    assert op0["fz"] == pytest.approx(-155.0, abs=0.2)  # SAE: negative under load (the
    # path's first corner is rounded over 0.1 s either side: not quite the waypoint's -155)
    assert op0["yaw_rate"] > 0.0  # SAE: a right turn (roll > 0) yaws positive

    # suspension: swingarm angle is alpha within its noise and resolution
    sus = [m for _, m in rb["/rear_suspension/joint_states"]]
    assert list(sus[0].name) == ["swingarm", "rear_wheel"]
    alpha = np.array([m.position[0] for m in sus])
    true_alpha = np.array([truth[_stamp_ns(m)].position[0] for m in sus])
    assert np.std(alpha - true_alpha) == pytest.approx(2e-5, rel=0.2)
    wheel_speed = np.array([m.velocity[1] for m in sus])
    assert np.all(wheel_speed > 200.0)  # rad/s, rolling forward at ~255 km/h
    wheel_angle = np.array([m.position[1] for m in sus])
    assert np.all(np.diff(wheel_angle) > 0.0)
    assert wheel_angle[-1] == pytest.approx(np.trapezoid(wheel_speed, dx=0.002), rel=1e-3)

    # wrench: the ground pushes the tyre up (+z in REP-103) and to the left in a right turn
    wrench = [m.wrench.force for _, m in rb["/rear_tyre/wrench"]]
    assert {m.header.frame_id for _, m in rb["/rear_tyre/wrench"]} == {"rear_contact"}
    fz_up = np.array([f.z for f in wrench])
    fy_left = np.array([f.y for f in wrench])
    fx = np.array([f.x for f in wrench])
    assert np.mean(fz_up[:50]) == pytest.approx(155.0, abs=1.0)
    assert np.mean(fy_left[:50]) == pytest.approx(-21.784, abs=1.0)
    assert np.mean(fx[:50]) == pytest.approx(-42.0, abs=1.0)

    # imu: roll from the quaternion, yaw rate negative (REP-103, z up) in a right turn
    imu = [m for _, m in rb["/vehicle/imu"]]
    q = imu[0].orientation
    roll = math.atan2(2.0 * (q.w * q.x + q.y * q.z), 1.0 - 2.0 * (q.x ** 2 + q.y ** 2))
    assert roll == pytest.approx(0.139626, abs=0.02)
    assert imu[0].angular_velocity.z == pytest.approx(-op0["yaw_rate"], abs=0.01)
    assert imu[0].linear_acceleration.z == pytest.approx(9.81, abs=0.2)

    speed = [m.twist.linear.x for _, m in rb["/vehicle/speed"]]
    assert speed[0] == pytest.approx(72.2222, abs=0.2)


def test_setup_is_on_the_setup_topic_and_in_the_metadata_custom_data(short_bag, both):
    (rb, _), _ = both
    text = rb["/session/setup"][0][1].data
    meta = yaml.safe_load((short_bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["custom_data"][SETUP_CUSTOM_DATA_KEY] == text
    setup = yaml.safe_load(text)
    assert setup["session"] == "short"
    assert setup["parameters"]["file"] == "reference"
    assert setup["parameters"]["changes"] == {"c_s": 350.0}
    assert setup["seed"] == 7
    assert setup["prediction"]["unstable"] is True
    assert set(setup["topics"]) == {"speed", "imu", "suspension", "wrench", "ground_truth_state",
                                    "ground_truth_operating_point", "setup"}
    assert setup["topics"]["imu"]["rate_hz"] == 200.0
    assert setup["topics"]["wrench"]["noise"]["fz"] == {"noise_sd": 2.0, "resolution": 0.1}


def test_simulated_loads_follow_the_true_operating_point(both):
    """The inputs hold the path's motion: the measured forces' slow part is the path's."""
    (rb, _), _ = both
    ops = rb["/ground_truth/operating_point"]  # no header: logged at its sample instant
    op_t = np.array([t for t, _ in ops], dtype=float)
    fields = OPERATING_POINT_LABEL.split(",")
    op = {f: np.array([m.data[i] for _, m in ops]) for i, f in enumerate(fields)}
    wrench = rb["/rear_tyre/wrench"]
    w_t = np.array([_stamp_ns(m) for _, m in wrench], dtype=float)
    force = np.array([[m.wrench.force.x, -m.wrench.force.y, -m.wrench.force.z]
                      for _, m in wrench])  # back to SAE
    for column, name in enumerate(("fx", "fy", "fz")):
        error = force[:, column] - np.interp(w_t, op_t, op[name])
        assert abs(np.mean(error)) < 0.5, name  # N; the sensor's noise is 2 N
