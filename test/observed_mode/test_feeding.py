"""InputDispatcher feeds the mode estimator: one message at a time or in columns, the same."""

import dataclasses
import itertools

import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

from chatter_monitor.inputs import InputDispatcher
from chatter_monitor.model import OperatingPoint
from chatter_monitor.node_config import load_node_config
from msg_adapters.cdr import bulk_adapter
from validation.linear_oracle import simulate_linear

TS = get_typestore(Stores.ROS2_JAZZY)
T = TS.types
MID_REGION = OperatingPoint(speed=66.6667, roll=0.296706, swingarm_angle=0.217293, fx=-36.0,
                            fy=40.968, fz=-134.0)


def header(t_ns):
    return T["std_msgs/msg/Header"](
        stamp=T["builtin_interfaces/msg/Time"](sec=t_ns // 10**9, nanosec=t_ns % 10**9),
        frame_id="")


def joint_state(t_ns, alpha, wheel_speed):
    return T["sensor_msgs/msg/JointState"](
        header=header(t_ns), name=["swingarm", "rear_wheel"],
        position=np.array([alpha, 0.0]), velocity=np.array([0.0, wheel_speed]),
        effort=np.array([], dtype=np.float64))


def wrench(t_ns, fz):
    v = T["geometry_msgs/msg/Vector3"]
    # REP-103 z up: the ground's force on the tyre is +|Fz|, SAE's fz is negative
    return T["geometry_msgs/msg/WrenchStamped"](
        header=header(t_ns),
        wrench=T["geometry_msgs/msg/Wrench"](force=v(x=-36.0, y=0.0, z=-fz),
                                             torque=v(x=0.0, y=0.0, z=0.0)))


@pytest.fixture(scope="module")
def messages(params):
    p = dataclasses.replace(params, c_s=1000.0)
    run = simulate_linear(MID_REGION, p, 5.0, 7)
    t = run.stamps_ns
    ch = run.channels
    susp = [TS.serialize_cdr(joint_state(int(t[k]), float(ch["swingarm_angle"][k]),
                                         float(ch["wheel_speed"][k])),
                             "sensor_msgs/msg/JointState") for k in range(t.size)]
    force = [TS.serialize_cdr(wrench(int(t[k]), float(ch["fz"][k])),
                              "geometry_msgs/msg/WrenchStamped") for k in range(t.size)]
    return run, susp, force


def test_the_wheel_in_the_suspension_message_feeds_the_mode_estimator(messages):
    run, susp, force = messages
    d = InputDispatcher(load_node_config())
    assert d.carried_wheel is not None  # no wheel_speed input in the bundled configuration
    deser = TS.deserialize_cdr
    for k, t in enumerate(run.stamps_ns.tolist()):
        d.feed("suspension", deser(susp[k], "sensor_msgs/msg/JointState"), t + 10**6)
        d.feed("tyre_force", deser(force[k], "geometry_msgs/msg/WrenchStamped"), t + 10**6)
    now = int(run.stamps_ns[-1])
    m = d.mode_estimator.estimate(now)
    assert m.usable, m.status
    assert abs(m.frequency_hz - run.frequency_hz) < 4 * m.frequency_hz_se


def test_one_at_a_time_and_in_columns_give_the_same_estimates(messages):
    run, susp, force = messages
    t = run.stamps_ns
    receive = t + 10**6
    cycles = np.arange(t[0] // 10**8 * 10**8 + 10**8, t[-1], 10**8)

    one = InputDispatcher(load_node_config())
    by_message = []
    k = 0
    for now in cycles.tolist():
        while k < t.size and receive[k] <= now:
            for key, raw, typ in (("suspension", susp[k], "sensor_msgs/msg/JointState"),
                                  ("tyre_force", force[k], "geometry_msgs/msg/WrenchStamped")):
                fed = one.feed_raw(key, raw, int(receive[k]),
                                   lambda b, typ=typ: TS.deserialize_cdr(b, typ))
                assert fed.accepted
            k += 1
        by_message.append(one.mode_estimator.estimate(now))

    cols = InputDispatcher(load_node_config())
    inputs = {i.role: i for i in cols.inputs}
    s_dec = bulk_adapter("suspension", "sensor_msgs/msg/JointState", inputs["suspension"].options)
    w_dec = bulk_adapter("wheel_speed", "sensor_msgs/msg/JointState", {"joint": "rear_wheel"})
    f_dec = bulk_adapter("tyre_force", "geometry_msgs/msg/WrenchStamped", {})
    by_block = []
    edges = [0, *np.searchsorted(receive, cycles[::7], side="right").tolist(), t.size]
    blocks = [(a, b) for a, b in itertools.pairwise(edges) if b > a]
    for a, b in blocks:
        sb, wb, fb = s_dec.decode(susp[a:b]), w_dec.decode(susp[a:b]), f_dec.decode(force[a:b])
        assert cols.takes_columns(inputs["suspension"], sb, receive[a:b])
        cols.feed_columns(inputs["suspension"], sb, receive[a:b],
                          carried={"wheel_speed": wb.columns["wheel_speed"]})
        assert cols.takes_columns(inputs["tyre_force"], fb, receive[a:b])
        cols.feed_columns(inputs["tyre_force"], fb, receive[a:b])
        # the block's cycles after it was fed whole, as the bag analysis runs them
        for now in cycles[(cycles >= receive[a]) & (cycles < (receive[b] if b < t.size
                                                                else receive[-1] + 1))]:
            by_block.append((int(now), cols.mode_estimator.estimate(int(now))))
    got = dict(by_block)
    compared = [(m, got[now]) for now, m in zip(cycles.tolist(), by_message, strict=True)
                if now in got]
    assert sum(m.usable for m, _ in compared) >= 5
    for m, in_columns in compared:
        assert in_columns == m  # bit for bit


def test_a_restart_of_the_estimator_restarts_the_mode_estimator(messages):
    run, susp, force = messages
    d = InputDispatcher(load_node_config())
    deser = TS.deserialize_cdr
    for k, t in enumerate(run.stamps_ns.tolist()):
        d.feed("suspension", deser(susp[k], "sensor_msgs/msg/JointState"), t)
        d.feed("tyre_force", deser(force[k], "geometry_msgs/msg/WrenchStamped"), t)
    assert d.mode_estimator.estimate(int(run.stamps_ns[-1])).usable
    back = int(run.stamps_ns[0])  # time goes back 5 s: a replay looping
    d.feed("suspension", deser(susp[0], "sensor_msgs/msg/JointState"), back)
    assert d.estimator.resets == 1
    # the first update instant whose window (it ends arrival_margin_s before the instant)
    # holds the sample fed after the restart
    settings = d.mode_estimator.settings
    m = d.mode_estimator.estimate(back + round(1e9 / settings.update_hz)
                                  + round(1e9 * settings.arrival_margin_s))
    assert m.status.startswith("window not full")


def test_a_re_set_dispatcher_keeps_the_window_when_the_settings_stay(messages):
    run, susp, _ = messages
    d = InputDispatcher(load_node_config())
    deser = TS.deserialize_cdr
    for k, t in enumerate(run.stamps_ns.tolist()):
        d.feed("suspension", deser(susp[k], "sensor_msgs/msg/JointState"), t)
    again = InputDispatcher(load_node_config(), estimator=d.estimator)
    again.keep_state_of(d)
    assert again.mode_estimator is d.mode_estimator
