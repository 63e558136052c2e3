"""Give the heap's freed pages back to the system between the analysis's stages.

A long session's run frees many small and middling blocks (decoded chunks, per-stretch
lists) that glibc's allocator keeps for reuse, so the process stays as large as the run's
high mark; the report's stages after it (the detector, the figures) would then add to that
mark instead of reusing it. ``malloc_trim(0)`` hands those pages back. Elsewhere (not
glibc) this does nothing.
"""

from __future__ import annotations

import ctypes
import functools
from typing import Any

__all__ = ["return_freed_memory"]


@functools.cache
def _malloc_trim() -> Any:
    # the process's own symbols (libc's among them): find_library would fork ldconfig
    try:
        return ctypes.CDLL(None).malloc_trim
    except (OSError, AttributeError):
        return None


def return_freed_memory() -> None:
    """Return the heap's free pages to the system (glibc); nothing elsewhere."""
    trim = _malloc_trim()
    if trim is not None:
        trim(0)
