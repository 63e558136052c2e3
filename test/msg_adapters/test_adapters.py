"""The adapters on rclpy messages: one hand-worked message per (role, type)."""

from __future__ import annotations

import math

import pytest
from geometry_msgs.msg import TwistStamped, WrenchStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64

from msg_adapters import ADAPTERS, AdapterError, RollSample, adapter_for, normalise_type_name


def stamped(msg, sec=3, nanosec=5):
    msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
    return msg


def test_twist_speed_and_its_stamp():
    msg = stamped(TwistStamped())
    msg.twist.linear.x = 72.2222
    assert adapter_for("speed", "geometry_msgs/msg/TwistStamped")(msg, {}) == \
        (3_000_000_005, 72.2222)


def test_odometry_speed():
    msg = stamped(Odometry())
    msg.twist.twist.linear.x = 61.1
    assert adapter_for("speed", "nav_msgs/msg/Odometry")(msg, {}) == (3_000_000_005, 61.1)


def test_imu_roll_and_yaw_rate_in_sae():
    msg = stamped(Imu())
    roll = math.radians(8.0)
    msg.orientation.x, msg.orientation.w = math.sin(roll / 2), math.cos(roll / 2)
    msg.angular_velocity.z = -0.0191  # REP-103: turning right
    stamp, sample = adapter_for("roll", "sensor_msgs/msg/Imu")(msg, {})
    assert stamp == 3_000_000_005
    assert sample.roll == pytest.approx(roll, abs=1e-15)
    assert sample.yaw_rate == 0.0191  # SAE: positive turning right


def test_float64_roll_has_no_yaw_rate():
    assert adapter_for("roll", "std_msgs/msg/Float64")(Float64(data=0.3), {}) == \
        (None, RollSample(0.3, None))


def test_swingarm_from_a_joint_state_with_sign_and_offset():
    msg = stamped(JointState(name=["rear_wheel", "swingarm"], position=[12.0, 0.26],
                             velocity=[210.0, 0.0]))
    adapter = adapter_for("suspension", "sensor_msgs/msg/JointState")
    assert adapter(msg, {}) == (3_000_000_005, 0.26)
    _, alpha = adapter(msg, {"sign": -1.0, "offset": 0.5})
    assert alpha == pytest.approx(-0.26 + 0.5, abs=1e-15)
    assert adapter_for("wheel_speed", "sensor_msgs/msg/JointState")(msg, {}) == \
        (3_000_000_005, 210.0)


def test_a_missing_joint_names_it_and_the_ones_there():
    msg = JointState(name=["front_wheel"], position=[0.0])
    with pytest.raises(AdapterError, match=r"'swingarm' not in the JointState.*front_wheel"):
        adapter_for("suspension", "sensor_msgs/JointState")(msg, {})
    with pytest.raises(AdapterError, match="no position"):
        adapter_for("suspension", "sensor_msgs/JointState")(
            JointState(name=["swingarm"]), {})


def test_wrench_force_in_sae():
    msg = stamped(WrenchStamped())
    msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z = -42.0, -55.114, 113.0
    assert adapter_for("tyre_force", "geometry_msgs/msg/WrenchStamped")(msg, {}) == \
        (3_000_000_005, (-42.0, 55.114, -113.0))


def test_headers_without_a_stamp_give_none_for_the_receive_time():
    assert adapter_for("speed", "geometry_msgs/msg/TwistStamped")(TwistStamped(), {})[0] is None
    assert adapter_for("speed", "std_msgs/msg/Float64")(Float64(data=1.0), {}) == (None, 1.0)
    assert adapter_for("suspension", "std_msgs/msg/Float64")(Float64(data=0.2),
                                                             {"sign": -1.0}) == (None, -0.2)


def test_unknown_roles_and_types_are_refused_listing_what_is_supported():
    with pytest.raises(AdapterError, match="unknown input role"):
        adapter_for("steering", "std_msgs/msg/Float64")
    with pytest.raises(AdapterError, match=r"supported: .*TwistStamped"):
        adapter_for("speed", "geometry_msgs/msg/Twist")


def test_type_names_with_or_without_msg():
    assert normalise_type_name("geometry_msgs/TwistStamped") == "geometry_msgs/msg/TwistStamped"
    assert normalise_type_name(" sensor_msgs/msg/Imu ") == "sensor_msgs/msg/Imu"


def test_every_role_and_type_pair_is_registered():
    assert set(ADAPTERS) == {
        ("speed", "geometry_msgs/msg/TwistStamped"), ("speed", "nav_msgs/msg/Odometry"),
        ("speed", "std_msgs/msg/Float64"), ("roll", "sensor_msgs/msg/Imu"),
        ("roll", "std_msgs/msg/Float64"), ("suspension", "sensor_msgs/msg/JointState"),
        ("suspension", "std_msgs/msg/Float64"), ("tyre_force", "geometry_msgs/msg/WrenchStamped"),
        ("wheel_speed", "sensor_msgs/msg/JointState"), ("wheel_speed", "std_msgs/msg/Float64"),
    }
