"""The analysis cycles of a bag: in this process, or in a second one beside the reading.

The pipeline (:mod:`chatter_monitor.bag.pipeline`) reads the bag and keeps the estimator up
to date; at each cycle instant it hands the estimate, the inputs' ages and their message
counts (:class:`CycleInput`) to a cycle runner, which does the rest of the node's cycle:
:class:`chatter_monitor.online.OnlineAnalyzer`, :class:`chatter_monitor.health.HealthMonitor`,
one :class:`~chatter_monitor.bag.cycles.CycleRow` per cycle, the level changes and the
results bag (a :class:`CycleSink`). The same objects run the same cycles in the same order
either way, so the numbers are the same to the bit:

- :class:`InlineCycles` runs each cycle at once, in the reading process;
- :class:`WorkerCycles` sends them, in blocks, to a child process (``spawn``: nothing of
  this process is inherited) that runs them while this one reads on: on a 2-core machine
  the cycles (about half of a long bag's analysis) then cost no wall time beyond what the
  reading takes. The queue between them is bounded, so a child that falls behind holds the
  reading back instead of piling estimates up in memory.

The child ignores SIGINT and SIGTERM: the reading process decides when to stop (it then
sends what it read, the child runs it and ends), and ends the child if it itself fails.
"""

from __future__ import annotations

import contextlib
import math
import multiprocessing
import os
import queue
import signal
import traceback
from typing import TYPE_CHECKING, Any, NamedTuple, Protocol

from chatter_monitor.bag.cycles import OP_FIELDS, CycleRow, CycleTable
from chatter_monitor.health import HealthMonitor, Level
from chatter_monitor.model import MODE_NAMES
from chatter_monitor.online import OnlineAnalyzer

if TYPE_CHECKING:
    from collections.abc import Callable
    from contextlib import AbstractContextManager

    from chatter_monitor.estimator import Estimate
    from chatter_monitor.model import MotorcycleParameters
    from chatter_monitor.node_config import NodeConfig
    from chatter_monitor.online import CycleResult

__all__ = [
    "WORKER_MIN_MESSAGES",
    "CycleInput",
    "CycleOutcome",
    "CycleSink",
    "CycleWorkerError",
    "InlineCycles",
    "InputCounts",
    "LevelChange",
    "WorkerCycles",
    "cycle_runner",
]

WORKER_MIN_MESSAGES = 200_000
"""Bags with fewer messages run their cycles inline: a child's start-up (about a second of
imports) would cost more than it saves (the bundled sessions hold ~20 000)."""
_BLOCK = 256  # cycles per message to the child: ~5 s of bag time at 50 Hz
_QUEUE_BLOCKS = 16  # blocks the queue holds before the reading waits for the child
_POLL_S = 1.0  # how often a waiting side checks the other is still there
_STOP_SIGNALS = {signal.SIGINT, signal.SIGTERM}


class LevelChange(NamedTuple):
    """The health level changed at this cycle."""

    t_ns: int
    before: Level | None
    """None at the first cycle"""
    after: Level
    message: str


class InputCounts(NamedTuple):
    """The inputs' message counts at a cycle (what the diagnostics report of them)."""

    received: dict[str, int]
    unreadable: dict[str, int]
    rejected: dict[str, int]
    estimator_resets: int
    estimator_out_of_order: int


class CycleInput(NamedTuple):
    """What the reading side knows at a cycle instant."""

    t_ns: int
    estimate: Estimate
    ages: dict[str, float | None]
    """role -> s since its last sample (InputDispatcher.ages)"""
    counts: InputCounts


class CycleSink(Protocol):
    """Something told about every cycle (the results-bag writer)."""

    counts: dict[str, int]
    """messages written per topic"""

    def cycle(self, inp: CycleInput, result: CycleResult, level: Level, message: str,
              changed: bool) -> None:
        """One cycle's inputs, result and level; ``changed``: the level just changed."""


