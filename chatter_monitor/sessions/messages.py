"""The session's topics and their ROS 2 messages, in REP-103 frames (bags/README.md's table).

The model works in the paper's SAE axes (x forward, y right, z down); ROS messages use
REP-103 (x forward, y left, z up): vectors negate y and z, a yaw rate is negated, the roll is
the same number in both. The swingarm angle, the wheel's spin and the ground truth keep the
paper's conventions.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from rosbags.typesys import Stores, get_typestore

from chatter_monitor.sessions.path import OPERATING_POINT_FIELDS

__all__ = [
    "GROUND_TRUTH_OPERATING_POINT",
    "GROUND_TRUTH_STATE",
    "IMU",
    "OPERATING_POINT_LABEL",
    "SESSION_SETUP",
    "SPEED",
    "SUSPENSION",
    "TOPICS",
    "WRENCH",
    "MessageFactory",
    "Topic",
]

class Topic(NamedTuple):
    """A topic of the session's bag."""

    name: str
    """the topic name"""
    msgtype: str
    """the ROS 2 message type"""


SPEED = Topic("/vehicle/speed", "geometry_msgs/msg/TwistStamped")
IMU = Topic("/vehicle/imu", "sensor_msgs/msg/Imu")
SUSPENSION = Topic("/rear_suspension/joint_states", "sensor_msgs/msg/JointState")
WRENCH = Topic("/rear_tyre/wrench", "geometry_msgs/msg/WrenchStamped")
GROUND_TRUTH_STATE = Topic("/ground_truth/joint_states", "sensor_msgs/msg/JointState")
GROUND_TRUTH_OPERATING_POINT = Topic("/ground_truth/operating_point",
                                     "std_msgs/msg/Float64MultiArray")
SESSION_SETUP = Topic("/session/setup", "std_msgs/msg/String")

TOPICS = (SPEED, IMU, SUSPENSION, WRENCH, GROUND_TRUTH_STATE, GROUND_TRUTH_OPERATING_POINT,
          SESSION_SETUP)
"""Every topic, in the order the bag's connections are made."""

SUSPENSION_JOINTS = ("swingarm", "rear_wheel")
GROUND_TRUTH_JOINTS = ("alpha", "theta", "phi")
OPERATING_POINT_LABEL = ",".join(OPERATING_POINT_FIELDS)
"""``layout.dim[0].label`` of the true operating point: its fields, comma separated."""
WRENCH_FRAME = "rear_contact"
BODY_FRAME = "base_link"

_NS_PER_S = 1_000_000_000
#: Variance given for the IMU's heading, which it does not measure (rad^2).
_UNKNOWN_VARIANCE = 1.0e6


def _diagonal(*variances: float) -> np.ndarray:
    out = np.zeros(9)
    out[[0, 4, 8]] = variances
    return out


