"""``chatter_monitor_node``: live chatter risk from a motorcycle's ROS topics (docs/node.md).

inputs -> :class:`chatter_monitor.inputs.InputDispatcher` -> estimator ->
:meth:`chatter_monitor.online.OnlineAnalyzer.cycle` at t_k = t0 + k / ``rate_hz`` -> figures
and ``/diagnostics``.
"""

from __future__ import annotations

import argparse
import gc
import importlib
import signal
import sys
import threading
import time
import traceback
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import SetParametersResult
from rclpy.executors import ExternalShutdownException
from rclpy.logging import get_logger
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from rclpy.signals import SignalHandlerOptions
from rclpy.time import Time
from rclpy.time_source import CLOCK_TOPIC
from rclpy.utilities import remove_ros_args
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64

from chatter_monitor.config_paths import reference_parameters_path
from chatter_monitor.driveline_status import (
    OBSERVED_TOPICS,
    STATUS_NAME,
    RateMeter,
    driveline_key_values,
)
from chatter_monitor.health import HealthMonitor, Level
from chatter_monitor.inputs import REJECTION_LABELS, InputDispatcher
from chatter_monitor.model import ParameterError, load_parameters
from chatter_monitor.node_config import (
    PARAMETERS,
    NodeConfig,
    NodeConfigError,
    config_from_values,
)
from chatter_monitor.observed_mode import ObservedMode
from chatter_monitor.online import CycleResult, OnlineAnalyzer
from chatter_monitor.ros.executor import make_executor, spin_until
from chatter_monitor.ros.parameters import PARAMETER_NAMES, declare_parameters
from msg_adapters import AdapterError, normalise_type_name
from msg_adapters.cdr import clock_ns, float64_cdr

if TYPE_CHECKING:
    from builtin_interfaces.msg import Time as TimeMsg
    from rclpy.parameter import Parameter
    from rclpy.publisher import Publisher
    from rclpy.subscription import Subscription

    from chatter_monitor.estimator import Estimate
    from chatter_monitor.model import MotorcycleParameters

__all__ = ["FIGURE_TOPICS", "NODE_NAME", "OBSERVED_FIGURE_TOPICS", "ChatterMonitorNode",
           "diagnostic_array", "main", "message_class"]

NODE_NAME = "chatter_monitor"

FIGURE_TOPICS = (
    ("~/driveline/frequency_hz", "frequency_hz"),
    ("~/driveline/damping_ratio", "damping_ratio"),
    ("~/driveline/real_part", "real_part"),
    ("~/critical_speed", "critical_speed"),
    ("~/speed_margin", "speed_margin"),
    ("~/chatter_risk", "chatter_risk"),
)
"""Published every cycle as std_msgs/Float64: topic -> CycleResult field (NaN: see status)."""
OBSERVED_FIGURE_TOPICS = tuple((f"~/{suffix}", name) for suffix, name in OBSERVED_TOPICS)
"""Published every cycle as std_msgs/Float64: topic -> ObservedMode field (NaN: not usable,
the ``observed mode`` key-value says why)."""

_MAX_LOGGED_ERRORS = 100
"""distinct problems logged (once each) before the log falls silent; the counts go on"""
_RATE_WINDOW = 0.9
"""rates are taken over at least this fraction of diagnostics_period"""
CATCH_UP_S = 1.0
"""on sim time, overdue cycles up to this far back still run (late); older ones are dropped"""


def message_class(type_name: str) -> type:
    """The rclpy message class of ``pkg/msg/Name`` (or ``pkg/Name``)."""
    parts = normalise_type_name(type_name).split("/")
    if len(parts) != 3 or parts[1] != "msg" or not all(parts):
        raise NodeConfigError(f"message type '{type_name}' is not of the form pkg/msg/Name")
    try:
        return getattr(importlib.import_module(f"{parts[0]}.msg"), parts[2])
    except (ImportError, AttributeError) as err:
        raise NodeConfigError(f"message type '{type_name}' cannot be imported: {err}") from err


def diagnostic_array(stamp: TimeMsg, level: Level, message: str, hardware_id: str,
                     key_values: list[tuple[str, str]]) -> DiagnosticArray:
    """The ``/diagnostics`` message: one status named STATUS_NAME, stamped ``stamp``."""
    status = DiagnosticStatus(
        level=bytes([int(level)]), name=STATUS_NAME, message=message,
        hardware_id=hardware_id,
        values=[KeyValue(key=k, value=v) for k, v in key_values])
    array = DiagnosticArray(status=[status])
    array.header.stamp = stamp
    return array


