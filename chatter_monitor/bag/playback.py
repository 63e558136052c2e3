"""What a replay publishes and when: topic selection, remapping, the clock, pacing.

The ROS-free half of ``chatter_replay`` (:mod:`chatter_monitor.cli.replay` publishes):
:func:`select_topics` picks the bag's topics to publish (``--topics``) under their
remapped names (``--remap OLD:=NEW``); :func:`playback_events` turns the bag's messages
(from ``--start`` for ``--duration``) into a stream of /clock ticks and messages in bag
time, a tick before each message whose log time is at least one clock period after the
last tick, so the clock a subscriber sees has reached each message's time when the message
arrives; :class:`Pacer` maps bag time to wall time at ``--rate``; :func:`unplayed` says
what a damaged bag held that could not be played.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, NamedTuple

from chatter_monitor.bag.errors import BagInputError

if TYPE_CHECKING:
    from collections.abc import Iterator, Mapping, Sequence

    from chatter_monitor.bag.reader import BagInfo, BagReader, LostSpan

__all__ = [
    "CLOCK_TOPIC",
    "Event",
    "Pacer",
    "ReplayOptions",
    "parse_remap",
    "playback_events",
    "select_topics",
    "unplayed",
]

CLOCK_TOPIC = "/clock"


@dataclass(frozen=True)
class ReplayOptions:
    """The replay's options (the command line's)."""

    rate: float = 1.0
    """bag seconds per wall second"""
    loop: bool = False
    start_s: float = 0.0
    """offset into the bag (s) where playing starts"""
    duration_s: float | None = None
    """bag seconds to play from the start offset (None: to the end)"""
    topics: tuple[str, ...] = ()
    """topics to publish (empty: all)"""
    remaps: Mapping[str, str] = field(default_factory=dict)
    """bag topic -> published topic"""
    clock_hz: float = 1000.0
    """most /clock messages per second of bag time; 0: no /clock"""


class Event(NamedTuple):
    """A /clock tick (``topic`` is CLOCK_TOPIC, ``raw`` empty) or a message to publish."""

    bag_ns: int
    topic: str
    """the bag's topic (publish it under ``select_topics``' name)"""
    raw: bytes


def parse_remap(text: str) -> tuple[str, str]:
    """``OLD:=NEW`` -> (OLD, NEW), both absolute names; ValueError if malformed.

    >>> parse_remap("/vehicle/imu:=/imu/data")
    ('/vehicle/imu', '/imu/data')
    """
    old, sep, new = text.partition(":=")
    if not sep or not old.strip() or not new.strip():
        raise ValueError(f"remapping '{text}' is not OLD:=NEW")
    old, new = old.strip(), new.strip()
    return ("/" + old.lstrip("/"), "/" + new.lstrip("/"))


def select_topics(info: BagInfo, topics: Sequence[str],
                  remaps: Mapping[str, str]) -> dict[str, tuple[str, str]]:
    """Bag topic -> (published topic, message type) for the topics to play.

    BagInputError naming the topic if ``topics`` or ``remaps`` names one the bag lacks.
    """
    unknown = [t for t in (*topics, *remaps) if t not in info.topics]
    if unknown:
        raise BagInputError(f"{info.path}: no topic {', '.join(sorted(set(unknown)))} in the "
                            f"bag (it has: {', '.join(sorted(info.topics))})")
    chosen = topics or tuple(info.topics)
    out = {t: (remaps.get(t, t), info.topics[t].msgtype) for t in chosen}
    if CLOCK_TOPIC in {dest for dest, _ in out.values()}:
        raise BagInputError(f"{info.path}: the bag's own {CLOCK_TOPIC} would clash with the "
                            "replay's; leave it out with --topics or remap it")
    return out


def playback_events(bag: BagReader, options: ReplayOptions,
                    topics: Sequence[str]) -> Iterator[Event]:
    """One pass over the bag: clock ticks and messages, in bag time order."""
    info = bag.info
    start = info.start_ns + round(options.start_s * 1e9)
    stop = None if options.duration_s is None else start + round(options.duration_s * 1e9)
    period = 0 if options.clock_hz <= 0 else round(1e9 / options.clock_hz)
    last_tick: int | None = None
    if period:
        yield Event(start, CLOCK_TOPIC, b"")
        last_tick = start
    for m in bag.messages(set(topics), start_ns=start):
        if stop is not None and m.log_time_ns > stop:
            break
        if period and (last_tick is None or m.log_time_ns - last_tick >= period):
            yield Event(m.log_time_ns, CLOCK_TOPIC, b"")
            last_tick = m.log_time_ns
        yield Event(m.log_time_ns, m.topic, m.raw)


class Pacer:
    """Bag time <-> wall time at a rate, from an anchor (monotonic clock)."""

    def __init__(self, bag_start_ns: int, rate: float) -> None:
        """Bag time ``bag_start_ns`` is now; ``rate`` (> 0) bag seconds a wall second."""
        self.bag_start_ns = bag_start_ns
        self.rate = rate
        self.wall_start = time.monotonic()

    def wall_at(self, bag_ns: int) -> float:
        """When (monotonic s) bag time ``bag_ns`` is due."""
        return self.wall_start + (bag_ns - self.bag_start_ns) * 1e-9 / self.rate

    def bag_at(self, wall: float) -> int:
        """The bag time (ns) at monotonic time ``wall``."""
        return self.bag_start_ns + round((wall - self.wall_start) * self.rate * 1e9)


def _s(info: BagInfo, t_ns: int | None) -> str:
    return "end" if t_ns is None else f"{(t_ns - info.start_ns) * 1e-9:.3f} s"


def unplayed(info: BagInfo, lost: Sequence[LostSpan], played: Mapping[str, int],
             whole: bool) -> list[str]:
    """What the bag holds that could not be played, one line each.

    ``lost``: what the reader could not read; ``played``: messages sent per topic;
    ``whole``: the whole bag was played once (no --start, --duration or --topics), so
    that what the index lists and was not played can be counted per topic.
    """
    lines = []
    for span in lost:
        when = f"logged {_s(info, span.start_ns)}-{_s(info, span.end_ns)}"
        if span.per_topic is not None:
            n = sum(t.count for t in span.per_topic.values())
            per = ", ".join(f"{k} {v.count}" for k, v in span.per_topic.items())
            lines.append(f"not played: {span.reason}; {when}: {n} messages ({per})")
        else:
            lines.append(f"not played: {span.reason}; {when}")
    if whole and lost and not all(s.per_topic is not None for s in lost):
        short = {t: ti.listed - played.get(t, 0) for t, ti in info.topics.items()
                 if ti.listed is not None and played.get(t, 0) < ti.listed}
        if short:
            lines.append("not played, of what the index lists (" + info.index + "): "
                         + ", ".join(f"{t} {n}" for t, n in short.items()))
        elif info.index == "none":
            lines.append("how many messages were lost is not known: no index survives")
    return lines
