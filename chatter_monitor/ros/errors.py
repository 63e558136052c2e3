"""Errors of the ROS layer."""

from __future__ import annotations

__all__ = ["NodeConfigError"]


class NodeConfigError(Exception):
    """The node cannot start with its parameters (exit status 2).

    The message names what is wrong: the parameter and its value, or the motorcycle
    parameter file and its key.
    """
