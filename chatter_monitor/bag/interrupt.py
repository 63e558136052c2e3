"""Stopping an analysis on SIGINT or SIGTERM with a partial report instead of nothing.

The first signal sets a flag the pipeline polls (:func:`requested`); a second one raises
KeyboardInterrupt (docs/offline_analysis.md, "Writing the report").
"""

from __future__ import annotations

import contextlib
import signal
import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from collections.abc import Iterator
    from types import FrameType

__all__ = ["SIGNALS", "exit_status", "handle_signals", "install_in_worker", "request",
           "requested"]

SIGNALS = (signal.SIGINT, signal.SIGTERM)
_state = {"signum": 0}


def requested() -> int:
    """The number of the signal that asked to stop, 0 if none has."""
    return _state["signum"]


def request(signum: int = signal.SIGINT) -> None:
    """Ask the analysis to stop (as the signal ``signum`` would)."""
    if not _state["signum"]:
        _state["signum"] = int(signum)


def exit_status(signum: int) -> int:
    """The exit status of a run stopped by ``signum``: 128 + its number."""
    return 128 + int(signum)


def _handler(prog: str | None) -> signal.Handlers | object:
    def handle(signum: int, frame: FrameType | None) -> None:
        if _state["signum"]:
            raise KeyboardInterrupt
        _state["signum"] = signum
        if prog:
            print(f"\n{prog}: {signal.Signals(signum).name}: stopping; writing the partial "
                  "report of what was analysed (again to abandon it)", file=sys.stderr,
                  flush=True)
    return handle


@contextlib.contextmanager
def handle_signals(prog: str | None = None) -> Iterator[None]:
    """Within the block, SIGINT and SIGTERM ask to stop (the second one aborts)."""
    _state["signum"] = 0
    handler = _handler(prog)
    old = {s: signal.signal(s, handler) for s in SIGNALS}  # type: ignore[arg-type]
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def install_in_worker() -> None:
    """A worker process's handlers: set the flag, say nothing (the parent does)."""
    _state["signum"] = 0
    handler = _handler(None)
    for s in SIGNALS:
        signal.signal(s, handler)  # type: ignore[arg-type]
