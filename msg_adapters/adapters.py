"""Message -> model quantity conversions, shared by the node and the bag tools.

Each adapter is a pure function ``(msg, options) -> (stamp_ns, value)`` that reads the
message by attribute access only, so the same function works on an rclpy message, on one
deserialised by rosbags and on one decoded by mcap-ros2-support. ``stamp_ns`` is None when
the message has no header or a zero stamp (the caller falls back to receive time). Values
are SI in the paper's SAE convention (``frames.py``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from msg_adapters.frames import quaternion_roll, rep103_to_sae_vector, rep103_to_sae_yaw_rate

__all__ = [
    "ADAPTERS",
    "ROLES",
    "ROLE_CHANNELS",
    "Adapter",
    "AdapterError",
    "RollSample",
    "adapter_for",
    "channel_samples",
    "normalise_type_name",
    "stamp_ns",
    "swingarm_angle",
]


class AdapterError(ValueError):
    """A message cannot be converted: wrong type for the role, missing joint or field."""


Adapter = Callable[[Any, Mapping[str, Any]], tuple[int | None, Any]]

ROLES = ("speed", "roll", "suspension", "tyre_force", "wheel_speed")
"""What each input topic gives the model."""

ROLE_CHANNELS: dict[str, tuple[str, ...]] = {
    "speed": ("speed",),
    "roll": ("roll", "yaw_rate"),
    "suspension": ("swingarm_angle",),
    "tyre_force": ("fx", "fy", "fz"),
    "wheel_speed": ("wheel_speed",),
}
"""The operating-point fields each role's value gives (roll: yaw_rate only when it has one)."""


@dataclass(frozen=True)
class RollSample:
    """Roll angle (rad, positive right side down) and, when the message has one, yaw rate."""

    roll: float
    yaw_rate: float | None
    """SAE yaw rate (rad/s, positive turning right), None when the message has none"""


def stamp_ns(msg: Any) -> int | None:
    """header.stamp in ns, None without a header or with a zero stamp."""
    header = getattr(msg, "header", None)
    if header is None:
        return None
    stamp = header.stamp
    ns = int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)
    return ns if ns > 0 else None


def _joint_index(msg: Any, options: Mapping[str, Any], default: str) -> int:
    name = str(options.get("joint", default))
    try:
        return list(msg.name).index(name)
    except ValueError:
        raise AdapterError(f"joint '{name}' not in the JointState (has: "
                           f"{', '.join(msg.name) or 'none'})") from None


def _float64(msg: Any, options: Mapping[str, Any]) -> tuple[int | None, float]:
    return None, float(msg.data)


def _twist_speed(msg: Any, options: Mapping[str, Any]) -> tuple[int | None, float]:
    return stamp_ns(msg), float(msg.twist.linear.x)


def _odometry_speed(msg: Any, options: Mapping[str, Any]) -> tuple[int | None, float]:
    return stamp_ns(msg), float(msg.twist.twist.linear.x)


def _imu_roll(msg: Any, options: Mapping[str, Any]) -> tuple[int | None, RollSample]:
    q = msg.orientation
    roll = quaternion_roll(float(q.x), float(q.y), float(q.z), float(q.w))
    return stamp_ns(msg), RollSample(roll, rep103_to_sae_yaw_rate(float(msg.angular_velocity.z)))


def _float64_roll(msg: Any, options: Mapping[str, Any]) -> tuple[int | None, RollSample]:
    return None, RollSample(float(msg.data), None)


def swingarm_angle(value: float, options: Mapping[str, Any]) -> float:
    """The paper's alpha from a measured angle: sign * value + offset."""
    return float(options.get("sign", 1.0)) * value + float(options.get("offset", 0.0))


def _joint_swingarm(msg: Any, options: Mapping[str, Any]) -> tuple[int | None, float]:
    i = _joint_index(msg, options, "swingarm")
    if i >= len(msg.position):
        raise AdapterError(f"JointState has no position for joint '{msg.name[i]}'")
    return stamp_ns(msg), swingarm_angle(float(msg.position[i]), options)


def _float64_swingarm(msg: Any, options: Mapping[str, Any]) -> tuple[int | None, float]:
    return None, swingarm_angle(float(msg.data), options)


def _wrench_force(
    msg: Any, options: Mapping[str, Any]
) -> tuple[int | None, tuple[float, float, float]]:
    f = msg.wrench.force
    return stamp_ns(msg), rep103_to_sae_vector(float(f.x), float(f.y), float(f.z))


def _joint_wheel_speed(msg: Any, options: Mapping[str, Any]) -> tuple[int | None, float]:
    i = _joint_index(msg, options, "rear_wheel")
    if i >= len(msg.velocity):
        raise AdapterError(f"JointState has no velocity for joint '{msg.name[i]}'")
    return stamp_ns(msg), float(msg.velocity[i])


ADAPTERS: dict[tuple[str, str], Adapter] = {
    ("speed", "geometry_msgs/msg/TwistStamped"): _twist_speed,
    ("speed", "nav_msgs/msg/Odometry"): _odometry_speed,
    ("speed", "std_msgs/msg/Float64"): _float64,
    ("roll", "sensor_msgs/msg/Imu"): _imu_roll,
    ("roll", "std_msgs/msg/Float64"): _float64_roll,
    ("suspension", "sensor_msgs/msg/JointState"): _joint_swingarm,
    ("suspension", "std_msgs/msg/Float64"): _float64_swingarm,
    ("tyre_force", "geometry_msgs/msg/WrenchStamped"): _wrench_force,
    ("wheel_speed", "sensor_msgs/msg/JointState"): _joint_wheel_speed,
    ("wheel_speed", "std_msgs/msg/Float64"): _float64,
}
"""(role, message type) -> adapter."""


def normalise_type_name(name: str) -> str:
    """'geometry_msgs/TwistStamped' or 'geometry_msgs/msg/TwistStamped' -> the latter."""
    parts = name.strip().split("/")
    if len(parts) == 2:
        return f"{parts[0]}/msg/{parts[1]}"
    return "/".join(parts)


def adapter_for(role: str, type_name: str) -> Adapter:
    """The adapter of ``role`` for messages of ``type_name``; AdapterError if none."""
    if role not in ROLES:
        raise AdapterError(f"unknown input role '{role}' (known: {', '.join(ROLES)})")
    key = (role, normalise_type_name(type_name))
    if key not in ADAPTERS:
        known = sorted(t for r, t in ADAPTERS if r == role)
        raise AdapterError(f"no adapter for {role} from '{type_name}' (supported: "
                           f"{', '.join(known)})")
    return ADAPTERS[key]


def channel_samples(role: str, value: Any) -> tuple[tuple[str, float], ...]:
    """An adapter's value as (channel, value) pairs.

    >>> channel_samples("tyre_force", (-42.0, 55.1, -113.0))
    (('fx', -42.0), ('fy', 55.1), ('fz', -113.0))
    >>> channel_samples("roll", RollSample(0.3, None))
    (('roll', 0.3),)
    """
    if role == "roll":
        if not isinstance(value, RollSample):
            raise AdapterError(f"roll adapter gave {type(value).__name__}, not a RollSample")
        if value.yaw_rate is None:
            return (("roll", float(value.roll)),)
        return (("roll", float(value.roll)), ("yaw_rate", float(value.yaw_rate)))
    if role == "tyre_force":
        fx, fy, fz = value
        return (("fx", float(fx)), ("fy", float(fy)), ("fz", float(fz)))
    return ((ROLE_CHANNELS[role][0], float(value)),)
