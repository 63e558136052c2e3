"""One adapter, three message sources: rclpy, rosbags and mcap-ros2-support agree exactly.

Each rclpy message is serialised and written, as is, into an MCAP rosbag2 with rosbags'
Writer; the bag is read back with rosbags (deserialise_cdr) and with mcap-ros2-support
(read_ros2_messages), and every adapter gives the same stamp and value for all three.

A JointState whose last array (``effort``) is empty is serialised by Fast DDS with four
alignment bytes after the empty length; rosbags 0.11 refuses that ("CDR message size
mismatch") while mcap-ros2-support reads it. It is written to the bag too, on a topic of its
own, and the rosbags side is an expected failure until rosbags accepts it.
"""

from __future__ import annotations

import math

import pytest
from geometry_msgs.msg import TwistStamped, WrenchStamped
from mcap_ros2.reader import read_ros2_messages
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64

from msg_adapters import ADAPTERS, adapter_for

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


def _stamp(msg):
    msg.header.stamp.sec, msg.header.stamp.nanosec = 1_700_000_000, 123_456_789
    return msg


def _twist():
    m = _stamp(TwistStamped())
    m.twist.linear.x = 72.2222
    return m


def _odometry():
    m = _stamp(Odometry())
    m.twist.twist.linear.x = 61.1111
    return m


def _imu():
    m = _stamp(Imu())
    roll = 0.453786
    m.orientation.x, m.orientation.w = math.sin(roll / 2), math.cos(roll / 2)
    m.orientation.z = 0.01  # a little heading: not a unit quaternion's job to be tidy here
    m.angular_velocity.z = -0.0783
    return m


def _joints(effort=(0.0, 0.0)):
    return _stamp(JointState(name=["rear_wheel", "swingarm"], position=[3.0, 0.185005],
                             velocity=[194.0, -0.01], effort=list(effort)))


def _wrench():
    m = _stamp(WrenchStamped())
    m.wrench.force.x, m.wrench.force.y, m.wrench.force.z = -42.0, -55.114, 113.0
    return m


MESSAGES = {
    "geometry_msgs/msg/TwistStamped": _twist,
    "nav_msgs/msg/Odometry": _odometry,
    "std_msgs/msg/Float64": lambda: Float64(data=0.2),
    "sensor_msgs/msg/Imu": _imu,
    "sensor_msgs/msg/JointState": _joints,
    "geometry_msgs/msg/WrenchStamped": _wrench,
}
NO_EFFORT_TOPIC = "/joint_states_without_effort"
OPTIONS = {"suspension": {"sign": -1.0, "offset": 0.1}}


def topic_of(type_name):
    return "/" + type_name.replace("/msg/", "_").replace("/", "_").lower()


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    """An MCAP rosbag2 with one rclpy-serialised message per type; returns path, originals."""
    originals = {topic_of(t): (t, make()) for t, make in MESSAGES.items()}
    originals[NO_EFFORT_TOPIC] = ("sensor_msgs/msg/JointState", _joints(effort=()))
    path = tmp_path_factory.mktemp("bags") / "adapters"
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        for i, (topic, (type_name, msg)) in enumerate(originals.items()):
            connection = writer.add_connection(topic, type_name, typestore=TYPESTORE)
            writer.write(connection, 1_000 + i, serialize_message(msg))
    return path, originals


def read_with_rosbags(path, topic):
    with Reader(path) as reader:
        for connection, _, raw in reader.messages():
            if connection.topic == topic:
                return TYPESTORE.deserialize_cdr(raw, connection.msgtype)
    raise LookupError(topic)


def read_with_mcap(path, topic):
    [mcap_file] = path.glob("*.mcap")
    [message] = [m.ros_msg for m in read_ros2_messages(str(mcap_file), topics=[topic])]
    return message


@pytest.fixture(scope="module")
def decoded(bag):
    """type name -> (rclpy message, rosbags message, mcap-ros2-support message)."""
    path, originals = bag
    return {type_name: (msg, read_with_rosbags(path, topic), read_with_mcap(path, topic))
            for topic, (type_name, msg) in originals.items() if topic != NO_EFFORT_TOPIC}


@pytest.mark.parametrize(("role", "type_name"), sorted(ADAPTERS))
def test_the_adapter_gives_the_same_result_on_all_three(decoded, role, type_name):
    adapter = adapter_for(role, type_name)
    options = OPTIONS.get(role, {})
    rclpy_msg, rosbags_msg, mcap_msg = decoded[type_name]
    expected = adapter(rclpy_msg, options)
    assert adapter(rosbags_msg, options) == expected
    assert adapter(mcap_msg, options) == expected
    assert type(rclpy_msg) is not type(rosbags_msg) is not type(mcap_msg)


def test_stamps_survive_the_bag(decoded):
    for type_name in ("geometry_msgs/msg/TwistStamped", "nav_msgs/msg/Odometry"):
        for msg in decoded[type_name]:
            assert adapter_for("speed", type_name)(msg, {})[0] == 1_700_000_000_123_456_789


@pytest.mark.parametrize("role", ["suspension", "wheel_speed"])
def test_mcap_ros2_reads_a_joint_state_without_effort(bag, role):
    path, originals = bag
    type_name, original = originals[NO_EFFORT_TOPIC]
    adapter = adapter_for(role, type_name)
    options = OPTIONS.get(role, {})
    assert adapter(read_with_mcap(path, NO_EFFORT_TOPIC), options) == adapter(original, options)


@pytest.mark.xfail(reason="rosbags 0.11 refuses the 4 alignment bytes Fast DDS writes after an "
                          "empty trailing double array (CDR message size mismatch)",
                   strict=False)
def test_rosbags_reads_a_joint_state_without_effort(bag):
    path, originals = bag
    type_name, original = originals[NO_EFFORT_TOPIC]
    adapter = adapter_for("suspension", type_name)
    assert adapter(read_with_rosbags(path, NO_EFFORT_TOPIC), {}) == adapter(original, {})
