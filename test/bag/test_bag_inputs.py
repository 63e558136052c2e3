"""InputDispatcher: the per-message dispatch the node and the offline analysis share."""

import math

import pytest
from rosbags.typesys import Stores, get_typestore

from chatter_monitor.inputs import InputDispatcher
from chatter_monitor.node_config import config_from_values, load_node_config
from msg_adapters import RollSample, channel_samples

TS = get_typestore(Stores.ROS2_JAZZY)
T = TS.types


def header(t_ns):
    return T["std_msgs/msg/Header"](
        stamp=T["builtin_interfaces/msg/Time"](sec=t_ns // 10**9, nanosec=t_ns % 10**9),
        frame_id="")


def wrench(t_ns, fx, fy, fz):
    v = T["geometry_msgs/msg/Vector3"]
    return T["geometry_msgs/msg/WrenchStamped"](
        header=header(t_ns),
        wrench=T["geometry_msgs/msg/Wrench"](force=v(x=fx, y=fy, z=fz), torque=v(x=0, y=0, z=0)))


def twist(t_ns, speed):
    v = T["geometry_msgs/msg/Vector3"]
    return T["geometry_msgs/msg/TwistStamped"](
        header=header(t_ns),
        twist=T["geometry_msgs/msg/Twist"](linear=v(x=speed, y=0, z=0), angular=v(x=0, y=0, z=0)))


def test_a_wrench_feeds_fx_fy_fz_in_sae_by_role_or_by_topic():
    d = InputDispatcher(load_node_config())
    fed = d.feed("tyre_force", wrench(10**9, -42.0, -55.0, 113.0), 5)
    assert fed.accepted
    assert fed.error is None
    assert fed.stamp_ns == 10**9  # the header stamp, not the receive time
    assert dict(fed.samples) == {"fx": -42.0, "fy": 55.0, "fz": -113.0}
    fed = d.feed("/rear_tyre/wrench", wrench(2 * 10**9, -40.0, 0.0, 100.0), 5)
    assert fed.role == "tyre_force"
    assert d.received["tyre_force"] == 2


def test_a_message_without_a_stamp_gets_the_receive_time_and_a_note_once():
    d = InputDispatcher(load_node_config())
    first = d.feed("speed", twist(0, 70.0), 123_000)
    second = d.feed("speed", twist(0, 70.0), 124_000)
    assert first.stamp_ns == 123_000
    assert second.stamp_ns == 124_000
    assert first.note is not None
    assert "receive time" in first.note
    assert second.note is None
    assert d.receive_time_stamped["speed"] == 2


def test_an_unreadable_message_is_counted_not_raised():
    config = config_from_values({"inputs.suspension.joint": "no_such_joint"})
    d = InputDispatcher(config)
    msg = T["sensor_msgs/msg/JointState"](header=header(10**9), name=["swingarm"],
                                           position=[0.2], velocity=[], effort=[])
    fed = d.feed("suspension", msg, 0)
    assert not fed.accepted
    assert "no_such_joint" in fed.error
    assert d.unreadable["suspension"] == 1


def test_time_going_back_restarts_the_estimator_and_says_so():
    d = InputDispatcher(load_node_config())
    assert not d.feed("speed", twist(10 * 10**9, 70.0), 0).reset
    assert not d.feed("speed", twist(11 * 10**9, 70.0), 0).reset
    fed = d.feed("speed", twist(1 * 10**9, 70.0), 0)
    assert fed.reset
    assert fed.accepted
    assert d.estimator.resets == 1


def test_ages_and_timeouts_are_keyed_by_role():
    d = InputDispatcher(load_node_config())
    d.feed("speed", twist(10**9, 70.0), 10**9)  # received when stamped
    ages = d.ages(d.estimator.estimate(2 * 10**9))
    assert set(ages) == set(d.timeouts()) == {"speed", "roll", "suspension", "tyre_force"}
    assert ages["speed"] == pytest.approx(1.0)
    assert ages["roll"] is None


def test_one_topic_may_feed_two_roles():
    config = config_from_values({"inputs.wheel_speed.topic": "/rear_suspension/joint_states"})
    d = InputDispatcher(config)
    assert {i.role for i in d.inputs if i.topic == "/rear_suspension/joint_states"} == {
        "suspension", "wheel_speed"}
    msg = T["sensor_msgs/msg/JointState"](header=header(10**9), name=["swingarm", "rear_wheel"],
                                           position=[0.2, 0.0], velocity=[0.0, 230.0], effort=[])
    assert dict(d.feed("wheel_speed", msg, 0).samples) == {"wheel_speed": 230.0}


def test_channel_samples_of_a_roll_sample_with_and_without_yaw_rate():
    assert channel_samples("roll", RollSample(0.3, -0.1)) == (("roll", 0.3), ("yaw_rate", -0.1))
    assert channel_samples("roll", RollSample(0.3, None)) == (("roll", 0.3),)
    assert math.isnan(dict(channel_samples("speed", float("nan")))["speed"])
