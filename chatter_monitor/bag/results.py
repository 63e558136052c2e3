"""The results bag: what the node would have published, stamped in bag time.

``results/`` of the report (docs/offline_analysis.md): the node's Float64 figures every cycle
and its ``/diagnostics`` every ``diagnostics_period`` and on a level change, with the node's
own key-values (:func:`chatter_monitor.driveline_status.driveline_key_values`, less its
run-time ones); log times and header stamps are the cycle instants.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from chatter_monitor.driveline_status import OBSERVED_TOPICS as OBSERVED_SUFFIXES
from chatter_monitor.driveline_status import STATUS_NAME, RateMeter, driveline_key_values
from msg_adapters.cdr import float64_cdr

if TYPE_CHECKING:
    from types import TracebackType

    from chatter_monitor.bag.cycle_runner import CycleInput
    from chatter_monitor.health import Level
    from chatter_monitor.node_config import NodeConfig
    from chatter_monitor.online import CycleResult

__all__ = [
    "DIAGNOSTICS_TOPIC",
    "FIGURE_TOPICS",
    "NODE_NAME",
    "OBSERVED_TOPICS",
    "STATUS_NAME",
    "ResultsWriter",
]

NODE_NAME = "chatter_monitor"
"""The node's name: its private topics are /chatter_monitor/..."""
DIAGNOSTICS_TOPIC = "/diagnostics"
FIGURE_TOPICS = {
    f"/{NODE_NAME}/driveline/frequency_hz": "frequency_hz",
    f"/{NODE_NAME}/driveline/damping_ratio": "damping_ratio",
    f"/{NODE_NAME}/driveline/real_part": "real_part",
    f"/{NODE_NAME}/critical_speed": "critical_speed",
    f"/{NODE_NAME}/speed_margin": "speed_margin",
    f"/{NODE_NAME}/chatter_risk": "chatter_risk",
}
"""The node's std_msgs/Float64 outputs -> the CycleResult field each carries."""
OBSERVED_TOPICS = {f"/{NODE_NAME}/{suffix}": name for suffix, name in OBSERVED_SUFFIXES}
"""The node's observed-mode std_msgs/Float64 outputs -> the ObservedMode field each carries
(NaN when the window is not usable)."""


class ResultsWriter:
    """Writes the node's outputs for each cycle; use as a context manager.

    A :class:`chatter_monitor.bag.cycle_runner.CycleSink`.

    Parameters
    ----------
    path
        the results bag's folder, e.g. ``OUT/results`` (must not exist); the MCAP file is
        ``OUT/results/results.mcap``.
    config
        the node's parameters: ``diagnostics_period`` and ``hardware_id``.
    """

    def __init__(self, path: str | Path, config: NodeConfig) -> None:
        self.path = Path(path)
        self.period_ns = round(float(config["diagnostics_period"]) * 1e9)
        self.hardware_id = str(config["hardware_id"])
        self._ts = get_typestore(Stores.ROS2_JAZZY)
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._conns: dict[str, Any] = {}
        self._figures: list[tuple[Any, str]] = []
        """(connection, CycleResult field) of each figure topic"""
        self._last_diag: int | None = None
        self._cycles = 0
        self._diagnostics = 0
        self._meters: dict[str, RateMeter] = {}

    @staticmethod
    def mcap_name(path: str | Path) -> str:
        """The name of the MCAP file in the results folder ``path`` (rosbags' choice)."""
        return f"{Path(path).name}.mcap"

    def __enter__(self) -> ResultsWriter:
        self._writer.open()
        for topic in (*FIGURE_TOPICS, *OBSERVED_TOPICS):
            self._conns[topic] = self._writer.add_connection(
                topic, "std_msgs/msg/Float64", typestore=self._ts)
        self._conns[DIAGNOSTICS_TOPIC] = self._writer.add_connection(
            DIAGNOSTICS_TOPIC, "diagnostic_msgs/msg/DiagnosticArray", typestore=self._ts)
        self._figures = [(self._conns[topic], attr) for topic, attr in FIGURE_TOPICS.items()]
        self._observed = [(self._conns[topic], attr)
                          for topic, attr in OBSERVED_TOPICS.items()]
        return self

    @property
    def counts(self) -> dict[str, int]:
        """Messages written per topic ({} before the bag is open)."""
        if not self._conns:
            return {}
        return {**dict.fromkeys((*FIGURE_TOPICS, *OBSERVED_TOPICS), self._cycles),
                DIAGNOSTICS_TOPIC: self._diagnostics}

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self._writer.close()

    def cycle(self, inp: CycleInput, result: CycleResult, level: Level, message: str,
              changed: bool) -> None:
        """Write one cycle's outputs."""
        t_ns, estimate, ages, counts = inp.t_ns, inp.estimate, inp.ages, inp.counts
        self._cycles += 1
        write = self._writer.write
        for connection, attr in self._figures:
            write(connection, t_ns, float64_cdr(float(getattr(result, attr))))
        observed = inp.observed
        for connection, attr in self._observed:
            value = math.nan if observed is None else float(getattr(observed, attr))
            write(connection, t_ns, float64_cdr(value))
        periodic = self._last_diag is None or t_ns - self._last_diag >= self.period_ns
        if not (changed or periodic):
            return
        self._last_diag = t_ns
        if periodic:  # the node's meters read on its diagnostics timer
            for role, count in counts.received.items():
                self._meters.setdefault(role, RateMeter()).update(count, t_ns)
        rates = {role: self._meters[role].rate_hz if role in self._meters else math.nan
                 for role in ages}
        extra = {"analysis cycles": str(self._cycles),
                 "estimator resets": str(counts.estimator_resets),
                 "estimator out-of-order samples": str(counts.estimator_out_of_order)}
        for role in ages:
            extra[f"{role} input messages"] = str(counts.received.get(role, 0))
            extra[f"{role} input unreadable messages"] = str(counts.unreadable.get(role, 0))
            extra[f"{role} input rejected messages"] = str(counts.rejected.get(role, 0))
        values = driveline_key_values(result, estimate, ages, rates, extra)
        types = self._ts.types
        stamp = types["builtin_interfaces/msg/Time"](sec=t_ns // 1_000_000_000,
                                                     nanosec=t_ns % 1_000_000_000)
        kv = types["diagnostic_msgs/msg/KeyValue"]
        status = types["diagnostic_msgs/msg/DiagnosticStatus"](
            level=int(level), name=STATUS_NAME, message=message,
            hardware_id=self.hardware_id,
            values=[kv(key=k, value=v) for k, v in values])
        array = types["diagnostic_msgs/msg/DiagnosticArray"](
            header=types["std_msgs/msg/Header"](stamp=stamp, frame_id=""), status=[status])
        write(self._conns[DIAGNOSTICS_TOPIC], t_ns,
              self._ts.serialize_cdr(array, "diagnostic_msgs/msg/DiagnosticArray"))
        self._diagnostics += 1
