"""Message -> model-quantity conversions shared by the node and the bag tools (no ROS)."""

from msg_adapters import adapters, frames
from msg_adapters.adapters import *  # noqa: F403 - the package's API is its modules' __all__
from msg_adapters.frames import *  # noqa: F403

__all__ = [*adapters.__all__, *frames.__all__]
