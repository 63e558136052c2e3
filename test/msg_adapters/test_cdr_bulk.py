"""Bulk CDR decoding (msg_adapters.cdr) against the per-message adapters, bit for bit.

The messages are rclpy's, serialised by the real rmw (Fast DDS's CDR, as a bag records
them); the per-message side deserialises them with rosbags, as the bag analysis does without
bulk decoding, and runs the adapters of msg_adapters.adapters.
"""

from __future__ import annotations

import math
from functools import partial

import pytest
from geometry_msgs.msg import TwistStamped, WrenchStamped
from hypothesis import given, settings
from hypothesis import strategies as st
from rclpy.serialization import serialize_message
from rosbags.typesys import Stores, get_typestore
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64

from msg_adapters import adapter_for, channel_samples
from msg_adapters.cdr import BULK_TYPES, bulk_adapter, clock_ns, float64_cdr

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
FINITE = st.floats(allow_nan=False, allow_infinity=False, width=64)
ANY_FLOAT = st.floats(width=64)  # NaN and inf too: they decode as they are
STAMPS = st.tuples(st.integers(0, 2**31 - 1), st.integers(0, 999_999_999))


def _stamped(msg, stamp, frame="base_link"):
    msg.header.stamp.sec, msg.header.stamp.nanosec = stamp
    msg.header.frame_id = frame
    return msg


def twist(stamp, v, frame="base_link"):
    m = _stamped(TwistStamped(), stamp, frame)
    m.twist.linear.x, m.twist.angular.z = v, 0.3
    return m


def imu(stamp, v, frame="base_link"):
    m = _stamped(Imu(), stamp, frame)
    roll = v if math.isfinite(v) else 0.2
    m.orientation.x, m.orientation.w = math.sin(roll / 2), math.cos(roll / 2)
    m.orientation.y, m.orientation.z = 0.01, -0.02
    m.orientation_covariance[4] = 1e-3
    m.angular_velocity.z = v
    return m


def joints(stamp, v, frame="rear", names=("rear_wheel", "swingarm"), effort=(0.0, 0.0)):
    return _stamped(JointState(name=list(names), position=[3.0, v], velocity=[v * 700.0, 0.0],
                               effort=list(effort)), stamp, frame)


def wrench(stamp, v, frame="rear_contact"):
    m = _stamped(WrenchStamped(), stamp, frame)
    m.wrench.force.x, m.wrench.force.y, m.wrench.force.z = v, -2.5 * v, 113.0 + v
    m.wrench.torque.z = 1.0
    return m


def float64(stamp, v, frame=""):
    return Float64(data=v)


MAKERS = {
    "geometry_msgs/msg/TwistStamped": twist,
    "sensor_msgs/msg/Imu": imu,
    "sensor_msgs/msg/JointState": joints,
    "geometry_msgs/msg/WrenchStamped": wrench,
    "std_msgs/msg/Float64": float64,
}
OPTIONS = {"suspension": {"joint": "swingarm", "sign": -1.0, "offset": 0.0125},
           "wheel_speed": {"joint": "rear_wheel"}}


def per_message(role, type_name, raws, options):
    """What the adapters give on each message deserialised by rosbags."""
    adapter = adapter_for(role, type_name)
    out = []
    for raw in raws:
        stamp, value = adapter(TYPESTORE.deserialize_cdr(raw, type_name), options)
        out.append((stamp, channel_samples(role, value)))
    return out


def same_bits(a, b):
    """Equal, NaNs included (a NaN payload decodes to a NaN)."""
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    if isinstance(a, tuple) and isinstance(b, tuple):
        return len(a) == len(b) and all(same_bits(x, y) for x, y in zip(a, b, strict=True))
    return a == b