class MessageFactory:
    """Builds the session's messages from SAE, SI values and serialises them to CDR."""

    def __init__(self) -> None:
        """Take the message classes from rosbags' ROS 2 Jazzy type store."""
        self.typestore = get_typestore(Stores.ROS2_JAZZY)
        t = self.typestore.types
        self._time = t["builtin_interfaces/msg/Time"]
        self._header = t["std_msgs/msg/Header"]
        self._vector = t["geometry_msgs/msg/Vector3"]
        self._quaternion = t["geometry_msgs/msg/Quaternion"]
        self._twist = t["geometry_msgs/msg/Twist"]
        self._twist_stamped = t[SPEED.msgtype]
        self._imu = t[IMU.msgtype]
        self._joint_state = t[SUSPENSION.msgtype]
        self._wrench = t["geometry_msgs/msg/Wrench"]
        self._wrench_stamped = t[WRENCH.msgtype]
        self._dimension = t["std_msgs/msg/MultiArrayDimension"]
        self._layout = t["std_msgs/msg/MultiArrayLayout"]
        self._float_array = t[GROUND_TRUTH_OPERATING_POINT.msgtype]
        self._string = t[SESSION_SETUP.msgtype]

    def _stamp(self, stamp_ns: int, frame_id: str) -> object:
        sec, nanosec = divmod(int(stamp_ns), _NS_PER_S)
        return self._header(stamp=self._time(sec=sec, nanosec=nanosec), frame_id=frame_id)

    def _serialise(self, msg: object, msgtype: str) -> bytes:
        return bytes(self.typestore.serialize_cdr(msg, msgtype))

    def speed(self, stamp_ns: int, speed: float) -> bytes:
        """/vehicle/speed: forward speed V_fx (m/s)."""
        zero = self._vector(x=0.0, y=0.0, z=0.0)
        msg = self._twist_stamped(
            header=self._stamp(stamp_ns, BODY_FRAME),
            twist=self._twist(linear=self._vector(x=float(speed), y=0.0, z=0.0), angular=zero))
        return self._serialise(msg, SPEED.msgtype)

    def imu(
        self,
        stamp_ns: int,
        roll: float,
        roll_rate: float,
        yaw_rate_sae: float,
        acceleration_sae: tuple[float, float, float],
        variances: tuple[float, float, float, float],
    ) -> bytes:
        """/vehicle/imu: roll (rad), roll rate and SAE yaw rate (rad/s), SAE specific force.

        ``variances`` (roll, roll rate, yaw rate, acceleration) go on the covariance diagonals
        (the unmeasured heading: 1e6 rad^2; the pitch rate: the roll rate's).
        """
        var_roll, var_rate, var_yaw, var_acc = variances
        ax, ay, az = acceleration_sae
        msg = self._imu(
            header=self._stamp(stamp_ns, BODY_FRAME),
            orientation=self._quaternion(x=math.sin(0.5 * roll), y=0.0, z=0.0,
                                         w=math.cos(0.5 * roll)),
            orientation_covariance=_diagonal(var_roll, var_roll, _UNKNOWN_VARIANCE),
            angular_velocity=self._vector(x=float(roll_rate), y=0.0, z=-float(yaw_rate_sae)),
            angular_velocity_covariance=_diagonal(var_rate, var_rate, var_yaw),
            linear_acceleration=self._vector(x=float(ax), y=-float(ay), z=-float(az)),
            linear_acceleration_covariance=_diagonal(var_acc, var_acc, var_acc),
        )
        return self._serialise(msg, IMU.msgtype)

    def _joint_states(
        self, stamp_ns: int, names: tuple[str, ...], position: list[float],
        velocity: list[float],
    ) -> bytes:
        msg = self._joint_state(
            header=self._stamp(stamp_ns, ""), name=list(names),
            position=np.array(position, dtype=np.float64),
            velocity=np.array(velocity, dtype=np.float64),
            effort=np.zeros(0, dtype=np.float64))
        return self._serialise(msg, SUSPENSION.msgtype)

    def suspension(
        self, stamp_ns: int, alpha: float, alpha_rate: float, wheel_angle: float,
        wheel_speed: float,
    ) -> bytes:
        """/rear_suspension/joint_states: swingarm (rad, rad/s) and rear wheel (rad, rad/s)."""
        return self._joint_states(stamp_ns, SUSPENSION_JOINTS, [alpha, wheel_angle],
                                  [alpha_rate, wheel_speed])

    def wrench(self, stamp_ns: int, fx: float, fy: float, fz: float) -> bytes:
        """/rear_tyre/wrench: the SAE ground forces (N), sent as (Fx, -Fy, -Fz)."""
        zero = self._vector(x=0.0, y=0.0, z=0.0)
        msg = self._wrench_stamped(
            header=self._stamp(stamp_ns, WRENCH_FRAME),
            wrench=self._wrench(force=self._vector(x=float(fx), y=-float(fy), z=-float(fz)),
                                torque=zero))
        return self._serialise(msg, WRENCH.msgtype)

    def ground_truth_state(self, stamp_ns: int, state: np.ndarray) -> bytes:
        """/ground_truth/joint_states: state (alpha, theta, phi, alpha', theta', phi')."""
        return self._joint_states(stamp_ns, GROUND_TRUTH_JOINTS, list(state[:3]),
                                  list(state[3:6]))

    def operating_point(self, values: np.ndarray) -> bytes:
        """/ground_truth/operating_point: the 7 OPERATING_POINT_FIELDS values (SAE, SI)."""
        n = len(OPERATING_POINT_FIELDS)
        msg = self._float_array(
            layout=self._layout(dim=[self._dimension(label=OPERATING_POINT_LABEL, size=n,
                                                     stride=n)], data_offset=0),
            data=np.asarray(values, dtype=np.float64).reshape(n).copy())
        return self._serialise(msg, GROUND_TRUTH_OPERATING_POINT.msgtype)

    def setup(self, text: str) -> bytes:
        """/session/setup: the setup, YAML text."""
        return self._serialise(self._string(data=text), SESSION_SETUP.msgtype)
