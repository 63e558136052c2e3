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
    """A message cannot be decoded, or a storage rosbags reads cannot be opened (cut short).

    The reader raises it for one message (the analysis counts it and goes on) or when a
    sqlite3 bag cannot be opened at all; the command exits 3. Damaged MCAP storage does
    not raise: :attr:`chatter_monitor.bag.reader.BagReader.lost` says what was lost.
    """
