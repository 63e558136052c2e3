"""Input messages -> gate -> estimator, one path for the node and the bag analysis (no ROS).

A message is taken or refused whole, so a broken sensor makes its input stale rather than
leaving one channel frozen (docs/node.md, "Subscribed topics" and "Diagnostics").
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from chatter_monitor.estimator import OperatingPointEstimator
from chatter_monitor.input_gate import GateSettings, InputGate
from chatter_monitor.node_config import InputConfig
from chatter_monitor.observed_mode import DrivelineModeEstimator
from msg_adapters import ROLE_CHANNELS, AdapterError, adapter_for, channel_samples
from msg_adapters.cdr import bulk_adapter

if TYPE_CHECKING:
    from collections.abc import Callable, Mapping, Sequence

    from numpy.typing import NDArray

    from chatter_monitor.estimator import Estimate
    from chatter_monitor.node_config import NodeConfig
    from msg_adapters import Adapter
    from msg_adapters.cdr import BulkSamples

__all__ = [
    "AGE_CHANNEL",
    "FUTURE_STAMP_TOLERANCE_S",
    "REJECTION_KINDS",
    "REJECTION_LABELS",
    "FeedResult",
    "Input",
    "InputDispatcher",
]

AGE_CHANNEL: dict[str, str] = {
    "speed": "speed", "roll": "roll", "suspension": "swingarm_angle",
    "tyre_force": "fz", "wheel_speed": "wheel_speed",
}
"""The channel whose age is the role's age."""

FUTURE_STAMP_TOLERANCE_S = 0.5
"""A header stamp this far ahead of the receive time is a clock problem (counted, said once)."""

REJECTION_LABELS = {"non_finite": "not finite", "limits": "outside the limits",
                    "rate": "changed too fast", "order": "out of order"}
"""Why a message is rejected, by kind: a non-finite value, a value outside its limits, a
change faster than its limit, a stamp the estimator refused (out of order, duplicated)."""
REJECTION_KINDS = tuple(REJECTION_LABELS)


@dataclass(frozen=True)
class Input(InputConfig):
    """One configured input with its adapter."""

    adapter: Adapter = field(repr=False)

    @classmethod
    def from_config(cls, cfg: InputConfig) -> Input:
        """Resolve the adapter of one configured input; AdapterError if there is none."""
        return cls(cfg.role, cfg.topic, cfg.type_name, float(cfg.timeout), dict(cfg.options),
                   adapter_for(cfg.role, cfg.type_name))


class FeedResult(NamedTuple):
    """What one message did."""

    role: str
    stamp_ns: int | None
    """the time its samples were stamped with; None when it could not be read"""
    samples: tuple[tuple[str, float], ...]
    """(channel, value) pairs the message gave; none when the limits rejected it"""
    accepted: bool
    """every sample was taken by the estimator"""
    error: str | None = None
    """why the message could not be read, None if it could"""
    note: str | None = None
    """something to log once, e.g. that this input has no header stamps"""
    reset: bool = False
    """the estimator restarted on this message: time jumped back"""


