"""The live ROS 2 node, ``chatter_monitor_node``: the rclpy layer over the online core.

Nothing is imported here, so ``import chatter_monitor.ros.errors`` loads no rclpy.
"""

__all__ = ["errors", "executor", "node", "parameters"]
