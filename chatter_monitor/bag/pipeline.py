"""The offline analysis: the node's inputs, estimator, cycle and health, run on a bag.

What ``chatter_monitor_node`` runs, in bag time, as docs/offline_analysis.md says: messages in
log-time order through :class:`chatter_monitor.inputs.InputDispatcher`, the estimate at each
cycle instant before the messages logged at it or later, the rest of the cycle in
:mod:`chatter_monitor.bag.cycle_runner`. A block of the bag (a chunk,
:meth:`BagReader.chunks`, else a few thousand messages) is decoded in bulk
(:mod:`msg_adapters.cdr`) and, where each message is provably taken whole, fed as one batch
per input (:meth:`InputDispatcher.feed_columns`); otherwise one by one, as the node takes them.

A damaged or partial bag is analysed as far as it can be read, and accounted for per topic
(:class:`TopicAccount`: analysed plus skipped is what the index lists) and per skipped
stretch (:class:`Skipped`); ``problems`` says in words what keeps the run from ``complete``.
"""

from __future__ import annotations

import contextlib
import time
from array import array
from dataclasses import dataclass, field, replace
from itertools import islice
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import yaml

from chatter_monitor.bag.chunk_reader import ChunkReadError, Messages
from chatter_monitor.bag.cycle_runner import (
    BlockCycles,
    CycleInput,
    CycleSink,
    InputCounts,
    LevelChange,
)
from chatter_monitor.bag.cycles import CYCLE_FIELDS, OP_FIELDS, CycleRow, CycleTable, FileColumn
from chatter_monitor.bag.errors import BagInputError, IncompleteBagError
from chatter_monitor.bag.heap import return_freed_memory
from chatter_monitor.bag.reader import BagReader
from chatter_monitor.config_paths import reference_parameters_path
from chatter_monitor.estimator import REQUIRED_CHANNELS
from chatter_monitor.inputs import AGE_CHANNEL, InputDispatcher
from chatter_monitor.model import ModelError, load_parameters
from chatter_monitor.node_config import load_node_config
from msg_adapters import AdapterError, adapter_for, normalise_type_name
from msg_adapters.cdr import BulkAdapter, BulkSamples, bulk_adapter, float64_multiarray_rows

if TYPE_CHECKING:
    from collections.abc import Callable, Iterable, Iterator
    from contextlib import AbstractContextManager

    from numpy.typing import NDArray

    from chatter_monitor.bag.reader import BagInfo, BagMessage, LostSpan
    from chatter_monitor.inputs import Input
    from chatter_monitor.model import MotorcycleParameters
    from chatter_monitor.node_config import NodeConfig
    from chatter_monitor.observed_mode import DrivelineModeEstimator

__all__ = [
    "CYCLE_FIELDS",
    "GROUND_TRUTH_TOPIC",
    "KNOWN_TOPICS",
    "OP_FIELDS",
    "SETUP_CUSTOM_DATA_KEY",
    "SETUP_TOPIC",
    "AnalysisSettings",
    "CycleRow",
    "CycleSink",
    "GroundTruth",
    "LevelChange",
    "ParameterChoice",
    "SessionRun",
    "Signal",
    "Skipped",
    "TopicAccount",
    "read_setup",
    "run_session",
]

SETUP_TOPIC = "/session/setup"
"""std_msgs/String: the simulated (or ridden) setup as YAML."""
GROUND_TRUTH_TOPIC = "/ground_truth/operating_point"
"""std_msgs/Float64MultiArray; layout.dim[0].label lists the fields, comma-separated."""

KNOWN_TOPICS = frozenset({"/ground_truth/joint_states", "/rosout", "/parameter_events",
                          "/clock", "/tf", "/tf_static", "/diagnostics"})
"""Topics the analysis knows and does not use (not 'unknown'): chatter_simulate's true
state, ROS's own, and the node's outputs (also any topic under ``/chatter_monitor/``)."""
_KNOWN_PREFIXES = ("/chatter_monitor/",)
_TYPES = {SETUP_TOPIC: "std_msgs/msg/String",
          GROUND_TRUTH_TOPIC: "std_msgs/msg/Float64MultiArray"}


class Signal:
    """A raw input signal, as sampled (for the observed-chatter detector).

    A long session's signals are the largest thing its analysis reads (a 30-minute one's
    three, 41 MB) and the detector reads them one at a time, after the bag: they are kept in
    :class:`FileColumn`, and read back when looked at.
    """

    def __init__(self, unit: str) -> None:
        self.unit = unit
        self._t, self._x = FileColumn("q"), FileColumn("d")

    @property
    def size(self) -> int:
        """Samples."""
        return len(self._t)

    def add(self, t_ns: int, value: float) -> None:
        """One sample: its time (ns) and value."""
        self._t.append(t_ns)
        self._x.append(value)

    def extend(self, t_ns: NDArray, values: NDArray) -> None:
        """Samples in bulk: their times (ns) and values."""
        self._t.extend(t_ns)
        self._x.extend(values)

    @property
    def t_ns(self) -> NDArray:
        """Every sample's time (ns, int64)."""
        return self._t.read()

    @property
    def values(self) -> NDArray:
        """Every sample's value."""
        return self._x.read()

    def times_s(self, t0_ns: int, piece: int = 1 << 16) -> NDArray:
        """Every sample's time in s since ``t0_ns``, read a piece at a time (no int64 copy)."""
        out = np.empty(self.size)
        for i in range(0, self.size, piece):
            t_ns = self._t.read(i, i + piece)
            out[i:i + t_ns.size] = (t_ns - t0_ns) * 1e-9
        return out


class GroundTruth(NamedTuple):
    """The bag's true operating point: labels and one row per message."""

    t_ns: NDArray
    labels: tuple[str, ...]
    values: NDArray
    """shape (n, len(labels))"""


