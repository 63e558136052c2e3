"""The live ROS 2 node, ``chatter_monitor_node``: the rclpy layer over the online core.

Modules, bottom up: ``errors`` (what stops the node at start, exit status 2),
``parameters`` (ROS declarations from :data:`chatter_monitor.node_config.PARAMETERS`),
``diagnostics`` (the ``/diagnostics`` status and the rate meters), ``executor`` (the
EventsExecutor with its check and the single-threaded fallback, the spin loop) and ``node``
(:class:`~chatter_monitor.ros.node.ChatterMonitorNode` and ``main``). The physics, the
estimator and the health levels stay ROS-free in :mod:`chatter_monitor`; this package only
moves messages, parameters and time between them and ROS. Nothing is imported here, so
``import chatter_monitor.ros.errors`` does not load rclpy.
"""

__all__ = ["diagnostics", "errors", "executor", "node", "parameters"]
