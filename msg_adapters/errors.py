"""Errors of the message adapters."""

from __future__ import annotations

__all__ = ["AdapterError"]


class AdapterError(ValueError):
    """A message cannot be converted: wrong type for the role, missing joint or field."""