class TopicAccount(NamedTuple):
    """One topic's messages: listed by the index, read, analysed, and skipped by why.

    Where the index survives, ``analysed + lost + undecodable + not_analysed + not_read ==
    listed``; without one, ``listed`` and ``lost`` are None and ``read == analysed +
    undecodable + not_analysed``.
    """

    topic: str
    msgtype: str
    use: str
    """what the analysis does with it: ``input <role>``, ``setup``, ``ground truth``,
    ``known, not analysed``, ``unknown, not analysed``, ``wrong type for input <role>``"""
    listed: int | None
    in_metadata: int | None
    read: int
    analysed: int
    lost: int | None
    """listed but not readable (damaged or cut-off storage); None: not known (no index)"""
    undecodable: int
    not_analysed: int
    """read, of a topic the analysis does not use"""
    not_read: int
    """not read because the run was interrupted"""
    first_ns: int | None
    last_ns: int | None
    """log times of the first and last message read"""

    @property
    def skipped(self) -> int:
        """Messages not analysed (lost counted where known)."""
        return (self.lost or 0) + self.undecodable + self.not_analysed + self.not_read


class Skipped(NamedTuple):
    """Messages of one topic the analysis skipped, why, and when they were logged."""

    topic: str
    msgtype: str
    reason: str
    count: int | None
    """None: not known (no index survives)"""
    start_ns: int | None
    end_ns: int | None
    """the log-time range they lie in; None where not known"""


SETUP_CUSTOM_DATA_KEY = "chatter_monitor.setup"
"""The rosbag2 metadata custom_data key chatter_simulate records the setup under (YAML)."""


class ParameterChoice(NamedTuple):
    """The motorcycle parameters a bag is analysed with, and where they came from."""

    params: MotorcycleParameters
    source: str
    """'--params', 'bag setup', 'node parameter file' or 'reference'"""
    file: str
    changes: dict[str, float]
    """changes applied on top of the file (a bag setup's)"""


def _load_params(path: str | Path, where: str) -> MotorcycleParameters:
    try:
        return load_parameters(path)
    except (ModelError, OSError) as err:
        raise BagInputError(f"{where}: {err}") from err


@dataclass(frozen=True)
class AnalysisSettings:
    """What the analysis runs with: the node's parameters, and which motorcycle's.

    The motorcycle parameters, first found: ``params_path`` (``--params``); the bag's
    setup (``parameters: {file, changes}`` in its /session/setup or metadata, as
    chatter_simulate records it) unless ``use_setup`` is off; the node parameter file's
    ``motorcycle_params``; the bundled reference set. ``changes`` (``--change``) are applied
    on top of the set chosen, after the setup's own.
    """

    config: NodeConfig
    config_path: str
    params_path: str | None = None
    use_setup: bool = True
    changes: dict[str, float] = field(default_factory=dict)

    @classmethod
    def load(cls, config_path: str | Path | None = None,
             params_path: str | Path | None = None, *,
             use_setup: bool = True,
             changes: dict[str, float] | None = None) -> AnalysisSettings:
        """Read the node's parameter file and check the motorcycle file if one is given.

        BagInputError naming the file if either cannot be used, or naming the change that
        makes the motorcycle file (``--params``, else the node's or the reference set)
        invalid.
        """
        try:
            config = load_node_config(config_path)
        except ValueError as err:
            raise BagInputError(str(err)) from err
        from chatter_monitor.config_paths import config_file

        cfg_name = str(config_path) if config_path else str(config_file("chatter_monitor.yaml"))
        if params_path is not None:
            _load_params(params_path, str(params_path))
        if config["motorcycle_params"]:
            _load_params(config["motorcycle_params"], f"{cfg_name}: motorcycle_params")
        settings = cls(config, cfg_name, None if params_path is None else str(params_path),
                       use_setup, dict(changes or {}))
        if settings.changes:  # checked once before any bag (each bag's set: parameters_for)
            settings._changed(params_path or config["motorcycle_params"]
                              or reference_parameters_path(), {})
        return settings

    def _changed(self, path: str | Path, own: dict[str, float]) -> MotorcycleParameters:
        """The file's parameters with its ``own`` changes, then ``changes``, applied."""
        from chatter_monitor.sessions.errors import ManoeuvreError
        from chatter_monitor.sessions.manoeuvre import Setup, load_setup_parameters

        try:
            return load_setup_parameters(Setup(str(path), Path(path),
                                               {**own, **self.changes}), "--change")
        except (ModelError, ManoeuvreError, OSError) as err:
            raise BagInputError(f"{path} with --change: {err}") from err

    def parameters_for(self, setup: Any, bag_dir: Path) -> ParameterChoice:
        """The motorcycle parameters for a bag with this setup (see the class)."""
        choice = self._parameters_for(setup, bag_dir)
        if not self.changes:
            return choice
        return choice._replace(params=self._changed(choice.file, choice.changes),
                               changes={**choice.changes, **self.changes})

    def _parameters_for(self, setup: Any, bag_dir: Path) -> ParameterChoice:
        if self.params_path is not None:
            return ParameterChoice(_load_params(self.params_path, self.params_path),
                                   "--params", self.params_path, {})
        spec = setup.get("parameters") if isinstance(setup, dict) else None
        if self.use_setup and isinstance(spec, dict) and "file" in spec:
            name = str(spec["file"])
            path = Path(name)
            if name == "reference":
                path = reference_parameters_path()
            elif not path.is_absolute() and not path.exists():
                path = bag_dir / path
            changes = spec.get("changes") or {}
            if not isinstance(changes, dict):
                raise BagInputError(f"{bag_dir}: setup parameters.changes is not a mapping")
            where = f"{bag_dir}: setup parameters {name}"
            p = _load_params(path, where)
            try:
                p = p.replace(**{str(k): float(v) for k, v in changes.items()})
            except (TypeError, ValueError) as err:
                raise BagInputError(f"{where}: changes {changes}: {err}") from err
            return ParameterChoice(p, "bag setup", str(path),
                                   {str(k): float(v) for k, v in changes.items()})
        if self.config["motorcycle_params"]:
            path = self.config["motorcycle_params"]
            return ParameterChoice(_load_params(path, path), "node parameter file", path, {})
        ref = reference_parameters_path()
        return ParameterChoice(_load_params(ref, str(ref)), "reference", str(ref), {})


