"""The live ROS 2 node, ``chatter_monitor_node``: the rclpy layer over the online core."""

__all__ = ["executor", "node", "parameters"]