@pytest.mark.parametrize(("role", "type_name"), sorted(BULK_TYPES))
@settings(max_examples=30, deadline=None)
@given(data=st.lists(st.tuples(STAMPS, ANY_FLOAT), min_size=1, max_size=40))
def test_bulk_decoding_equals_the_adapter_on_each_message(role, type_name, data):
    options = OPTIONS.get(role, {})
    raws = [bytes(serialize_message(MAKERS[type_name](stamp, v))) for stamp, v in data]
    got = bulk_adapter(role, type_name, options).decode(raws)
    assert got is not None
    expected = per_message(role, type_name, raws, options)
    assert len(got.stamps) == len(raws)
    for k, want in enumerate(expected):
        assert same_bits(got.sample(k), want)


@pytest.mark.parametrize(("role", "type_name"), sorted(BULK_TYPES))
@settings(max_examples=30, deadline=None)
@given(data=st.lists(st.tuples(STAMPS, ANY_FLOAT, st.sampled_from(["", "a", "base_link"])),
                     min_size=1, max_size=20))
def test_one_message_decoding_equals_the_adapter_on_it(role, type_name, data):
    """What the node's raw subscriptions take: one message at a time, frame_ids changing."""
    options = OPTIONS.get(role, {})
    raws = [bytes(serialize_message(MAKERS[type_name](stamp, v, frame)))
            for stamp, v, frame in data]
    adapter = bulk_adapter(role, type_name, options)
    for raw, want in zip(raws, per_message(role, type_name, raws, options), strict=True):
        got = adapter.decode_one(raw)
        assert got is not None
        assert same_bits(got, want)


def test_a_zero_stamp_is_none_as_the_adapter_says():
    raws = [bytes(serialize_message(twist((0, 0), 50.0))),
            bytes(serialize_message(twist((1, 0), 51.0)))]
    got = bulk_adapter("speed", "geometry_msgs/msg/TwistStamped").decode(raws)
    assert got.sample(0) == (None, (("speed", 50.0),))
    assert got.sample(1) == (1_000_000_000, (("speed", 51.0),))


@pytest.mark.parametrize(("role", "type_name", "raws"), [
    # a frame_id of another length: the offsets move
    ("speed", "geometry_msgs/msg/TwistStamped",
     [serialize_message(twist((1, 0), 1.0)), serialize_message(twist((1, 0), 1.0, "map"))]),
    # the same length, another frame_id: decoded one by one, as a recorder would have it
    ("speed", "geometry_msgs/msg/TwistStamped",
     [serialize_message(twist((1, 0), 1.0, "abc")), serialize_message(twist((1, 0), 1.0,
                                                                             "xyz"))]),
    # the joints in another order
    ("suspension", "sensor_msgs/msg/JointState",
     [serialize_message(joints((1, 0), 0.1)),
      serialize_message(joints((1, 0), 0.1, names=("swingarm", "rear_wheel")))]),
    # no joint of that name: the per-message adapter says so
    ("suspension", "sensor_msgs/msg/JointState",
     [serialize_message(joints((1, 0), 0.1, names=("rear_wheel", "fork")))]),
    # a truncated message
    ("tyre_force", "geometry_msgs/msg/WrenchStamped",
     [serialize_message(wrench((1, 0), 1.0)), serialize_message(wrench((1, 0), 2.0))[:-8]]),
    # not little-endian CDR
    ("roll", "sensor_msgs/msg/Imu",
     [b"\x00\x00" + bytes(serialize_message(imu((1, 0), 0.1)))[2:]]),
])
def test_what_is_not_one_fixed_layout_is_left_to_the_per_message_path(role, type_name, raws):
    adapter = bulk_adapter(role, type_name, OPTIONS.get(role, {}))
    assert adapter.decode([bytes(r) for r in raws]) is None