@dataclass
class SessionRun:
    """Everything the analysis of one bag produced."""

    info: BagInfo
    settings: AnalysisSettings
    parameters: ParameterChoice
    rows: CycleTable = field(default_factory=CycleTable)
    """one row per cycle (:class:`~chatter_monitor.bag.cycles.CycleTable`)"""
    level_changes: list[LevelChange] = field(default_factory=list)
    read_counts: dict[str, int] = field(default_factory=dict)
    """messages read per topic"""
    signals: dict[str, Signal] = field(default_factory=dict)
    """raw swingarm_angle, wheel_speed and fz samples"""
    ground_truth: GroundTruth | None = None
    setup: Any = None
    """the setup as read (YAML), None if the bag says nothing"""
    setup_source: str | None = None
    """'/session/setup' or 'metadata custom_data'"""
    input_stats: dict[str, dict[str, int]] = field(default_factory=dict)
    """per role: received, unreadable, rejected (and rejected_<kind>: InputDispatcher's
    REJECTION_KINDS), outliers (samples the robust gate replaced), receive_time_stamped"""
    estimator_resets: int = 0
    estimator_gap_restarts: int = 0
    out_of_order: int = 0
    notes: list[str] = field(default_factory=list)
    """things said once (inputs without header stamps, first adapter errors)"""
    problems: list[str] = field(default_factory=list)
    """why the bag could not be read or analysed completely"""
    wall_time_s: float = 0.0
    uses: dict[str, str] = field(default_factory=dict)
    """topic -> what the analysis does with it (:attr:`TopicAccount.use`)"""
    accounts: dict[str, TopicAccount] = field(default_factory=dict)
    skipped: list[Skipped] = field(default_factory=list)
    lost: list[LostSpan] = field(default_factory=list)
    """the storage that could not be read: damaged chunks, where a file breaks off"""
    inputs_missing: dict[str, str] = field(default_factory=dict)
    """role -> why no message of it was analysed"""
    unknown_topics: list[str] = field(default_factory=list)
    interrupted: int = 0
    """the signal that stopped the run (SIGINT 2, SIGTERM 15); 0: not interrupted"""
    stopped_at_ns: int | None = None
    """log time of the last message read when the run was interrupted"""
    sink_counts: dict[str, int] = field(default_factory=dict)
    """the sink's (results bag's) messages per topic"""

    @property
    def complete(self) -> bool:
        """Everything the configuration asks for analysed (see :attr:`problems`).

        Nothing lost, undecodable, rejected or missing; a topic it does not use is listed,
        not a problem.
        """
        return not self.problems and not self.interrupted

    @property
    def rate_hz(self) -> float:
        """The cycle rate (Hz)."""
        return float(self.settings.config["rate_hz"])

    def column(self, name: str) -> NDArray:
        """One field over the cycles as an array (float, or object for strings)."""
        return self.rows.column(name)

    def times_s(self) -> NDArray:
        """Cycle times, seconds since the bag's first message."""
        return (self.column("t_ns") - self.info.start_ns) * 1e-9


def _same_type(a: str, b: str) -> bool:
    return normalise_type_name(a) == normalise_type_name(b)


_REJECTED = {"non_finite": "not a finite number", "limits": "outside the plausibility limits",
             "rate": "changed faster than their limit"}


def _plan_topics(info: BagInfo, dispatcher: InputDispatcher
                 ) -> tuple[dict[str, tuple[Input, ...]], dict[str, str], dict[str, str]]:
    """What to do with each topic: the inputs it feeds, the missing inputs, each one's use.

    An input whose topic is not in the bag, or carries another type, is missing (the node
    would hear nothing on it: STALE); BagInputError if the bag has messages and none of
    the inputs is there (another kind of bag, or the wrong parameter file).
    """
    feeds: dict[str, list[Input]] = {}
    missing: dict[str, str] = {}
    uses: dict[str, str] = {}
    for inp in dispatcher.inputs:
        topic = info.topics.get(inp.topic)
        if topic is None:
            missing[inp.role] = f"no topic {inp.topic} in the bag"
        elif not _same_type(topic.msgtype, inp.type_name):
            missing[inp.role] = (f"{inp.topic} is {topic.msgtype or 'of no known type'}, the "
                                 f"parameter file says {inp.type_name}")
            uses.setdefault(inp.topic, f"wrong type for input {inp.role}")
        else:
            feeds.setdefault(inp.topic, []).append(inp)
    for topic, inputs in feeds.items():
        uses[topic] = "input " + ", ".join(i.role for i in inputs)
    if not feeds and info.message_count > 0:
        have = ", ".join(f"{t.name} ({t.msgtype})" for t in info.topics.values()) or "none"
        raise BagInputError(f"{info.path}: none of the node's inputs is in the bag: "
                            + "; ".join(f"{role}: {why}" for role, why in missing.items())
                            + f". The bag has: {have}. Set inputs.<role>.topic/type in the "
                              "node's parameter file (--config).")
    for name, t in info.topics.items():
        if name in uses:
            continue
        if name in _TYPES and _same_type(t.msgtype, _TYPES[name]):
            uses[name] = "setup" if name == SETUP_TOPIC else "ground truth"
        elif name in KNOWN_TOPICS or name in _TYPES or name.startswith(_KNOWN_PREFIXES):
            uses[name] = "known, not analysed"
        else:
            uses[name] = "unknown, not analysed"
    return {t: tuple(i) for t, i in feeds.items()}, missing, uses


