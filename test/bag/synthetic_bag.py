"""A small session bag for the bag tools' tests, written with rosbags' Writer.

The reference braking region ridden in a few seconds, on the node's default topics and
types (REP-103 messages), with a ground truth, a setup, sensor noise and, optionally, a
19 Hz oscillation painted on the suspension, wheel and Fz signals from ``chatter_at`` on
(growing at ``growth`` 1/s to a limit cycle). Painted, not simulated: the bag tools'
tests need known signals; the simulated sessions are `bags/` (chatter_simulate).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import yaml
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from chatter_monitor.config_paths import reference_region_path
from chatter_monitor.model import load_region

T0_NS = 1_700_000_000_000_000_000
LATENCY_NS = 1_000_000
OP_LABEL = "speed,roll,swingarm_angle,fx,fy,fz,yaw_rate"
G = 9.81


def operating_point(t, hold=2.0, ride=6.0):
    """The true operating point at t (s): region start held, the region, its end held."""
    pts = load_region(reference_region_path()).points
    keys = ("speed", "roll", "swingarm_angle", "fx", "fy", "fz")
    table = np.array([[getattr(p, k) for k in keys] for p in pts])
    u = np.clip((np.asarray(t, float) - hold) / ride, 0.0, 1.0) * (len(pts) - 1)
    out = {k: np.interp(u, np.arange(len(pts)), table[:, j]) for j, k in enumerate(keys)}
    out["yaw_rate"] = G * np.tan(out["roll"]) / out["speed"]
    return out


def chatter_amplitude(t, chatter_at, growth, start=0.01, limit=1.0):
    """Logistic growth from ``start`` to ``limit`` (fractions of the limit cycle)."""
    t = np.asarray(t, float)
    if chatter_at is None:
        return np.zeros_like(t)
    e = np.exp(growth * np.clip(t - chatter_at, -50.0, 50.0))
    a = start * e / (1.0 + start * (e - 1.0) / limit)
    return np.where(t >= chatter_at - 3.0, a, 0.0)


def write_session(path, *, duration=10.0, chatter_at=None, growth=4.0, seed=1,
                  setup=None, stamps=True, extra_topics=(), hold=1.0, ride=6.0):
    """Write a bag folder at ``path``; returns it."""
    path = Path(path)
    ts = get_typestore(Stores.ROS2_JAZZY)
    types = ts.types
    rng = np.random.default_rng(seed)
    writer = Writer(path, version=8, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    conns = {}
    for topic, msgtype in (
        ("/session/setup", "std_msgs/msg/String"),
        ("/vehicle/speed", "geometry_msgs/msg/TwistStamped"),
        ("/vehicle/imu", "sensor_msgs/msg/Imu"),
        ("/rear_suspension/joint_states", "sensor_msgs/msg/JointState"),
        ("/rear_tyre/wrench", "geometry_msgs/msg/WrenchStamped"),
        ("/ground_truth/operating_point", "std_msgs/msg/Float64MultiArray"),
        *extra_topics,
    ):
        conns[topic] = writer.add_connection(topic, msgtype, typestore=ts)

    def header(t_ns):
        if not stamps:
            return types["std_msgs/msg/Header"](
                stamp=types["builtin_interfaces/msg/Time"](sec=0, nanosec=0), frame_id="")
        return types["std_msgs/msg/Header"](
            stamp=types["builtin_interfaces/msg/Time"](sec=t_ns // 10**9, nanosec=t_ns % 10**9),
            frame_id="base_link")

    vec3 = types["geometry_msgs/msg/Vector3"]
    records = []
    setup_text = yaml.safe_dump(setup or {"name": "synthetic", "parameters": {
        "file": "reference", "changes": {}}})
    records.append((T0_NS, "/session/setup", types["std_msgs/msg/String"](data=setup_text)))

    def add(rate, make):
        n = int(duration * rate)
        t = np.arange(1, n + 1) / rate
        op = operating_point(t, hold, ride)
        amp = chatter_amplitude(t, chatter_at, growth)
        osc = amp * np.sin(2 * math.pi * 19.0 * t)
        for i in range(n):
            t_ns = T0_NS + round(t[i] * 1e9)
            msg = make(t_ns, {k: v[i] for k, v in op.items()}, osc[i], t[i])
            records.append((t_ns + LATENCY_NS, msg[0], msg[1]))

    def speed(t_ns, op, osc, t):
        tw = types["geometry_msgs/msg/Twist"](
            linear=vec3(x=op["speed"] + 0.05 * rng.standard_normal(), y=0.0, z=0.0),
            angular=vec3(x=0.0, y=0.0, z=0.0))
        return "/vehicle/speed", types["geometry_msgs/msg/TwistStamped"](header=header(t_ns),
                                                                         twist=tw)

    def imu(t_ns, op, osc, t):
        r = op["roll"] + 0.002 * rng.standard_normal()
        q = types["geometry_msgs/msg/Quaternion"](x=math.sin(r / 2), y=0.0, z=0.0,
                                                  w=math.cos(r / 2))
        cov = np.zeros(9)
        return "/vehicle/imu", types["sensor_msgs/msg/Imu"](
            header=header(t_ns), orientation=q, orientation_covariance=cov,
            angular_velocity=vec3(x=0.0, y=0.0, z=-op["yaw_rate"]),
            angular_velocity_covariance=cov,
            linear_acceleration=vec3(x=0.0, y=0.0, z=G), linear_acceleration_covariance=cov)

    def joints(t_ns, op, osc, t):
        alpha = op["swingarm_angle"] + 0.004 * osc + 2e-5 * rng.standard_normal()
        omega = op["speed"] / 0.3 + 3.0 * osc + 0.02 * rng.standard_normal()
        return "/rear_suspension/joint_states", types["sensor_msgs/msg/JointState"](
            header=header(t_ns), name=["swingarm", "rear_wheel"],
            position=np.array([alpha, omega * t]), velocity=np.array([0.0, omega]),
            effort=np.zeros(0))

    def wrench(t_ns, op, osc, t):
        fz = op["fz"] + 40.0 * osc + 0.5 * rng.standard_normal()
        f = vec3(x=op["fx"], y=-op["fy"], z=-fz)
        w = types["geometry_msgs/msg/Wrench"](force=f, torque=vec3(x=0.0, y=0.0, z=0.0))
        return "/rear_tyre/wrench", types["geometry_msgs/msg/WrenchStamped"](
            header=header(t_ns), wrench=w)

    def truth(t_ns, op, osc, t):
        layout = types["std_msgs/msg/MultiArrayLayout"](
            dim=[types["std_msgs/msg/MultiArrayDimension"](label=OP_LABEL, size=7, stride=7)],
            data_offset=0)
        data = np.array([op[k] for k in OP_LABEL.split(",")])
        return "/ground_truth/operating_point", types["std_msgs/msg/Float64MultiArray"](
            layout=layout, data=data)

    add(100, speed)
    add(200, imu)
    add(500, joints)
    add(500, wrench)
    add(100, truth)
    records.sort(key=lambda r: r[0])
    for t_ns, topic, msg in records:
        writer.write(conns[topic], t_ns, ts.serialize_cdr(msg, msg.__msgtype__))
    writer.close()
    return path
