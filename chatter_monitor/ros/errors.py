"""Errors of the ROS layer."""

from __future__ import annotations

__all__ = ["NodeConfigError"]


class NodeConfigError(Exception):
    """The node cannot start with its parameters (exit status 2); the message names why."""
