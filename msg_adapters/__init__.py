"""Message -> model-quantity conversions shared by the node and the bag tools (no ROS)."""

from msg_adapters.adapters import (
    ADAPTERS,
    ROLE_CHANNELS,
    ROLES,
    Adapter,
    AdapterError,
    RollSample,
    adapter_for,
    channel_samples,
    normalise_type_name,
    stamp_ns,
    swingarm_angle,
)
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