class _ObservedFeed:
    """A block's samples for the mode estimator, fed up to each cycle instant in turn.

    The node's estimator has, at a cycle, the samples of the messages received before it:
    so the block's are fed a cycle at a time (the estimator's fit does not depend on how
    its samples were split), not as the block's whole columns.
    """

    def __init__(self, mode_estimator: DrivelineModeEstimator) -> None:
        self.mode_estimator = mode_estimator
        self.runs: list[tuple[str, NDArray, NDArray, list[int]]] = []
        self.fed: list[int] = []

    def add(self, runs: Iterable[tuple[str, NDArray, NDArray]], before: NDArray) -> None:
        """An input's (channel, stamps, values) and its messages before each instant."""
        counts = before.tolist()
        for channel, stamps, values in runs:
            self.runs.append((channel, stamps, values, counts))
            self.fed.append(0)

    def _feed(self, j: int, n: int) -> None:
        channel, stamps, values, _ = self.runs[j]
        if n > self.fed[j]:
            self.mode_estimator.add_run(channel, stamps[self.fed[j]:n], values[self.fed[j]:n])
            self.fed[j] = n

    def up_to(self, k: int, refits: bool = True) -> None:
        """Feed the samples of the messages received before instant ``k``.

        Only where the estimator refits there (``refits``): a cycle between its update
        instants returns the last fit whatever it holds, so its samples wait for the next.
        """
        if refits:
            for j, run in enumerate(self.runs):
                self._feed(j, run[3][k])

    def rest(self) -> None:
        """Feed the samples after the block's last instant."""
        for j, run in enumerate(self.runs):
            self._feed(j, run[1].size)


class _SignalTap:
    """Collects the raw signals the observed-chatter detector reads."""

    def __init__(self, config: NodeConfig, dispatcher: InputDispatcher) -> None:
        self.units = {"swingarm_angle": "rad", "wheel_speed": "rad/s", "fz": "N"}
        self.samples = {name: Signal(unit) for name, unit in self.units.items()}
        self.wheel_from_suspension = None
        self.wheel_options: dict[str, Any] = {}
        has_wheel = any(i.role == "wheel_speed" for i in dispatcher.inputs)
        susp = next((i for i in dispatcher.inputs if i.role == "suspension"), None)
        if not has_wheel and susp is not None:
            try:  # the wheel spin is often in the suspension's JointState
                self.wheel_from_suspension = adapter_for("wheel_speed", susp.type_name)
                self.wheel_options = {"joint": config["inputs.wheel_speed.joint"]}
            except AdapterError:
                self.wheel_from_suspension = None

    def add(self, name: str, t_ns: int, value: float) -> None:
        self.samples[name].add(t_ns, value)

    def extend(self, name: str, t_ns: NDArray, values: NDArray) -> None:
        self.samples[name].extend(t_ns, values)

    def suspension_message(self, msg: Any, log_ns: int) -> None:
        if self.wheel_from_suspension is None:
            return
        try:
            stamp, w = self.wheel_from_suspension(msg, self.wheel_options)
        except (AdapterError, IndexError, TypeError, ValueError):
            return
        self.add("wheel_speed", log_ns if stamp is None else stamp, float(w))

    def signals(self) -> dict[str, Signal]:
        return {name: signal for name, signal in self.samples.items() if signal.size}


def _ground_truth_labels(msg: Any) -> tuple[str, ...]:
    dims = list(getattr(getattr(msg, "layout", None), "dim", []) or [])
    if not dims:
        return ()
    return _labels(str(dims[0].label))


def _labels(text: str) -> tuple[str, ...]:
    """The ground truth's field names from its first dimension's label (comma-separated)."""
    return tuple(s.strip() for s in text.split(",") if s.strip())


def _parse_setup(text: str) -> Any:
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def read_setup(bag: BagReader) -> tuple[Any, str | None]:
    """The session's setup and where it was found.

    From the metadata's custom_data (chatter_simulate's key), else the first /session/setup
    message, else any custom_data; (None, None) when the bag says nothing (or its setup
    message cannot be read).
    """
    custom = bag.info.custom_data
    if SETUP_CUSTOM_DATA_KEY in custom:
        return _parse_setup(custom[SETUP_CUSTOM_DATA_KEY]), "metadata custom_data"
    topic = bag.info.topics.get(SETUP_TOPIC)
    if topic is not None and _same_type(topic.msgtype, _TYPES[SETUP_TOPIC]):
        for m in bag.messages({SETUP_TOPIC}):
            try:
                return _parse_setup(str(bag.decode(m).data)), SETUP_TOPIC
            except IncompleteBagError:
                break
    if custom:
        return {k: _parse_setup(v) for k, v in custom.items()}, "metadata custom_data"
    return None, None


def _read_span(info: BagInfo, first_ns: int, last_ns: int, short: bool) -> BagInfo:
    """The bag from its first to its last message read; to its index's end if ``short``.

    ``short``: not all of it was read (storage lost, the run interrupted), so the messages
    the index lists may run on past the last one read.
    """
    end = max(last_ns, info.end_ns) if short and info.index != "none" else last_ns
    return replace(info, start_ns=first_ns, end_ns=end)


def _s(run: SessionRun, t_ns: int | None) -> str:
    return "?" if t_ns is None else f"{(t_ns - run.info.start_ns) * 1e-9:.3f} s"


def _range(run: SessionRun, a: int | None, b: int | None) -> str:
    return f"{_s(run, a)}-{_s(run, b) if b is not None else 'end'}"


class _Tally:
    """Per-topic counts and log-time ranges kept while reading."""

    def __init__(self) -> None:
        self.read: dict[str, int] = {}
        self.first: dict[str, int] = {}
        self.last: dict[str, int] = {}
        self.undecodable: dict[str, int] = {}
        self.undecodable_range: dict[str, list[int]] = {}
        self.first_error: dict[str, str] = {}

    def bad(self, topic: str, t_ns: int, error: str) -> None:
        self.undecodable[topic] = self.undecodable.get(topic, 0) + 1
        span = self.undecodable_range.setdefault(topic, [t_ns, t_ns])
        span[0], span[1] = min(span[0], t_ns), max(span[1], t_ns)
        self.first_error.setdefault(topic, error)