@pytest.mark.parametrize(("role", "type_name", "raw"), [
    ("suspension", "sensor_msgs/msg/JointState",  # no joint of that name
     serialize_message(joints((1, 0), 0.1, names=("rear_wheel", "fork")))),
    ("tyre_force", "geometry_msgs/msg/WrenchStamped",  # the torque cut off
     serialize_message(wrench((1, 0), 1.0))[:-8]),
    ("speed", "geometry_msgs/msg/TwistStamped",  # eight bytes too many
     bytes(serialize_message(twist((1, 0), 1.0))) + bytes(8)),
    ("roll", "sensor_msgs/msg/Imu",  # a covariance short
     serialize_message(imu((1, 0), 0.1))[:-72]),
    ("speed", "std_msgs/msg/Float64", b"\x00\x01\x00\x00\x00\x00"),  # no double
    ("roll", "sensor_msgs/msg/Imu",  # not little-endian CDR
     b"\x00\x00" + bytes(serialize_message(imu((1, 0), 0.1)))[2:]),
])
def test_a_message_not_of_its_layout_is_left_to_the_deserialiser(role, type_name, raw):
    adapter = bulk_adapter(role, type_name, OPTIONS.get(role, {}))
    assert adapter.decode_one(bytes(raw)) is None
    assert adapter.decode([bytes(raw)]) is None  # alone in a batch, too


def _dispatcher():
    from chatter_monitor.inputs import InputDispatcher
    from chatter_monitor.node_config import load_node_config

    return InputDispatcher(load_node_config())


def test_feed_raw_takes_what_feed_takes():
    from rclpy.serialization import deserialize_message

    by_raw, by_msg = _dispatcher(), _dispatcher()
    msgs = {"speed": twist((5, 0), 41.0), "roll": imu((5, 0), 0.3),
            "suspension": joints((5, 0), 0.2), "tyre_force": wrench((5, 0), -300.0)}
    for role, msg in msgs.items():
        raw = bytes(serialize_message(msg))
        got = by_raw.feed_raw(role, raw, 6_000_000_000,
                              partial(deserialize_message, message_type=type(msg)))
        want = by_msg.feed(role, msg, 6_000_000_000)
        assert got == want
        assert got.accepted
    assert by_raw.estimator.estimate(6_000_000_000) == by_msg.estimator.estimate(6_000_000_000)


def test_feed_raw_says_what_is_wrong_and_keeps_going():
    from rclpy.serialization import deserialize_message

    d = _dispatcher()
    no_joint = bytes(serialize_message(joints((1, 0), 0.1, names=("rear_wheel", "fork"))))
    got = d.feed_raw("suspension", no_joint, 2_000_000_000,
                     lambda r: deserialize_message(r, JointState))
    assert not got.accepted
    assert "joint 'swingarm' not in the JointState" in got.error
    garbage = d.feed_raw("tyre_force", b"\x00\x01\x00\x00\x07", 2_000_000_000,
                         lambda r: deserialize_message(r, WrenchStamped))
    assert garbage.error.startswith("/rear_tyre/wrench: ")
    assert (d.unreadable["suspension"], d.unreadable["tyre_force"]) == (1, 1)
    ok = d.feed_raw("tyre_force", bytes(serialize_message(wrench((1, 0), 1.0))),
                    2_000_000_000, lambda r: deserialize_message(r, WrenchStamped))
    assert ok.accepted


def test_a_joint_state_without_effort_decodes_as_rclpy_reads_it():
    # Fast DDS pads the empty trailing array; rosbags 0.11 refuses it (test_bag_decoders)
    msgs = [joints((5, i), 0.1 * i, effort=()) for i in range(3)]
    raws = [bytes(serialize_message(m)) for m in msgs]
    got = bulk_adapter("suspension", "sensor_msgs/msg/JointState",
                       OPTIONS["suspension"]).decode(raws)
    adapter = adapter_for("suspension", "sensor_msgs/msg/JointState")
    assert got is not None
    for k, m in enumerate(msgs):
        want_stamp, value = adapter(m, OPTIONS["suspension"])
        assert got.sample(k) == (want_stamp, channel_samples("suspension", value))


def test_the_layout_is_learnt_again_when_the_topic_changes_it():
    adapter = bulk_adapter("speed", "geometry_msgs/msg/TwistStamped")
    first = [bytes(serialize_message(twist((1, 0), 1.0)))]
    later = [bytes(serialize_message(twist((2, 0), 2.0, "odom_frame_with_a_long_name")))]
    assert adapter.decode(first).sample(0) == (1_000_000_000, (("speed", 1.0),))
    assert adapter.decode(later).sample(0) == (2_000_000_000, (("speed", 2.0),))
    assert adapter.decode([]) is None  # nothing to decode in bulk


