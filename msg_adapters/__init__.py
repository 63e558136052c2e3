"""Message -> model-quantity conversions shared by the node and the bag tools.

Pure functions on message objects (attribute access only: rclpy, rosbags and
mcap-ros2-support messages alike), registered by (role, message type). Nothing here
imports ROS.
"""

from msg_adapters.adapters import (
    ADAPTERS,
    ROLE_CHANNELS,
    ROLES,
    Adapter,
    RollSample,
    adapter_for,
    channel_samples,
    normalise_type_name,
    stamp_ns,
    swingarm_angle,
)
from msg_adapters.errors import AdapterError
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
    "quaternion_roll",
    "rep103_to_sae_vector",
    "rep103_to_sae_yaw_rate",
    "stamp_ns",
    "swingarm_angle",
]