_NOT_ANALYSED = {"known, not analysed": "a known topic the analysis does not use",
                 "unknown, not analysed": "a topic the analysis does not know"}


def _account(run: SessionRun, tally: _Tally, analysed_topics: set[str]) -> None:
    """Per topic: analysed plus skipped (by why) against what the index lists."""
    info = run.info
    explained: dict[str, int] = {}
    open_spans = []  # lost storage whose messages per topic are not known
    for span in run.lost:
        if span.per_topic is None:
            open_spans.append(span)
            continue
        for topic, ts in span.per_topic.items():
            explained[topic] = explained.get(topic, 0) + ts.count
            run.skipped.append(Skipped(topic, info.topics[topic].msgtype if topic in
                                       info.topics else "", f"lost: {span.reason}", ts.count,
                                       ts.first_ns, ts.last_ns))
    end = info.end_ns if info.index != "none" else None
    topics = dict.fromkeys([*info.topics, *tally.read])
    for topic in topics:
        ti = info.topics.get(topic)
        msgtype = ti.msgtype if ti is not None else ""
        listed = ti.listed if ti is not None else None
        read = tally.read.get(topic, 0)
        und = tally.undecodable.get(topic, 0)
        na = read if topic not in analysed_topics else 0
        known_lost = explained.get(topic, 0)
        rest = None if listed is None else listed - read - known_lost
        not_read = 0
        lost: int | None = known_lost
        first, last = tally.first.get(topic), tally.last.get(topic)
        if rest is not None and rest < 0:
            run.problems.append(f"{topic}: {-rest} more messages read (or lost in damaged "
                                f"chunks) than the index lists ({listed})")
            rest = 0
        if run.interrupted and (rest is None or rest > 0):
            not_read = rest or 0
            run.skipped.append(Skipped(topic, msgtype, "not read: the run was interrupted",
                                       rest, run.stopped_at_ns, end))
        elif open_spans and (rest is None or rest > 0):
            lost = None if rest is None else known_lost + rest
            starts = [s.start_ns for s in open_spans if s.start_ns is not None]
            begin = min(starts) if starts else None
            ends = [s.end_ns for s in open_spans if s.kind != "cut"]
            if len(ends) < len(open_spans) or None in ends:  # up to a cut: to the end
                if last is not None and (begin is None or last > begin):
                    begin = last  # after the last message of it that was read
                stop = end
            else:  # damaged chunks in the middle, read on past them
                stop = max(ends)
            run.skipped.append(Skipped(topic, msgtype, "lost: " + "; ".join(
                s.reason for s in open_spans), rest, begin, stop))
        elif rest:
            lost = known_lost + rest
            run.skipped.append(Skipped(topic, msgtype, "lost: the index lists more messages "
                                       "than the storage holds", rest, None, None))
            run.problems.append(f"{topic}: the index ({info.index}) lists {listed} messages, "
                                f"{read + known_lost} are in the storage")
        if und:
            a, b = tally.undecodable_range[topic]
            run.skipped.append(Skipped(topic, msgtype, "undecodable: "
                                       + tally.first_error[topic], und, a, b))
        if na:
            use = run.uses.get(topic, "unknown, not analysed")
            why = _NOT_ANALYSED.get(use, use)
            run.skipped.append(Skipped(topic, msgtype, f"not analysed: {why}", na, first,
                                       last))
        run.accounts[topic] = TopicAccount(
            topic, msgtype, run.uses.get(topic, "unknown, not analysed"), listed,
            ti.in_metadata if ti is not None else None, read, read - und - na,
            None if listed is None and open_spans else lost, und, na, not_read, first, last)
    run.read_counts = dict(tally.read)


def _problems(run: SessionRun, tally: _Tally, bag: BagReader) -> None:
    """What kept the run from being complete, said once each (before the accounting's)."""
    info = run.info
    out = list(bag.problems)
    run.notes[:0] = bag.notes
    if info.index == "none" and run.lost:
        out.append("no index survives (no metadata.yaml, no MCAP statistics): how many "
                   "messages were lost is not known")
    empty = info.message_count == 0 and not tally.read
    if empty:
        out.append("the bag holds no messages: nothing to analyse (every input missing)")
    for role, why in run.inputs_missing.items():
        if not empty:
            needed = AGE_CHANNEL[role] in REQUIRED_CHANNELS
            out.append(f"input {role} missing ({why}): " + (
                "the cycles say invalid_input and the level is STALE" if needed else
                "the level is STALE (the model does not need it: the cycles' figures stand)"))
    for span in run.lost:
        if span.per_topic is not None:
            n = sum(t.count for t in span.per_topic.values())
            what = f"{n} messages (" + ", ".join(f"{k} {v.count}" for k, v in
                                                  span.per_topic.items()) + ")"
        else:
            counts = [k.count for k in run.skipped if k.reason == f"lost: {span.reason}"]
            what = ("an unknown number of messages (no index survives)"
                    if not counts or None in counts
                    else f"{sum(counts)} messages the index lists")
        when = _range(run, span.start_ns, span.end_ns)
        out.append(f"lost: {span.reason}; messages logged {when}: {what}")
    if bag.unattributed:
        out.append(f"lost: {bag.unattributed} messages on channels that no surviving channel "
                   "record names")
    for topic, n in tally.undecodable.items():
        out.append(f"undecodable: {n} messages on {topic} (first: "
                   f"{tally.first_error[topic]})")
    for topic in run.unknown_topics:  # listed, not a problem: the configuration never asked
        ti = info.topics.get(topic)
        run.notes.append(f"not analysed: {topic} ({ti.msgtype if ti else '?'}, "
                         f"{tally.read.get(topic, 0)} messages read): a topic the analysis "
                         "does not use (not an input of the node's parameter file)")
    if run.interrupted:
        out.append(f"interrupted ({_signal_name(run.interrupted)}) after "
                   f"{sum(tally.read.values())} messages, at {_s(run, run.stopped_at_ns)}: "
                   "the rest of the bag was not read")
    run.problems[:0] = out