class InputDispatcher:
    """Feeds input messages, by role or topic, through their adapters to the estimator.

    Its counters per role are the diagnostics' ``<role> input ...`` keys (docs/node.md).
    """

    def __init__(self, config: NodeConfig,
                 estimator: OperatingPointEstimator | None = None) -> None:
        self.config = config
        self.estimator = estimator or OperatingPointEstimator(config.estimator)
        self.inputs: tuple[Input, ...] = tuple(Input.from_config(c) for c in config.inputs)
        self._by_key: dict[str, Input] = {}
        for inp in self.inputs:
            self._by_key[inp.role] = inp
            self._by_key.setdefault(inp.topic, inp)
        zero = dict.fromkeys((i.role for i in self.inputs), 0)
        self.received = dict(zero)
        self.unreadable = dict(zero)
        self.rejected = dict(zero)
        self.receive_time_stamped = dict(zero)
        self.future_stamped = dict(zero)
        self.refused_run = dict(zero)
        self.implausible_run = dict(zero)
        self.outliers = dict(zero)
        # role -> the batch takes_columns judged, and per channel what to feed and which
        # samples the gate replaced
        self._judged: dict[str, tuple[BulkSamples, dict[str, tuple[NDArray, NDArray]]]] = {}
        self.rejected_by = {role: dict.fromkeys(REJECTION_KINDS, 0) for role in zero}
        self.last_problem = dict.fromkeys(zero, "")
        self.last_implausible = dict.fromkeys(zero, "")  # why its last bad value was refused
        self.received_ns: dict[str, int] = {}  # role -> receive time of its last one taken
        self._lag_s: dict[str, float] = {}  # receive time minus stamp of the last one taken
        self._decoders = {i.role: bulk_adapter(i.role, i.type_name, i.options)
                          for i in self.inputs}
        gate = config.gate  # a channel's past is forgotten across a gap making it stale
        self.gate = InputGate(GateSettings(gate.limits, gate.window, gate.threshold, {
            channel: i.timeout for i in self.inputs for channel in ROLE_CHANNELS[i.role]}))
        self.faulty_after = int(config["limits.faulty_after"])
        self._gate_resets = self.estimator.resets  # the estimator's restarts the gate followed
        # the observed driveline mode, fed the samples the estimator takes, restarted with it
        self.mode_estimator = DrivelineModeEstimator(getattr(config, "observed_mode", None))
        self._mode_channels = frozenset(self.mode_estimator.settings.channels)
        self._mode_resets = self.estimator.resets
        self._mode_runs: dict[str, list[tuple[str, NDArray, NDArray]]] = {}
        """role -> the mode estimator's samples of a batch fed with ``observe`` off"""
        # with no wheel_speed input, the wheel spin the suspension's JointState carries feeds
        # the mode estimator alone (the operating point's inputs stay as configured)
        self.carried_wheel: tuple[Adapter, dict[str, Any]] | None = None
        self._carried_decoder = None
        susp = self._by_key.get("suspension")
        if "wheel_speed" not in self._by_key and susp is not None \
                and "wheel_speed" in self._mode_channels:
            options = {"joint": config["inputs.wheel_speed.joint"]}
            try:
                self.carried_wheel = (adapter_for("wheel_speed", susp.type_name), options)
            except AdapterError:
                self.carried_wheel = None
            else:
                self._carried_decoder = bulk_adapter("wheel_speed", susp.type_name, options)

    def input(self, key: str) -> Input:
        """The input of a role or topic name; KeyError if none is configured."""
        try:
            return self._by_key[key]
        except KeyError:
            raise KeyError(f"no input configured for '{key}'") from None

    def feed(self, key: str, msg: Any, receive_ns: int) -> FeedResult:
        """Read one message of the input ``key`` (role, or topic); never raises for a bad one."""
        inp = self.input(key)
        try:
            stamp, value = inp.adapter(msg, inp.options)
            samples = channel_samples(inp.role, value)
        except (AdapterError, ArithmeticError, AttributeError, TypeError, ValueError,
                IndexError) as err:
            return self._unreadable(inp, err)
        carried: tuple[tuple[str, float], ...] = ()
        if inp.role == "suspension" and self.carried_wheel is not None:
            adapter, options = self.carried_wheel
            try:
                carried = (("wheel_speed", float(adapter(msg, options)[1])),)
            except (AdapterError, ArithmeticError, AttributeError, TypeError, ValueError,
                    IndexError):
                carried = ()  # a JointState without the wheel: the swingarm still counts
        return self.feed_samples(inp, stamp, samples, receive_ns, carried)

    def feed_raw(self, key: str, raw: bytes, receive_ns: int,
                 deserialise: Callable[[bytes], Any]) -> FeedResult:
        """:meth:`feed` for one serialised (CDR) message (fixed layouts read from the bytes)."""
        inp = self.input(key)
        decoder = self._decoders.get(inp.role)
        decoded = None
        if decoder is not None and isinstance(raw, bytes):
            decoded = decoder.decode_one(raw)
        carried: tuple[tuple[str, float], ...] = ()
        if decoded is not None and inp.role == "suspension" \
                and self._carried_decoder is not None:
            wheel = self._carried_decoder.decode_one(raw)
            if wheel is None:
                decoded = None  # the wheel not where the fixed layout has it: read it whole
            else:
                carried = wheel[1]
        if decoded is None:
            try:
                msg = deserialise(raw)
            except Exception as err:  # whatever the deserialiser raises on bad bytes
                return self._unreadable(inp, err)
            return self.feed(key, msg, receive_ns)
        return self.feed_samples(inp, decoded[0], decoded[1], receive_ns, carried)

    def _unreadable(self, inp: Input, err: Exception) -> FeedResult:
        self.received[inp.role] += 1
        self.unreadable[inp.role] += 1
        error = f"{inp.topic}: {err}"
        self._refused(inp.role, f"unreadable: {error}")
        return FeedResult(inp.role, None, (), False, error=error)

    def feed_samples(self, inp: Input, stamp: int | None,
                     samples: tuple[tuple[str, float], ...], receive_ns: int,
                     carried: tuple[tuple[str, float], ...] = ()) -> FeedResult:
        """What :meth:`feed` does after the adapter: one message's header stamp and samples.

        ``carried``: samples for the mode estimator alone, taken with the message (the wheel
        speed in the suspension's message, :attr:`carried_wheel`).
        """
        role = inp.role
        self.received[role] += 1
        note = None
        if stamp is None:
            if self.receive_time_stamped[role] == 0:
                note = (f"{inp.topic} ({role}) has no header stamp: stamping it with the "
                        "receive time")
            self.receive_time_stamped[role] += 1
            stamp = receive_ns
        elif receive_ns > 0 and (stamp - receive_ns) * 1e-9 > FUTURE_STAMP_TOLERANCE_S:
            ahead = (stamp - receive_ns) * 1e-9
            self.future_stamped[role] += 1
            self.last_problem[role] = (f"stamped {ahead:.3f} s ahead of the receive time (a "
                                       "clock problem?): its age counts from the receive time")
            if self.future_stamped[role] == 1:
                note = f"{inp.topic} ({role}) is {self.last_problem[role]}"
        for channel, x in samples:
            if not math.isfinite(x):
                self._reject(role, "non_finite", f"{channel} = {x!r} is not a finite number")
                return FeedResult(role, stamp, samples, False, note=note)
        self._follow_restarts()
        verdict = self.gate.judge(stamp, samples)
        if verdict.kind is not None:
            self._reject(role, verdict.kind, str(verdict.reason))
            self.implausible_run[role] += 1
            return FeedResult(role, stamp, (), False, note=note)
        resets = self.estimator.resets
        accepted = True
        for channel, x in verdict.samples:
            if not self.estimator.update(channel, stamp, x):
                accepted = False
                continue
            self._follow_mode_restarts()
            if channel in self._mode_channels:
                self.mode_estimator.add_sample(channel, stamp, x)
        if accepted:
            self._follow_restarts()
            for channel, x in carried:
                if channel in self._mode_channels:
                    self.mode_estimator.add_sample(channel, stamp, x)
            self.gate.take(stamp, samples)
            self._taken(role, receive_ns, stamp, len(verdict.outliers), verdict.outliers)
        else:
            self._reject(role, "order", self.estimator.last_rejection)
        return FeedResult(role, stamp, samples, accepted, note=note,
                          reset=self.estimator.resets != resets)

    def _reject(self, role: str, kind: str, why: str) -> None:
        self.rejected[role] += 1
        self.rejected_by[role][kind] += 1
        if kind != "order":
            self.last_implausible[role] = why
        self._refused(role, why)

    def _follow_restarts(self) -> None:
        """The estimator restarted (time went back): the gate forgets the past too."""
        if self.estimator.resets != self._gate_resets:
            self._gate_resets = self.estimator.resets
            self.gate.reset()
        self._follow_mode_restarts()

    def _follow_mode_restarts(self) -> None:
        """The estimator restarted: so does the mode estimator (its window's past is gone)."""
        if self.estimator.resets != self._mode_resets:
            self._mode_resets = self.estimator.resets
            self.mode_estimator.reset()

    def takes_columns(self, inp: Input, bulk: BulkSamples, receive_ns: NDArray) -> bool:
        """Whether :meth:`feed_samples` would take each message of this batch of ``inp``.

        Then :meth:`feed_columns` feeds them at once with the same outcome.
        """
        self._follow_restarts()
        self._judged.pop(inp.role, None)
        if self.implausible_run[inp.role]:
            return False  # a cycle in the batch, before its first message, may see it faulty
        stamps = bulk.stamps
        ahead = (stamps - receive_ns) * 1e-9 > FUTURE_STAMP_TOLERANCE_S
        if not (stamps > 0).all() or (ahead & (receive_ns > 0)).any():
            return False
        judged = {}
        for c, v in bulk.columns.items():
            verdict = self.gate.judge_run(c, stamps, v)
            if verdict is None or not self.estimator.takes_run(c, stamps, verdict[0]):
                return False
            judged[c] = verdict
        self._judged[inp.role] = (bulk, judged)  # for feed_columns
        return True

    def feed_columns(self, inp: Input, bulk: BulkSamples, receive_ns: NDArray,
                     carried: Mapping[str, NDArray] | None = None, *, observe: bool = True
                     ) -> dict[str, tuple[NDArray, NDArray]]:
        """:meth:`feed_samples` for a batch :meth:`takes_columns` takes: per channel value, rate.

        ``carried``: channel -> a value per message for the mode estimator alone.
        ``observe`` off: the mode estimator's samples are kept for :meth:`observed_runs`
        instead (the bag analysis feeds them up to each cycle instant, as the node has them).
        """
        role = inp.role
        judged_for, judged = self._judged.pop(role)
        assert judged_for is bulk, "feed_columns without takes_columns on the same batch"
        traces = {c: self.estimator.update_run(c, bulk.stamps, judged[c][0])
                  for c in bulk.columns}
        runs = [(c, bulk.stamps, judged[c][0]) for c in bulk.columns]
        runs += [(c, bulk.stamps, v) for c, v in (carried or {}).items()]
        runs = [run for run in runs if run[0] in self._mode_channels]
        if observe:
            for run in runs:
                self.mode_estimator.add_run(*run)
        else:
            self._mode_runs[role] = runs
        for c, v in bulk.columns.items():
            self.gate.take_run(c, bulk.stamps, v)
        replaced = [(c, r) for c, (_, r) in judged.items() if r.any()]
        last = max((int(np.flatnonzero(r)[-1]) for _, r in replaced), default=0)
        self.received[role] += bulk.stamps.size
        self._taken(role, int(receive_ns[-1]), int(bulk.stamps[-1]),
                    sum(int(r.sum()) for _, r in replaced),
                    [c for c, r in replaced if r[last]])  # the last such message's channels
        return traces

    def observed_runs(self, inp: Input) -> list[tuple[str, NDArray, NDArray]]:
        """(channel, stamps, values) for the mode estimator that :meth:`feed_columns` kept."""
        return self._mode_runs.pop(inp.role, [])

    def _taken(self, role: str, receive_ns: int, stamp: int, outliers: int,
               replaced: Sequence[str]) -> None:
        """The estimator took a message (the last of a batch) with ``outliers`` replaced."""
        self.refused_run[role] = self.implausible_run[role] = 0
        self.received_ns[role] = receive_ns
        self._lag_s[role] = (receive_ns - stamp) * 1e-9
        if outliers:
            self.outliers[role] += outliers
            self.last_problem[role] = (f"{', '.join(replaced)} far from the recent samples: "
                                       "replaced by their median")

    def keep_state_of(self, other: InputDispatcher) -> None:
        """Carry ``other``'s counters and per-input state over (the same inputs, re-set)."""
        for name in ("received", "unreadable", "rejected", "receive_time_stamped",
                     "future_stamped", "refused_run", "implausible_run", "outliers",
                     "last_problem", "last_implausible", "received_ns", "_lag_s"):
            setattr(self, name, dict(getattr(other, name)))
        self.rejected_by = {role: dict(kinds) for role, kinds in other.rejected_by.items()}
        self.gate.keep_state_of(other.gate)
        self._gate_resets = other._gate_resets
        if other.mode_estimator.settings == self.mode_estimator.settings:
            self.mode_estimator = other.mode_estimator  # the window goes on
        self._mode_resets = other._mode_resets

    def _refused(self, role: str, why: str) -> None:
        self.refused_run[role] += 1
        self.last_problem[role] = why

    def problem(self, role: str, timeout: float | None = None) -> str:
        """What is wrong with the input of ``role`` now ('' nothing known): refusals, or lag."""
        run = self.refused_run[role]
        if run:
            return (f"its last {run} message{'s' if run > 1 else ''} refused: "
                    f"{self.last_problem[role]}")
        lag = self._lag_s.get(role)
        if timeout is not None and lag is not None and lag > timeout:
            return f"its messages arrive stamped {lag:.3f} s old (a clock problem?)"
        return ""

    def faulty(self, role: str) -> str:
        """Why the input of ``role`` is faulty ('' it is not): ``limits.faulty_after`` refusals."""
        run = self.implausible_run[role]
        if run < self.faulty_after:
            return ""
        return f"its last {run} messages implausible: {self.last_implausible[role]}"

    def faults(self) -> dict[str, str] | None:
        """Role -> :meth:`faulty` of each faulty input; None when none is."""
        out = {i.role: why for i in self.inputs if (why := self.faulty(i.role))}
        return out or None

    def timeouts(self) -> dict[str, float]:
        """Role -> timeout (s), for every configured input."""
        return {i.role: i.timeout for i in self.inputs}

    def ages(self, estimate: Estimate, received_ns: Mapping[str, int] | None = None
             ) -> dict[str, float | None]:
        """Role -> seconds since its last sample (None: never), at least since it arrived."""
        now = estimate.now_ns
        arrived = self.received_ns if received_ns is None else received_ns
        out: dict[str, float | None] = {}
        for i in self.inputs:
            age = estimate.ages.get(AGE_CHANNEL[i.role])
            got = arrived.get(i.role)
            if age is not None and now is not None and got is not None:
                age = max(age, (now - got) * 1e-9)
            out[i.role] = age
        return out
