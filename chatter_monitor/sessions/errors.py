"""Errors raised while making a session: bad input, an output in the way, a failed step."""

from __future__ import annotations

__all__ = [
    "BagWriteError",
    "ManoeuvreError",
    "OutputExistsError",
    "SessionError",
    "SimulationError",
]


class SessionError(Exception):
    """Base class of every error the sessions package raises on purpose."""


class ManoeuvreError(SessionError):
    """A manoeuvre file, or a setup it names, is missing, malformed or non-physical."""


class OutputExistsError(SessionError):
    """The output bag folder exists and may not (or cannot safely) be replaced."""


class BagWriteError(SessionError):
    """The bag could not be written (the storage library refused or the disk failed)."""


class SimulationError(SessionError):
    """The time integration of the manoeuvre failed."""