def _signal_name(signum: int) -> str:
    import signal

    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


_BLOCK = 4096  # messages read ahead and decoded in bulk per topic


class _Batches:
    """The messages of a block of the bag: their log times, the inputs' decoded in bulk.

    For each input topic, every message of the block is decoded at once per input it feeds
    (and, on the suspension topic, for the wheel speed the observed-chatter detector reads,
    last; the ground truth too, :meth:`next_ground_truth`): :attr:`bulk` gives them
    (msg_adapters.cdr), or None where the batch was not decodable in bulk (each message is
    then decoded on its own, as the node would, and says what is wrong with it).
    """

    def __init__(self, feeds: dict[str, tuple[Input, ...]], tap: _SignalTap,
                 susp_topic: str | None, gt_topic: str | None) -> None:
        self._gt_topic = gt_topic
        self._gt: tuple[tuple[str, ...], list[list[float]]] | None = None
        self._gt_cursor = 0
        self._adapters: dict[str, list[BulkAdapter | None]] = {}
        for topic, inputs in feeds.items():
            self._adapters[topic] = [bulk_adapter(i.role, i.type_name, i.options)
                                     for i in inputs]
            if topic == susp_topic and tap.wheel_from_suspension is not None:
                self._adapters[topic].append(bulk_adapter(
                    "wheel_speed", inputs[0].type_name, tap.wheel_options))
        self.times: dict[str, NDArray] = {}
        """topic -> the log times of its messages in the block"""
        self.bulk: dict[str, list[BulkSamples] | None] = {}
        """input topic -> per adapter, its messages decoded; None: decode them one by one"""
        self._cursor: dict[str, int] = {}

    def decode(self, block: Messages) -> None:
        """Decode the input messages of ``block`` in bulk."""
        self.times = {t: block.topic_times(t) for t in block.topics}
        if self._gt_topic in self.times:
            gt = float64_multiarray_rows(block.topic_raws(self._gt_topic))
            self._gt = None if gt is None else (_labels(gt.label), gt.data.tolist())
            self._gt_cursor = 0
        self.bulk = {}
        for topic, adapters in self._adapters.items():
            self._cursor[topic] = 0
            if topic in self.times:
                raws = block.topic_raws(topic)
                got = [None if a is None else a.decode(raws) for a in adapters]
                self.bulk[topic] = None if None in got else got  # type: ignore[assignment]

    def next(self, topic: str) -> int | None:
        """The next message of ``topic``: its index in :attr:`bulk`; None: on its own."""
        if self.bulk.get(topic) is None:
            return None
        k = self._cursor[topic]
        self._cursor[topic] = k + 1
        return k

    def next_ground_truth(self) -> tuple[tuple[str, ...], list[float]] | None:
        """The next ground-truth message's labels and data; None: decode it on its own."""
        if self._gt is None:
            return None
        k = self._gt_cursor
        self._gt_cursor = k + 1
        return self._gt[0], self._gt[1][k]


def _blocks(bag: BagReader, topics: set[str]
            ) -> Iterator[tuple[Messages, dict[str, NDArray]]]:
    """The bag in blocks, in log-time order: (messages, other topics' log times).

    An intact MCAP bag a chunk at a time (:meth:`BagReader.chunks`): the messages of
    ``topics``, and the other topics' log times, counted but not parsed; from a chunk that
    proves damaged on, and for any other bag, every message, ``_BLOCK`` at a time.
    """
    start_ns, given = None, {}
    chunks = bag.chunks(topics)
    if chunks is not None:
        try:
            for chunk in chunks:
                yield chunk.messages, chunk.others
                # the next chunk may start at this one's last log time
                start_ns, given = chunk.end_ns, dict(chunk.at_end)
        except ChunkReadError:
            pass
        else:
            return
    messages = bag.messages(start_ns=start_ns)
    if given:  # skip what the last chunk read gave at its last log time
        messages = _after(messages, start_ns, given)
    while block := list(islice(messages, _BLOCK)):
        yield Messages.of(block), {}


def _after(messages: Iterator[BagMessage], t_ns: int | None,
           given: dict[str, int]) -> Iterator[BagMessage]:
    """``messages`` without the first ``given[topic]`` of each topic logged at ``t_ns``."""
    for m in messages:
        if m.log_time_ns == t_ns and given.get(m.topic):
            given[m.topic] -= 1
            continue
        yield m