def test_types_without_a_bulk_decoder_say_so():
    assert bulk_adapter("speed", "nav_msgs/msg/Odometry") is None
    assert ("speed", "nav_msgs/msg/Odometry") not in BULK_TYPES


@given(st.floats(width=64))
def test_the_figures_are_packed_as_rmw_serialises_a_float64(value):
    """The node publishes its figures as these bytes: they must be what rclpy would send."""
    assert float64_cdr(value) == bytes(serialize_message(Float64(data=value)))


@given(st.integers(-(2**31), 2**31 - 1), st.integers(0, 2**32 - 1))
def test_a_clock_tick_reads_as_rmw_serialises_it(sec, nanosec):
    """The node's own /clock subscription reads every tick with clock_ns."""
    msg = Clock()
    msg.clock.sec, msg.clock.nanosec = sec, nanosec
    raw = bytes(serialize_message(msg))
    assert clock_ns(raw) == sec * 1_000_000_000 + nanosec
    # the same tick from a big-endian writer (rosbags writes either)
    big = TYPESTORE.serialize_cdr(TYPESTORE.types["rosgraph_msgs/msg/Clock"](
        clock=TYPESTORE.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)),
        "rosgraph_msgs/msg/Clock", little_endian=False)
    assert big[:2] == b"\x00\x00"
    assert clock_ns(bytes(big)) == sec * 1_000_000_000 + nanosec


@pytest.mark.parametrize("raw", [b"", bytes(serialize_message(Clock())) + bytes(4),
                                 bytes(serialize_message(Clock()))[:-1],
                                 b"\x00\x02\x00\x00" + bytes(8)])
def test_what_is_not_a_clock_tick_reads_as_none(raw):
    assert clock_ns(raw) is None


def _multiarray(labels, data):
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension

    m = Float64MultiArray()
    m.layout.dim = [MultiArrayDimension(label=text, size=len(data), stride=len(data))
                    for text in labels]
    m.data = list(data)
    return serialize_message(m)


@settings(max_examples=40, deadline=None)
@given(labels=st.lists(st.text(min_size=0, max_size=12).filter(lambda t: "\x00" not in t),
                       max_size=3),
       rows=st.integers(1, 5).flatmap(lambda n: st.lists(
           st.lists(ANY_FLOAT, min_size=n, max_size=n), min_size=1, max_size=6)))
def test_a_multiarray_batch_reads_as_rosbags_deserialises_it(labels, rows):
    from msg_adapters.cdr import float64_multiarray_rows

    raws = [_multiarray(labels, r) for r in rows]
    got = float64_multiarray_rows(raws)
    assert got is not None
    for raw, values in zip(raws, got.data.tolist(), strict=True):
        msg = TYPESTORE.deserialize_cdr(raw, "std_msgs/msg/Float64MultiArray")
        assert got.label == (str(msg.layout.dim[0].label) if labels else "")
        assert [float(v) for v in msg.data] == pytest.approx(values, nan_ok=True, rel=0,
                                                              abs=0)


def test_a_multiarray_batch_of_another_layout_is_left_to_the_one_by_one_path():
    from msg_adapters.cdr import float64_multiarray_rows

    a = _multiarray(["speed,roll"], [1.0, 2.0])
    assert float64_multiarray_rows([a, _multiarray(["speed,yaw"], [1.0, 2.0])]) is None
    assert float64_multiarray_rows([a, _multiarray(["speed,roll"], [1.0])]) is None
    assert float64_multiarray_rows([a, a[:-1]]) is None
    assert float64_multiarray_rows([]) is None
    assert float64_multiarray_rows([b"\x00\x00" + a[2:]]) is None  # big-endian
    assert float64_multiarray_rows([a[:-8]]) is None  # the data cut short
