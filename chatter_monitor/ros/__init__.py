"""The live ROS 2 node, ``chatter_monitor_node``: the rclpy layer over the online core.

``errors`` (what stops the node at start, exit status 2), ``parameters`` (ROS declarations
from :data:`chatter_monitor.node_config.PARAMETERS`), ``diagnostics`` (the ``/diagnostics``
message), ``executor`` (the EventsExecutor with its check and the single-threaded fallback,
the spin loop) and ``node`` (:class:`~chatter_monitor.ros.node.ChatterMonitorNode`,
``main``). Nothing is imported here, so ``import chatter_monitor.ros.errors`` loads no rclpy.
"""

__all__ = ["diagnostics", "errors", "executor", "node", "parameters"]