def input_qos(reliability: str, depth: int) -> QoSProfile:
    """The inputs' QoS: sensor data (best effort, volatile, keep last) unless told otherwise."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=int(depth),
        reliability=(ReliabilityPolicy.RELIABLE if reliability == "reliable"
                     else ReliabilityPolicy.BEST_EFFORT),
        durability=DurabilityPolicy.VOLATILE)


def load_motorcycle(value: str) -> tuple[MotorcycleParameters, Path]:
    """The parameters of the ``motorcycle_params`` value ('': the reference set); ParameterError."""
    path = Path(value).expanduser() if value else reference_parameters_path()
    return load_parameters(path), path


class ChatterMonitorNode(Node):
    """The node: subscriptions, estimator, analysis timer, figures and diagnostics."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(NODE_NAME, **node_kwargs)
        try:
            self._setup()
        except NodeConfigError:
            self.destroy_node()
            raise

    def _setup(self) -> None:
        values = declare_parameters(self)
        try:
            self.config: NodeConfig = config_from_values(values)
            params, self.motorcycle_path = load_motorcycle(self.config["motorcycle_params"])
            self._dispatcher = InputDispatcher(self.config)
        except ParameterError as err:
            raise NodeConfigError(f"motorcycle parameters: {err}") from err
        except AdapterError as err:
            raise NodeConfigError(f"inputs: {err}") from err
        except ValueError as err:  # config_from_values's
            raise NodeConfigError(str(err)) from err
        classes = {i.role: message_class(i.type_name) for i in self.config.inputs}

        self._analyzer = OnlineAnalyzer(params, risk_every=int(self.config["analysis.risk_every"]),
                                        speed_range=self.config.speed_range,
                                        input_sd=self.config.input_sd)
        self._health = HealthMonitor(self.config.thresholds)
        self._level: Level | None = None
        self._estimate: Estimate | None = None
        self._result: CycleResult | None = None
        self._ages: dict[str, float | None] = dict.fromkeys(self._dispatcher.timeouts())
        self._cycles = 0
        self._period_ns = round(1e9 / self.config["rate_hz"])
        self._next_cycle_ns: int | None = None  # t_k of the next cycle (None: no clock yet)
        self._last_cycle_ns = 0
        self._sim_time = False  # the clock follows a /clock (use_sim_time)
        self._stream_clock_ns = 0  # sim time: the last tick of the node's own /clock reader
        self._clock_subscription: Subscription | None = None
        self._next_status_ns: int | None = None  # sim time: when the next status goes out
        self._unreadable_ticks = 0
        self._cycles_late = 0
        self._cycles_dropped = 0
        self._cycle_ms = float("nan")
        self._cycle_ms_max = 0.0
        window = _RATE_WINDOW * self.config["diagnostics_period"]
        self._cycle_meter = RateMeter(window)
        self._input_meters = {role: RateMeter(window) for role in self._ages}
        self._logged_errors: set[tuple[str, str]] = set()
        self._other_types: dict[str, list[str]] = {role: [] for role in self._ages}
        self._publisher_counts: dict[str, int | None] = dict.fromkeys(self._ages)
        self._internal_errors = 0
        self._last_internal_error = ""
        self._last_rejected_change = ""
        self.executor_name = "not spinning yet"  # main() sets it once the executor is chosen

        self._figure_publishers: list[tuple[str, Publisher]] = [
            (field, self.create_publisher(Float64, topic, 10)) for topic, field in FIGURE_TOPICS]
        self._observed_publishers: list[tuple[str, Publisher]] = [
            (field, self.create_publisher(Float64, topic, 10))
            for topic, field in OBSERVED_FIGURE_TOPICS]
        self._diagnostics_publisher = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        qos = input_qos(self.config["qos.reliability"], self.config["qos.depth"])
        # raw: the dispatcher reads fixed-layout messages straight from their CDR bytes (a
        # fraction of the cost of building an rclpy message), the others it deserialises
        self._deserialisers = {role: partial(deserialize_message, message_type=cls)
                               for role, cls in classes.items()}
        self._subscriptions_by_role = {
            i.role: self.create_subscription(
                classes[i.role], i.topic,
                partial(self._guarded, f"{i.role} input", self._on_message, i.role), qos,
                raw=True)
            for i in self.config.inputs}
        self._follow_sim_time(self.get_clock().ros_time_is_active)
        self._cycle_timer = self.create_timer(
            1.0 / self.config["rate_hz"], partial(self._guarded, "cycle timer",
                                                   self._on_cycle_timer))
        self._diagnostics_timer = self.create_timer(
            self.config["diagnostics_period"],
            partial(self._guarded, "diagnostics", self._on_diagnostics_timer))
        self.add_on_set_parameters_callback(self._on_set_parameters)
        inputs = ", ".join(f"{i.role} <- {i.topic} ({normalise_type_name(i.type_name)})"
                           for i in self.config.inputs)
        self.get_logger().info(
            f"inputs: {inputs}; {self.config['qos.reliability']} QoS, depth "
            f"{self.config['qos.depth']}; {self.config['rate_hz']:g} cycles/s; motorcycle "
            f"parameters {self.motorcycle_path}; chatter risk basis: "
            f"{self._analyzer.risk_basis}")

    def _guarded(self, where: str, callback: Any, *args: Any) -> None:
        """Run a callback; an exception does not end the node (see :meth:`_internal_error`)."""
        try:
            callback(*args)
        except Exception as err:  # the node must keep running
            self._internal_error(where, err)

    def _internal_error(self, where: str, err: Exception) -> None:
        """Count an unexpected exception; log it with its traceback once per place and kind."""
        self._internal_errors += 1
        self._last_internal_error = f"{where}: {type(err).__name__}: {err}"
        if self._say_once(("internal", f"{where}: {type(err).__name__}")):
            self.get_logger().error(
                f"unexpected error in the {where} (said once; counted in the diagnostics): "
                f"{type(err).__name__}: {err}\n{traceback.format_exc()}")

    def _say_once(self, key: tuple[str, str]) -> bool:
        """Whether ``key`` is new (and there is room to remember it): log it then."""
        if key in self._logged_errors or len(self._logged_errors) >= _MAX_LOGGED_ERRORS:
            return False
        self._logged_errors.add(key)
        return True

    def _now_ns(self) -> int:
        """The node's clock (ns); on sim time the last tick taken in turn with the inputs."""
        if self._sim_time:
            return self._stream_clock_ns
        return time.time_ns()  # ROS time is the system clock while no /clock overrides it

    def _follow_sim_time(self, active: bool) -> None:
        """Start or stop reading /clock in turn with the inputs as use_sim_time comes and goes.

        Best effort (rosbag2's /clock is) and as deep as the inputs' queues, to keep in step.
        """
        self._sim_time = active
        if active and self._clock_subscription is None:
            self._stream_clock_ns = 0
            self._next_status_ns = None
            self._clock_subscription = self.create_subscription(
                Clock, CLOCK_TOPIC, partial(self._guarded, "clock", self._on_clock),
                input_qos("best_effort", self.config["qos.depth"]), raw=True)
        elif not active and self._clock_subscription is not None:
            self.destroy_subscription(self._clock_subscription)
            self._clock_subscription = None

    def _on_clock(self, raw: bytes) -> None:
        """A /clock tick: the cycles it passes and the periodic status, if due, run now."""
        t_ns = clock_ns(raw)
        if t_ns is None:
            self._unreadable_ticks += 1
            if self._say_once(("clock", "unreadable")):
                self.get_logger().warning(f"a {CLOCK_TOPIC} message of {len(raw)} bytes is "
                                          "not a rosgraph_msgs/Clock: ignored (said once)")
            return
        self._stream_clock_ns = t_ns
        self._run_due_cycles(t_ns)
        period = round(self.config["diagnostics_period"] * 1e9)
        due = self._next_status_ns
        if due is None or t_ns < due - period:  # the first tick, or the clock went back
            self._next_status_ns = t_ns + period
        elif t_ns >= due:
            self._next_status_ns = due + ((t_ns - due) // period + 1) * period
            self._periodic_status(t_ns)

    def _on_message(self, role: str, raw: bytes) -> None:
        now_ns = self._now_ns()
        result = self._dispatcher.feed_raw(role, raw, now_ns, self._deserialisers[role])
        if result.note:
            self.get_logger().info(result.note)
        if result.error:
            if self._say_once((role, result.error)):
                self.get_logger().warning(f"{role} input unreadable (said once): {result.error}")
        elif not result.accepted and self._say_once((role, "rejected")):
            self.get_logger().warning(
                f"{role} input message refused (said once; the diagnostics count them): "
                f"{self._dispatcher.last_problem[role]}")
        if result.reset:
            self._log_reset(f"on the {role} input")

    def _log_reset(self, where: str) -> None:
        est = self._dispatcher.estimator
        self.get_logger().warning(f"time went back {where} ({est.last_reset}): the estimator "
                                  f"restarted, reset {est.resets} (a replay looping?)")

    def _check_publisher_types(self) -> None:
        """Find publishers of another type on the input topics: DDS never matches them."""
        for inp in self._dispatcher.inputs:
            subscription = self._subscriptions_by_role[inp.role]
            want = normalise_type_name(inp.type_name)
            try:
                infos = self.get_publishers_info_by_topic(subscription.topic_name)
            except Exception:  # a graph query failing (shutting down) is no news
                continue
            types = [normalise_type_name(i.topic_type) for i in infos]
            others = sorted(set(types) - {want})
            self._publisher_counts[inp.role] = types.count(want)
            self._other_types[inp.role] = others
            for other in others:
                if self._say_once((inp.role, f"type {other}")):
                    self.get_logger().warning(
                        f"{inp.role} input: a publisher of {other} on "
                        f"{subscription.topic_name}, which is read as {want}: its messages "
                        "are never delivered (said once)")

    def _input_notes(self) -> dict[str, str]:
        """Role -> what is known to be wrong with it, for a STALE message."""
        timeouts = self._dispatcher.timeouts()
        notes = {}
        for role in self._ages:
            parts = [self._dispatcher.problem(role, timeouts.get(role))]
            if self._other_types[role]:
                topic = self._subscriptions_by_role[role].topic_name
                parts.append(f"publisher of {', '.join(self._other_types[role])} on {topic}, "
                             "not the type it is read as")
            notes[role] = "; ".join(p for p in parts if p)
        return notes

    def _on_cycle_timer(self) -> None:
        active = self.get_clock().ros_time_is_active
        if active != self._sim_time:
            self._follow_sim_time(active)
        if active:
            return  # the /clock ticks run the cycles (_on_clock)
        self._next_cycle_ns = None  # sim time, if it comes back, starts a grid afresh
        now_ns = self._now_ns()
        self._guarded("cycle", self._cycle, now_ns)
        self._last_cycle_ns = now_ns

    def _run_due_cycles(self, now_ns: int) -> None:
        """Sim time: run, in order and each at its own t_k, every cycle with t_k <= ``now_ns``."""
        t_k = self._next_cycle_ns
        if t_k is not None and self._last_cycle_ns <= now_ns < t_k:
            return  # none due: what nearly every tick finds
        if now_ns <= 0:
            return  # a /clock at zero (rclpy's 'not set yet'): no time to run a cycle at
        if t_k is None or now_ns < self._last_cycle_ns:
            t_k = now_ns  # the first reading, or the clock went back: the grid starts here
        period = self._period_ns
        due = (now_ns - t_k) // period + 1
        keep = max(1, round(CATCH_UP_S * 1e9 / period))
        if due > keep:  # a stall or a clock jump: running them all would only fall further back
            self._cycles_dropped += due - keep
            t_k += (due - keep) * period
        while t_k <= now_ns:
            if now_ns - t_k >= period:
                self._cycles_late += 1
            self._guarded("cycle", self._cycle, t_k)  # a fault in it must not lose the input
            self._last_cycle_ns = t_k
            t_k += period
        self._next_cycle_ns = t_k

    def _cycle(self, t_ns: int) -> None:
        """The analysis cycle at ``t_ns``: estimate, model, health, figures, a level change."""
        start = time.perf_counter()
        if self._dispatcher.estimator.follow_clock(t_ns):
            self._log_reset("on the node's clock")
        dispatcher = self._dispatcher
        estimate = dispatcher.estimator.estimate(t_ns)
        try:
            observed = dispatcher.mode_estimator.estimate(t_ns)
        except Exception as err:  # an unforeseen estimator failure is a status too
            self._internal_error("mode estimator", err)
            observed = ObservedMode.unusable(f"internal error: {type(err).__name__}: {err}")
        try:
            result = self._analyzer.cycle(estimate, observed)
        except Exception as err:  # an unforeseen model failure is a status too
            self._internal_error("analysis", err)
            result = CycleResult("solver_failed", f"internal error: {type(err).__name__}: {err}",
                                 observed=observed)
        ages = dispatcher.ages(estimate)
        level, message = self._health.update(result, ages, dispatcher.timeouts(),
                                             self._input_notes(), dispatcher.faults(), t_ns)
        for field, publisher in self._figure_publishers:
            publisher.publish(float64_cdr(float(getattr(result, field))))  # no msg object
        for field, publisher in self._observed_publishers:
            publisher.publish(float64_cdr(float(getattr(observed, field))))
        self._estimate, self._result, self._ages = estimate, result, ages
        self._cycles += 1
        if level != self._level:
            self._level = level
            self._log_level(level, message)
            self._publish_diagnostics(t_ns)  # stamped with the cycle that changed it
        try:
            self._analyzer.finish()  # the risk band's refresh, now that the figures are out
        except Exception as err:
            self._internal_error("analysis", err)
        self._cycle_ms = (time.perf_counter() - start) * 1e3
        self._cycle_ms_max = max(self._cycle_ms_max, self._cycle_ms)

    def _log_level(self, level: Level, message: str) -> None:
        """Log a level change (rclpy wants one call site per severity)."""
        text = f"{level.name}: {message}"
        if level == Level.OK:
            self.get_logger().info(text)
        elif level == Level.ERROR:
            self.get_logger().error(text)
        else:
            self.get_logger().warning(text)

    def _on_diagnostics_timer(self) -> None:
        self._check_publisher_types()
        if not self._sim_time:  # on sim time the /clock ticks publish it (_on_clock)
            self._periodic_status(self._now_ns())

    def _periodic_status(self, now_ns: int) -> None:
        self._cycle_meter.update(self._cycles, now_ns)
        for role, meter in self._input_meters.items():
            meter.update(self._dispatcher.received.get(role, 0), now_ns)
        self._publish_diagnostics(now_ns)
        self._cycle_ms_max = 0.0

    def _publish_diagnostics(self, stamp_ns: int) -> None:
        d = self._dispatcher
        extra = {
            "analysis cycle rate (Hz)": repr(self._cycle_meter.rate_hz),
            "analysis cycle time (ms)": repr(self._cycle_ms),
            "analysis cycle time max (ms)": repr(self._cycle_ms_max),
            "analysis cycles": str(self._cycles),
            "analysis cycles run late": str(self._cycles_late),
            "analysis cycles dropped": str(self._cycles_dropped),
            "unreadable clock messages": str(self._unreadable_ticks),
            "motorcycle parameters": str(self.motorcycle_path),
            "executor": self.executor_name,
            "estimator resets": str(d.estimator.resets),
            "estimator gap restarts": str(d.estimator.gap_restarts),
            "estimator out-of-order samples": str(d.estimator.rejected_out_of_order),
            "estimator last reset": d.estimator.last_reset or "none",
            "last rejected parameter change": self._last_rejected_change or "none",
            "internal errors": str(self._internal_errors),
            "last internal error": self._last_internal_error or "none",
        }
        for role in self._input_meters:
            extra[f"{role} input messages"] = str(d.received.get(role, 0))
            extra[f"{role} input unreadable messages"] = str(d.unreadable.get(role, 0))
            extra[f"{role} input rejected messages"] = str(d.rejected.get(role, 0))
            for kind, n in d.rejected_by[role].items():
                extra[f"{role} input rejected messages ({REJECTION_LABELS[kind]})"] = str(n)
            extra[f"{role} input outliers replaced"] = str(d.outliers[role])
            extra[f"{role} input faulty"] = d.faulty(role) or "no"
            extra[f"{role} input future-stamped messages"] = str(d.future_stamped.get(role, 0))
            extra[f"{role} input last problem"] = d.last_problem.get(role) or "none"
            count = self._publisher_counts.get(role)
            extra[f"{role} input publishers"] = "unknown" if count is None else str(count)
            extra[f"{role} input other-type publishers"] = \
                ", ".join(self._other_types.get(role, ())) or "none"
        rates = {role: meter.rate_hz for role, meter in self._input_meters.items()}
        key_values = driveline_key_values(self._result, self._estimate, self._ages, rates, extra)
        stamp = Time(nanoseconds=stamp_ns, clock_type=self.get_clock().clock_type).to_msg()
        self._diagnostics_publisher.publish(diagnostic_array(
            stamp, self._health.level, self._health.message,
            self.config["hardware_id"], key_values))

    def _on_set_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        """Validate a change as a whole; apply it only if every value is good."""
        changes = {p.name: p.value for p in parameters if p.name in PARAMETER_NAMES}
        if not changes:
            return SetParametersResult(successful=True)
        try:
            config = config_from_values({**self.config.values, **changes})
            loaded = None
            if "motorcycle_params" in changes:  # the same path again reloads the file
                loaded = load_motorcycle(config["motorcycle_params"])
        except (ValueError, ParameterError) as err:
            self._last_rejected_change = f"{', '.join(changes)}: {err}"
            self.get_logger().warning(f"parameter change rejected, nothing changed: "
                                      f"{self._last_rejected_change}")
            return SetParametersResult(successful=False, reason=str(err))
        self._apply(config, loaded)
        self.get_logger().info("parameters changed: " + ", ".join(
            f"{name} = {value!r}" for name, value in changes.items()))
        return SetParametersResult(successful=True)

    def _apply(self, config: NodeConfig,
               loaded: tuple[MotorcycleParameters, Path] | None) -> None:
        old, self.config = self.config, config
        if loaded is not None:
            self._analyzer.set_parameters(loaded[0])
            self.motorcycle_path = loaded[1]
            self.get_logger().info(f"motorcycle parameters loaded from {loaded[1]}")
        self._analyzer.risk_every = max(1, int(config["analysis.risk_every"]))
        self._analyzer.speed_range = config.speed_range
        if config.input_sd != old.input_sd:
            self._analyzer.set_input_sd(config.input_sd)
        self._health.thresholds = config.thresholds
        if config.inputs != old.inputs or config.gate != old.gate \
                or config["limits.faulty_after"] != old["limits.faulty_after"]:
            kept = self._dispatcher
            self._dispatcher = InputDispatcher(config, estimator=kept.estimator)
            self._dispatcher.keep_state_of(kept)
        if config["rate_hz"] != old["rate_hz"]:
            self._period_ns = round(1e9 / config["rate_hz"])
            self._cycle_timer.timer_period_ns = self._period_ns
        if config["diagnostics_period"] != old["diagnostics_period"]:
            self._diagnostics_timer.timer_period_ns = round(1e9 * config["diagnostics_period"])
            for meter in (self._cycle_meter, *self._input_meters.values()):
                meter.min_window_s = _RATE_WINDOW * config["diagnostics_period"]


def _argument_parser() -> argparse.ArgumentParser:
    lines = [f"  {s.name} (default {s.default!r}): {s.description}" for s in PARAMETERS]
    return argparse.ArgumentParser(
        prog="chatter_monitor_node",
        usage="chatter_monitor_node [-h] [--ros-args -p NAME:=VALUE ... --params-file FILE]",
        description="Online chatter-risk monitor: subscribes to the motorcycle's speed, IMU, "
                    "rear suspension and rear tyre force, publishes the driveline mode's "
                    "figures and /diagnostics.",
        epilog="parameters (ROS 2, e.g. --ros-args --params-file config/chatter_monitor.yaml):\n"
               + "\n".join(lines),
        formatter_class=argparse.RawDescriptionHelpFormatter)


def main(args: list[str] | None = None) -> int:
    """Run the node until SIGINT or SIGTERM; return the exit status (0, or 2: cannot start)."""
    argv = list(sys.argv if args is None else args)
    _argument_parser().parse_args(remove_ros_args(args=argv)[1:])
    stop = threading.Event()
    received: list[int] = []

    def request_stop(signum: int, frame: object) -> None:
        received.append(signum)
        stop.set()

    previous = {s: signal.signal(s, request_stop) for s in (signal.SIGINT, signal.SIGTERM)}
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    try:
        try:
            node = ChatterMonitorNode()
        except NodeConfigError as err:
            get_logger(NODE_NAME).fatal(f"cannot start: {err}")
            return 2
        choice = None
        try:
            choice = make_executor(node, node.config["executor"])
            node.executor_name = choice.name
            node.get_logger().info(f"spinning with the {choice.name} executor: {choice.reason}")
            # A full garbage collection walks every tracked object, and after start-up (rclpy,
            # numpy, scipy, the model) they are many enough for a pause longer than a cycle.
            # They live as long as the node does, so the collector is told to leave them alone.
            gc.collect()
            gc.freeze()
            spin_until(choice.executor, stop)
            if received:
                node.get_logger().info(f"{signal.Signals(received[0]).name}: stopping")
        except ExternalShutdownException:
            pass
        finally:
            if choice is not None:
                choice.executor.shutdown(timeout_sec=1.0)
            node.destroy_node()
    finally:
        rclpy.try_shutdown()
        for s, handler in previous.items():
            signal.signal(s, handler)
    return 0


if __name__ == "__main__":
    sys.exit(main())