class CycleOutcome(NamedTuple):
    """What the cycles of a bag produced."""

    rows: CycleTable
    level_changes: list[LevelChange]
    sink_counts: dict[str, int]
    """the sink's messages per topic ({} without a sink)"""


def _row(t_ns: int, estimate: Estimate, result: CycleResult, level: Level) -> CycleRow:
    nan = math.nan
    op = estimate.op
    op_values = [nan] * len(OP_FIELDS)
    if op is not None:
        op_values = [nan if getattr(op, f) is None else float(getattr(op, f))
                     for f in OP_FIELDS]
    modes: list[float] = [nan] * (3 * len(MODE_NAMES))
    if result.report is not None:
        modes = []
        for name in MODE_NAMES:
            m = result.report.modes.by_name(name)
            modes += [m.frequency_hz, m.damping_ratio, m.real_part]
    return CycleRow(t_ns, int(level), result.status, bool(estimate.quasistatic), *op_values,
                    *modes, result.critical_speed, result.speed_margin, result.chatter_risk,
                    result.crossing)


class _Cycles:
    """The node's cycle after the estimate: analysis, health, row, level change, sink."""

    def __init__(self, params: MotorcycleParameters, config: NodeConfig,
                 timeouts: dict[str, float], sink: CycleSink | None) -> None:
        self.analyzer = OnlineAnalyzer(params, risk_every=int(config["analysis.risk_every"]),
                                       speed_range=config.speed_range)
        self.health = HealthMonitor(config.thresholds)
        self.timeouts = timeouts
        self.sink = sink
        self.rows = CycleTable()
        self.level_changes: list[LevelChange] = []
        self._previous: Level | None = None

    def run(self, inp: CycleInput) -> None:
        result = self.analyzer.cycle(inp.estimate)
        level, message = self.health.update(result, inp.ages, self.timeouts)
        changed = level != self._previous
        if changed:
            self.level_changes.append(LevelChange(inp.t_ns, self._previous, level, message))
            self._previous = level
        self.rows.append(_row(inp.t_ns, inp.estimate, result, level))
        if self.sink is not None:
            self.sink.cycle(inp, result, level, message, changed)

    def outcome(self) -> CycleOutcome:
        return CycleOutcome(self.rows, self.level_changes,
                            dict(self.sink.counts) if self.sink is not None else {})


class InlineCycles:
    """Runs each cycle at once, in this process; use as a context manager."""

    def __init__(self, params: MotorcycleParameters, config: NodeConfig,
                 timeouts: dict[str, float],
                 sink: Callable[[], AbstractContextManager[CycleSink]] | None = None) -> None:
        self._stack = contextlib.ExitStack()
        self._args = (params, config, timeouts)
        self._sink_factory = sink
        self._cycles: _Cycles | None = None

    def __enter__(self) -> InlineCycles:
        sink = (self._stack.enter_context(self._sink_factory())
                if self._sink_factory is not None else None)
        self._cycles = _Cycles(*self._args, sink)
        return self

    def __exit__(self, *exc: object) -> None:
        self._stack.close()

    def cycle(self, inp: CycleInput) -> None:
        """Run one cycle."""
        assert self._cycles is not None, "use InlineCycles as a context manager"
        self._cycles.run(inp)

    def finish(self) -> CycleOutcome:
        """Every cycle's outcome (the sink is closed on leaving the ``with`` block)."""
        assert self._cycles is not None, "use InlineCycles as a context manager"
        return self._cycles.outcome()


class CycleWorkerError(RuntimeError):
    """The child running the cycles failed (its traceback is the message)."""


