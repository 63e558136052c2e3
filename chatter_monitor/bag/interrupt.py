"""Stopping an analysis on SIGINT or SIGTERM with a partial report instead of nothing.

The first signal sets a flag the pipeline polls (:func:`requested`) while it reads, and
raises :class:`Interrupted` inside :func:`abortable` stages (the detector, the figures: no
loop of ours to poll); a second one raises KeyboardInterrupt (docs/offline_analysis.md,
"Writing the report"). A worker process is told by a signal of its own
(:func:`install_in_worker`).
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from collections.abc import Iterator
    from types import FrameType
    from typing import Any

__all__ = ["SIGNALS", "Interrupted", "abortable", "exit_status", "handle_signals",
           "install_in_worker", "request", "requested"]

SIGNALS = (signal.SIGINT, signal.SIGTERM)
_state = {"signum": 0, "abortable": 0}


class Interrupted(BaseException):
    """The first signal, raised inside an :func:`abortable` stage.

    A BaseException, as KeyboardInterrupt: no library's ``except Exception`` swallows it.
    """


@contextlib.contextmanager
def abortable() -> Iterator[None]:
    """Within the block the first signal raises :class:`Interrupted` (also one come before)."""
    if _state["signum"]:
        raise Interrupted
    _state["abortable"] += 1
    try:
        yield
    finally:
        _state["abortable"] -= 1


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
        if _state["abortable"]:
            raise Interrupted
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


def install_in_worker(stop_event: Any, stop_signum: Any) -> None:
    """A worker process's handlers: set the flag, say nothing (the parent does).

    A signal sent to the parent alone reaches the worker as the parent's ``stop_event``
    (its number in ``stop_signum.value``): a thread waits for it and sends this process
    the same signal (SIGTERM if the parent is gone).
    """
    _state["signum"] = 0
    handler = _handler(None)
    for s in SIGNALS:
        signal.signal(s, handler)  # type: ignore[arg-type]

    def watch() -> None:
        try:
            while not stop_event.wait(1.0):
                pass
            signum = int(stop_signum.value) or signal.SIGINT
        except (OSError, EOFError):  # the parent (its manager) is gone: stop too
            signum = signal.SIGTERM
        if not _state["signum"]:  # not told already (a Ctrl-C reaches the whole group)
            os.kill(os.getpid(), signum)

    threading.Thread(target=watch, name="stop-watch", daemon=True).start()
