"""Errors raised by the physics core.

A small hierarchy, so that callers can catch the whole core with ``ModelError`` and still
tell a bad parameter file from a bad operating point or a tyre that cannot give the
measured force.
"""

from __future__ import annotations

__all__ = [
    "EquilibriumError",
    "ModelError",
    "OperatingPointError",
    "ParameterError",
    "TyreInverseError",
]


class ModelError(Exception):
    """Base class of every error the physics core raises on purpose."""


class ParameterError(ModelError):
    """A parameter file or value is missing, malformed or non-physical.

    The message names the file (when there is one), the key and the offending value.
    """


class OperatingPointError(ModelError):
    """An operating point is malformed or outside what the model can describe."""


class TyreInverseError(ModelError):
    """No slip pair on the tyre's rising branch gives the requested forces."""


class EquilibriumError(ModelError):
    """The quasistatic equilibrium cannot be completed from the operating point."""
