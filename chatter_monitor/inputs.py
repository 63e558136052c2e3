"""Per-message input dispatch, shared by the live node and the offline bag analysis.

One place turns an input message into estimator samples: the node's parameter file names
each input's topic, message type and adapter options (:mod:`chatter_monitor.node_config`);
:class:`InputDispatcher` picks the adapter (:func:`msg_adapters.adapter_for`), calls it,
splits its value into the estimator's channels and feeds them, stamped with the header
stamp or, when the message has none, with the receive time the caller gives (the node: its
clock; a bag: the log time). The node's subscription callbacks and the bag pipeline both
call :meth:`InputDispatcher.feed`, so live and offline cannot treat a message differently.

It also says how old each input is (:meth:`InputDispatcher.ages`, keyed by role, the keys
of :meth:`InputDispatcher.timeouts`) for :class:`chatter_monitor.health.HealthMonitor`.
No ROS here: messages are read by attribute access only.

>>> from chatter_monitor.node_config import load_node_config
>>> dispatcher = InputDispatcher(load_node_config())
>>> sorted(dispatcher.timeouts())
['roll', 'speed', 'suspension', 'tyre_force']
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, NamedTuple

from chatter_monitor.estimator import OperatingPointEstimator
from msg_adapters import AdapterError, RollSample, adapter_for

if TYPE_CHECKING:
    from collections.abc import Mapping

    from chatter_monitor.estimator import Estimate
    from chatter_monitor.node_config import InputConfig, NodeConfig
    from msg_adapters import Adapter

__all__ = [
    "AGE_CHANNEL",
    "ROLE_CHANNELS",
    "FeedResult",
    "Input",
    "InputDispatcher",
    "channel_samples",
]

ROLE_CHANNELS: dict[str, tuple[str, ...]] = {
    "speed": ("speed",),
    "roll": ("roll", "yaw_rate"),
    "suspension": ("swingarm_angle",),
    "tyre_force": ("fx", "fy", "fz"),
    "wheel_speed": ("wheel_speed",),
}
"""Estimator channels each input role feeds (roll feeds yaw_rate only when it has one)."""

AGE_CHANNEL: dict[str, str] = {
    "speed": "speed", "roll": "roll", "suspension": "swingarm_angle",
    "tyre_force": "fz", "wheel_speed": "wheel_speed",
}
"""The channel whose age is the role's age."""


def channel_samples(role: str, value: Any) -> tuple[tuple[str, float], ...]:
    """An adapter's value as (channel, value) pairs.

    >>> channel_samples("tyre_force", (-42.0, 55.1, -113.0))
    (('fx', -42.0), ('fy', 55.1), ('fz', -113.0))
    >>> channel_samples("roll", RollSample(0.3, None))
    (('roll', 0.3),)
    """
    if role == "roll":
        if not isinstance(value, RollSample):
            raise AdapterError(f"roll adapter gave {type(value).__name__}, not a RollSample")
        if value.yaw_rate is None:
            return (("roll", float(value.roll)),)
        return (("roll", float(value.roll)), ("yaw_rate", float(value.yaw_rate)))
    if role == "tyre_force":
        fx, fy, fz = value
        return (("fx", float(fx)), ("fy", float(fy)), ("fz", float(fz)))
    return ((ROLE_CHANNELS[role][0], float(value)),)


@dataclass(frozen=True)
class Input:
    """One configured input with its adapter."""

    role: str
    topic: str
    type_name: str
    timeout: float
    """s: older than this, the input is stale"""
    options: Mapping[str, Any]
    """adapter options (joint, offset, sign)"""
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
    """(channel, value) pairs the message gave"""
    accepted: bool
    """every sample was taken by the estimator (False: unreadable, non-finite, out of order)"""
    error: str | None = None
    """why the message could not be read (adapter error), None if it could"""
    note: str | None = None
    """something to log once, e.g. that this input has no header stamps"""
    reset: bool = False
    """the estimator restarted on this message: time jumped back (a looping replay)"""


class InputDispatcher:
    """Feeds input messages, by role or topic, through their adapters to the estimator.

    Parameters
    ----------
    config
        the node's parameters (:func:`chatter_monitor.node_config.load_node_config`).
    estimator
        the estimator to feed; default: a new one with ``config.estimator`` settings.

    Counters per role: ``received`` (messages fed), ``unreadable`` (adapter errors),
    ``rejected`` (samples the estimator refused) and ``receive_time_stamped`` (messages
    without a header stamp, stamped with the receive time).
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

    def input(self, key: str) -> Input:
        """The input of a role or topic name; KeyError if none is configured."""
        try:
            return self._by_key[key]
        except KeyError:
            raise KeyError(f"no input configured for '{key}'") from None

    def inputs_on(self, topic: str) -> tuple[Input, ...]:
        """Every input read from ``topic`` (one topic may feed several roles)."""
        return tuple(i for i in self.inputs if i.topic == topic)

    @property
    def topics(self) -> tuple[str, ...]:
        """The subscribed topics, in role order, each once."""
        return tuple(dict.fromkeys(i.topic for i in self.inputs))

    def feed(self, key: str, msg: Any, receive_ns: int) -> FeedResult:
        """Read one message of the input ``key`` (role, or topic) and feed the estimator.

        ``receive_ns`` stamps the samples when the message has no header stamp. Never raises
        for a bad message: an unreadable one gives a result with ``error`` set.
        """
        inp = self.input(key)
        role = inp.role
        self.received[role] += 1
        try:
            stamp, value = inp.adapter(msg, inp.options)
            samples = channel_samples(role, value)
        except (AdapterError, AttributeError, TypeError, ValueError, IndexError) as err:
            self.unreadable[role] += 1
            return FeedResult(role, None, (), False, error=f"{inp.topic}: {err}")
        note = None
        if stamp is None:
            if self.receive_time_stamped[role] == 0:
                note = (f"{inp.topic} ({role}) has no header stamp: stamping it with the "
                        "receive time")
            self.receive_time_stamped[role] += 1
            stamp = receive_ns
        resets = self.estimator.resets
        accepted = True
        for channel, x in samples:
            if not self.estimator.update(channel, stamp, x):
                accepted = False
        if not accepted:
            self.rejected[role] += 1
        return FeedResult(role, stamp, samples, accepted, note=note,
                          reset=self.estimator.resets != resets)

    def timeouts(self) -> dict[str, float]:
        """Role -> timeout (s), for every configured input."""
        return {i.role: i.timeout for i in self.inputs}

    def ages(self, estimate: Estimate) -> dict[str, float | None]:
        """Role -> seconds since its last sample (None: never), from an estimate's ages."""
        return {i.role: estimate.ages.get(AGE_CHANNEL[i.role]) for i in self.inputs}
