"""Errors of the bag tools, and the exit status each one gives."""

from __future__ import annotations

__all__ = ["BagError", "BagInputError", "IncompleteBagError"]


class BagError(Exception):
    """Base of the bag tools' errors."""


class BagInputError(BagError):
    """Not a bag, unreadable metadata, or no topic the node's parameter file asks for.

    Nothing is analysed; the command exits 2.
    """


class IncompleteBagError(BagError):
    """The bag ends early or breaks off while being read (a truncated recording).

    What was read before the break is analysed and reported; the command exits 3.
    """