def _child(params: MotorcycleParameters, config: NodeConfig, timeouts: dict[str, float],
           sink: Callable[[], AbstractContextManager[CycleSink]] | None,
           inbox: Any, outbox: Any) -> None:
    """The child's loop: blocks of cycles until None, then the outcome (or the error)."""
    for s in _STOP_SIGNALS:
        signal.signal(s, signal.SIG_IGN)  # the reading process decides when to stop
    signal.pthread_sigmask(signal.SIG_UNBLOCK, _STOP_SIGNALS)  # blocked by the parent
    parent = os.getppid()
    try:
        with contextlib.ExitStack() as stack:
            cycles = _Cycles(params, config, timeouts,
                             stack.enter_context(sink()) if sink is not None else None)
            while True:
                try:
                    block = inbox.get(timeout=_POLL_S)
                except queue.Empty:
                    if os.getppid() != parent:
                        return  # the reading process is gone: nobody wants the outcome
                    continue
                if block is None:
                    break
                for inp in block:
                    cycles.run(inp)
        outbox.put(("done", cycles.outcome()))
    except BaseException as err:  # everything goes back to the reading process
        outbox.put(("error", f"{type(err).__name__}: {err}\n{traceback.format_exc()}"))


class WorkerCycles:
    """Runs the cycles in a child process while this one reads; use as a context manager.

    :meth:`cycle` queues a cycle (a block goes out every ``_BLOCK``); :meth:`finish` sends
    the rest, waits for the child to run them and returns the outcome; leaving the ``with``
    block without it (an error, a second signal) ends the child. CycleWorkerError if the
    child fails or dies.
    """

    def __init__(self, params: MotorcycleParameters, config: NodeConfig,
                 timeouts: dict[str, float],
                 sink: Callable[[], AbstractContextManager[CycleSink]] | None = None) -> None:
        ctx = multiprocessing.get_context("spawn")
        self._inbox = ctx.Queue(maxsize=_QUEUE_BLOCKS)
        self._outbox = ctx.Queue()
        self._process = ctx.Process(target=_child, name="chatter_analyze cycles",
                                    args=(params, config, timeouts, sink, self._inbox,
                                          self._outbox), daemon=True)
        self._block: list[CycleInput] = []
        self._finished = False

    def __enter__(self) -> WorkerCycles:
        # the child starts with the stop signals blocked, so that a Ctrl-C while it imports
        # cannot kill it before it ignores them (it unblocks them then)
        old = signal.pthread_sigmask(signal.SIG_BLOCK, _STOP_SIGNALS)
        try:
            self._process.start()
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._process.is_alive() and not self._finished:
            self._process.kill()  # it ignores SIGTERM
        self._process.join(timeout=10.0)
        self._inbox.cancel_join_thread()  # what the ended child never read is dropped
        self._inbox.close()
        self._outbox.close()

    def cycle(self, inp: CycleInput) -> None:
        """Queue one cycle."""
        self._block.append(inp)
        if len(self._block) >= _BLOCK:
            self._send(self._block)
            self._block = []

    def _send(self, item: list[CycleInput] | None) -> None:
        while True:
            try:
                self._inbox.put(item, timeout=_POLL_S)
                return
            except queue.Full:
                self._check_alive()

    def _check_alive(self) -> None:
        if not self._process.is_alive():
            raise CycleWorkerError(self._failure() or "the process running the cycles "
                                   f"ended (exit code {self._process.exitcode})")

    def _failure(self) -> str | None:
        with contextlib.suppress(queue.Empty):
            while True:
                kind, value = self._outbox.get_nowait()
                if kind == "error":
                    return str(value)
        return None

    def finish(self) -> CycleOutcome:
        """Send the last cycles, wait for the child to run them all, and their outcome."""
        if self._block:
            self._send(self._block)
            self._block = []
        self._send(None)
        while True:
            try:
                kind, value = self._outbox.get(timeout=_POLL_S)
            except queue.Empty:
                self._check_alive()
                continue
            if kind == "error":
                raise CycleWorkerError(str(value))
            self._finished = True
            return value  # type: ignore[no-any-return]


def cycle_runner(params: MotorcycleParameters, config: NodeConfig,
                 timeouts: dict[str, float],
                 sink: Callable[[], AbstractContextManager[CycleSink]] | None,
                 *, worker: bool) -> InlineCycles | WorkerCycles:
    """The runner for a bag: in a child process (``worker``) or inline."""
    cls = WorkerCycles if worker else InlineCycles
    return cls(params, config, timeouts, sink)