def run_session(
    path: str | Path,
    settings: AnalysisSettings,
    *,
    sink: Callable[[], AbstractContextManager[CycleSink]] | None = None,
    progress: Callable[[int], None] | None = None,
    stop: Callable[[], int] | None = None,
) -> SessionRun:
    """Analyse one bag as the node would have, live.

    ``sink`` makes the :class:`CycleSink` told about every cycle (the results bag).
    ``progress(n)`` is called with the number of messages read so far and ``stop()`` polled
    once a block; when it returns a signal number the run stops there (``interrupted``).
    BagInputError if the bag cannot be used (nothing analysed); a damaged bag is analysed as
    far as it can be read, an input missing from it is reported (the cycles run without
    it), and the run's ``problems``, ``skipped`` and ``accounts`` say what was not analysed.
    """
    wall0 = time.perf_counter()
    config = settings.config
    try:
        dispatcher = InputDispatcher(config)
    except AdapterError as err:
        raise BagInputError(f"{settings.config_path}: {err}") from err
    period_ns = round(1e9 / float(config["rate_hz"]))
    tap = _SignalTap(config, dispatcher)

    with BagReader(path) as bag, contextlib.ExitStack() as stack:
        info = bag.info
        feeds, missing, uses = _plan_topics(info, dispatcher)
        setup, setup_source = read_setup(bag)
        choice = settings.parameters_for(setup, info.path if info.path.is_dir()
                                         else info.path.parent)
        cycles = stack.enter_context(BlockCycles(choice.params, config, dispatcher.timeouts(),
                                                 sink))
        run = SessionRun(info=info, settings=settings, parameters=choice, setup=setup,
                         setup_source=setup_source, uses=uses, inputs_missing=missing)
        gt_t = array("q")  # typed arrays: 90 000 rows in a 30-minute session
        gt_rows = array("d")
        gt_labels: tuple[str, ...] = ()
        decode = {*feeds, *(t for t, u in uses.items() if u in ("setup", "ground truth"))}
        susp_topic = next((t for t, inputs in feeds.items()
                           if any(i.role == "suspension" for i in inputs)), None)
        tally = _Tally()
        counts, first, lasts = tally.read, tally.first, tally.last
        # the cycles span the messages read, first to last, whatever an index says
        next_cycle, first_log = info.start_ns + period_ns, None
        n_read, last_log = 0, info.start_ns
        estimator = dispatcher.estimator
        mode_estimator = dispatcher.mode_estimator

        def decoded_alone(m: Any) -> Any | None:
            """``m`` decoded on its own, as the node reads it; None (tallied) if it cannot be."""
            try:
                return bag.decode(m)
            except IncompleteBagError as err:
                tally.bad(m.topic, m.log_time_ns, str(err))
                return None

        def do_cycle(t_ns: int, held: Any = None, arrived: dict[str, int] | None = None,
                     received: dict[str, int] | None = None) -> None:
            """The reading side of the node's cycle (the rest runs in ``cycles``).

            From the estimator and the dispatcher as they are, or from the filters'
            ``held`` state, the inputs' ``arrived`` times and ``received`` counts then.
            """
            estimate = estimator.estimate(t_ns, held)
            cycles.cycle(CycleInput(t_ns, estimate, dispatcher.ages(estimate, arrived),
                                    InputCounts(received or dict(dispatcher.received),
                                                dict(dispatcher.unreadable),
                                                dict(dispatcher.rejected), estimator.resets,
                                                estimator.rejected_out_of_order),
                                    dispatcher.faults(), mode_estimator.estimate(t_ns)))

        batches = _Batches(feeds, tap, susp_topic,
                           GROUND_TRUTH_TOPIC if uses.get(GROUND_TRUTH_TOPIC) == "ground truth"
                           else None)

        def one(m: BagMessage) -> None:
            """Read one message as the node takes it (the message-by-message path)."""
            nonlocal gt_labels
            topic, t_ns = m.topic, m.log_time_ns
            if topic not in decode:
                return
            if topic == GROUND_TRUTH_TOPIC:
                bulk = batches.next_ground_truth()
                if bulk is None:
                    if (msg := decoded_alone(m)) is None:
                        return
                    bulk = (_ground_truth_labels(msg), [float(v) for v in msg.data])
                labels = bulk[0] or gt_labels
                data = bulk[1]
                if labels and len(data) == len(labels) and (not gt_labels
                                                              or labels == gt_labels):
                    gt_labels = labels
                    gt_t.append(t_ns)
                    gt_rows.extend(data)
                return
            at = batches.next(topic)
            msg = None
            if at is None and (msg := decoded_alone(m)) is None:  # not decoded in bulk
                return
            decoded = batches.bulk[topic] if at is not None else None
            for k, inp in enumerate(feeds.get(topic, ())):
                if decoded is None:
                    fed = dispatcher.feed(inp.role, msg, t_ns)
                else:
                    carried: tuple[tuple[str, float], ...] = ()
                    if inp.role == "suspension" and dispatcher.carried_wheel is not None:
                        carried = (("wheel_speed", decoded[-1].sample(at)[1][0][1]),)
                    fed = dispatcher.feed_samples(inp, *decoded[k].sample(at), t_ns, carried)
                if fed.note:
                    run.notes.append(fed.note)
                if fed.error and dispatcher.unreadable[inp.role] == 1:
                    run.notes.append(f"first unreadable message: {fed.error}")
                if fed.stamp_ns is not None:
                    for channel, value in fed.samples:
                        if channel in tap.units:
                            tap.add(channel, fed.stamp_ns, value)
            if topic == susp_topic:
                if decoded is None:
                    tap.suspension_message(msg, t_ns)
                elif tap.wheel_from_suspension is not None:
                    stamp, samples = decoded[-1].sample(at)
                    tap.add("wheel_speed", t_ns if stamp is None else stamp, samples[0][1])

        def in_bulk(block: Messages) -> bool:
            """Feed the block's inputs at once and run its cycles from the filters' traces.

            Each input's messages as one batch (:meth:`InputDispatcher.feed_columns`: what
            feeding them one by one does, when each is provably taken); the cycles up to the
            block's last message from the state the messages before each left (the estimate
            of the filters' value and rate after the last message logged before it); the
            other messages (setup, ground truth) on their own. False, having read nothing,
            where a message is not provably taken (the block is read message by message).
            """
            nonlocal next_cycle
            batch = []
            for topic, inputs in feeds.items():
                receive = batches.times.get(topic)
                if receive is None:
                    continue
                decoded = batches.bulk[topic]
                if decoded is None or not all(dispatcher.takes_columns(inp, d, receive)
                                              for inp, d in zip(inputs, decoded, strict=False)):
                    return False
                batch += [(inp, d, receive) for inp, d in zip(inputs, decoded, strict=False)]
            held, arrived = estimator.held(), dict(dispatcher.received_ns)
            received = dict(dispatcher.received)
            last_ns = int(block.times[-1])
            instants = np.arange(next_cycle, last_ns + 1, period_ns, dtype=np.int64)
            next_cycle += instants.size * period_ns
            changes = []  # per input: its messages before each instant, the last one's state
            observed = _ObservedFeed(mode_estimator)
            for inp, d, receive in batch:
                carried = None
                if inp.role == "suspension" and dispatcher.carried_wheel is not None:
                    wheel = batches.bulk[inp.topic][-1]  # type: ignore[index]
                    carried = {"wheel_speed": wheel.columns["wheel_speed"]}
                traces = dispatcher.feed_columns(inp, d, receive, carried, observe=False)
                for channel, values in d.columns.items():
                    if channel in tap.units:
                        tap.extend(channel, d.stamps, values)
                before = np.searchsorted(receive, instants)
                observed.add(dispatcher.observed_runs(inp), before)
                last = np.maximum(before - 1, 0)
                changes.append((inp.role, before.tolist(), receive[last].tolist(),
                                d.stamps[last].tolist(), [(c, v[last].tolist(), r[last].tolist())
                                                          for c, (v, r) in traces.items()]))
            if susp_topic in batches.times and tap.wheel_from_suspension is not None:
                wheel = batches.bulk[susp_topic][-1]  # type: ignore[index]
                receive = batches.times[susp_topic]
                tap.extend("wheel_speed", np.where(wheel.stamps > 0, wheel.stamps, receive),
                           wheel.columns["wheel_speed"])
            # the cycles at which the mode estimator refits (a new update instant)
            update = round(1e9 / mode_estimator.settings.update_hz)
            refits = np.diff(instants // update, prepend=-1).astype(bool).tolist()
            for k, t_ns in enumerate(instants.tolist()):
                state, got, counts = dict(held), dict(arrived), dict(received)
                for role, before, receive, stamps, channels in changes:
                    counts[role] += before[k]
                    if before[k]:
                        got[role] = receive[k]
                        for channel, values, rates in channels:
                            state[channel] = (values[k], rates[k], stamps[k])
                observed.up_to(k, refits[k])
                do_cycle(t_ns, state, got, counts)
            observed.rest()
            for topic in batches.times:
                if topic not in feeds:
                    for m in block.topic_messages(topic):
                        one(m)
            return True

        for block, others in _blocks(bag, decode):
            if stop is not None and (signum := stop()):
                run.interrupted, run.stopped_at_ns = signum, last_log
                break
            if first_log is None:
                starts = [int(t[0]) for t in others.values() if t.size]
                if len(block) or starts:
                    first_log = min([*starts, *block.times[:1].tolist()])
                    next_cycle, last_log = first_log + period_ns, first_log
            batches.decode(block)
            if len(block) and not in_bulk(block):
                for m in block:
                    while next_cycle <= m.log_time_ns:
                        do_cycle(next_cycle)
                        next_cycle += period_ns
                    one(m)
            for topic, times in [*batches.times.items(), *others.items()]:
                n_read += times.size
                last_log = max(last_log, int(times[-1]))
                counts[topic] = counts.get(topic, 0) + times.size
                first.setdefault(topic, int(times[0]))
                lasts[topic] = int(times[-1])
            if progress is not None:
                progress(n_read)
        while next_cycle <= last_log:  # up to the last message read
            if stop is not None and not run.interrupted and (signum := stop()):
                run.interrupted, run.stopped_at_ns = signum, next_cycle
                break
            do_cycle(next_cycle)
            next_cycle += period_ns
        if progress is not None:
            progress(n_read)
        run.rows, run.level_changes, run.sink_counts = cycles.finish()
        run.lost = bag.lost
        if first_log is not None:
            run.info = info = _read_span(info, first_log, last_log,
                                         bool(run.lost or run.interrupted))
        for inp in dispatcher.inputs:
            if inp.role not in run.inputs_missing and not counts.get(inp.topic):
                run.inputs_missing[inp.role] = f"no message on {inp.topic} could be read"
        run.unknown_topics = [t for t, u in uses.items() if u == "unknown, not analysed"]
        _account(run, tally, decode)
        _problems(run, tally, bag)

    run.signals = tap.signals()
    if gt_t:
        run.ground_truth = GroundTruth(  # views, as the signals are
            np.frombuffer(gt_t, dtype=np.int64), gt_labels,
            np.frombuffer(gt_rows, dtype=float).reshape(len(gt_t), len(gt_labels)))
    run.input_stats = {role: {"received": dispatcher.received[role],
                              "unreadable": dispatcher.unreadable[role],
                              "rejected": dispatcher.rejected[role],
                              **{f"rejected_{kind}": n
                                 for kind, n in dispatcher.rejected_by[role].items()},
                              "outliers": dispatcher.outliers[role],
                              "receive_time_stamped": dispatcher.receive_time_stamped[role]}
                       for role in dispatcher.received}
    rejected = []  # samples the limits refused were not analysed
    for inp in dispatcher.inputs:
        kinds = dispatcher.rejected_by[inp.role]
        if bad := {k: n for k, n in kinds.items() if n and k != "order"}:
            rejected.append(f"{inp.topic} ({inp.role}): {sum(bad.values())} messages rejected ("
                            + ", ".join(f"{n} {_REJECTED[k]}" for k, n in bad.items())
                            + f"); the last: {dispatcher.last_implausible[inp.role]}")
    at = next((k for k, p in enumerate(run.problems) if p.startswith("interrupted (")),
              len(run.problems))  # the interruption stays the last word
    run.problems[at:at] = rejected
    run.estimator_resets = dispatcher.estimator.resets
    run.estimator_gap_restarts = dispatcher.estimator.gap_restarts
    run.out_of_order = dispatcher.estimator.rejected_out_of_order
    # the reading's buffers are freed: what the report's stages allocate next reuses them
    return_freed_memory()
    run.wall_time_s = time.perf_counter() - wall0
    return run
