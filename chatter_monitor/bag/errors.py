"""Errors of the bag tools, and the exit status each one gives."""

from __future__ import annotations

__all__ = ["EXIT_BAD_INPUT", "EXIT_INCOMPLETE", "EXIT_INTERRUPTED", "EXIT_OK", "BagError",
           "BagInputError", "IncompleteBagError"]

EXIT_OK = 0
"""every bag read completely and reported (a replay: played to the end)"""
EXIT_BAD_INPUT = 2
"""the input cannot be analysed at all (bad usage, not a bag, no configured input): no report"""
EXIT_INCOMPLETE = 3
"""something that should have been analysed was not: the report is partial (``complete:
false``, the problems name it), or a replay could not play the whole bag"""
EXIT_INTERRUPTED = 130
"""stopped by SIGINT (128 + 2; SIGTERM gives 143): the report of what was analysed"""


class BagError(Exception):
    """Base of the bag tools' errors."""


class BagInputError(BagError):
    """Not a bag, unreadable metadata, or no topic the node's parameter file asks for (exit 2)."""


class IncompleteBagError(BagError):
    """A message cannot be decoded (counted: exit 3), or a storage cannot be opened (exit 2).

    Damaged MCAP storage does not raise: :attr:`chatter_monitor.bag.reader.BagReader.lost`.
    """
