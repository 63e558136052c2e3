"""A bag replayed through the live node, and what the node published.

The installed ``chatter_monitor_node`` (sim time, reliable inputs) and ``chatter_replay`` run
as subprocesses; rclpy (imported only in :func:`run_live`) records the node's /diagnostics.
"""

from __future__ import annotations

import contextlib
import itertools
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

if TYPE_CHECKING:
    from collections.abc import Sequence

__all__ = ["LiveDiagnostic", "LiveRun", "executable", "run_live", "stop_process"]

_NODE = "chatter_monitor_node"
_REPLAY = "chatter_replay"
INPUT_TOPICS = ("/vehicle/speed", "/vehicle/imu", "/rear_suspension/joint_states",
                "/rear_tyre/wrench")


class LiveDiagnostic(NamedTuple):
    """One /diagnostics message from the node."""

    t_ns: int
    """header stamp: the node's (sim) clock"""
    level: int
    message: str
    values: dict[str, str]


@dataclass
class LiveRun:
    """What the node published while the bag played."""

    diagnostics: list[LiveDiagnostic] = field(default_factory=list)
    node_log: str = ""
    replay_output: str = ""
    replay_exit: int | None = None
    node_exit: int | None = None

    def level_changes(self) -> list[LiveDiagnostic]:
        """The diagnostics whose level differs from the previous one's (the first too)."""
        return [next(same) for _, same in itertools.groupby(self.diagnostics,
                                                          key=lambda d: d.level)]


def executable(name: str) -> Path:
    """An installed executable: ``lib/chatter_monitor/`` of the ament prefix, the venv, PATH."""
    prefixes = []
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_prefix

        prefixes.append(Path(get_package_prefix("chatter_monitor")))
    except (ImportError, PackageNotFoundError, OSError):  # OSError: no AMENT_PREFIX_PATH
        pass
    prefixes.append(Path(sys.prefix))
    for prefix in prefixes:
        candidate = prefix / "lib" / "chatter_monitor" / name
        if candidate.exists():
            return candidate
    found = shutil.which(name)
    if found is None:
        raise FileNotFoundError(f"{name} is not installed (make venv)")
    return Path(found)


def stop_process(proc: subprocess.Popen[Any], grace_s: float = 5.0) -> int:
    """SIGINT, then SIGKILL if it has not ended after ``grace_s``; returns its exit code."""
    if proc.poll() is None:
        with contextlib.suppress(ProcessLookupError):  # it ended since the poll
            proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=grace_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=grace_s)
    return int(proc.returncode)


def run_live(
    bag: str | Path,
    *,
    params_file: str | Path | None = None,
    rate: float = 0.5,
    duration_s: float | None = None,
    replay_args: Sequence[str] = (),
    timeout_s: float = 180.0,
) -> LiveRun:
    """Play ``bag`` into a fresh node and return what it published on /diagnostics.

    ``replay_args`` go to chatter_replay (``--loop``); a replay still running after
    ``timeout_s`` is stopped (SIGINT), which is how a looping one ends.
    """
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    run = LiveRun()
    context = rclpy.Context()
    rclpy.init(context=context)
    node_out = tempfile.TemporaryFile("w+")  # noqa: SIM115 (closed below)
    replay_out = tempfile.TemporaryFile("w+")  # noqa: SIM115
    node_proc: subprocess.Popen[str] | None = None
    try:
        listener = rclpy.create_node("chatter_live_listener", context=context)

        def on_msg(msg: Any) -> None:
            st = msg.status[0]
            level = st.level[0] if isinstance(st.level, (bytes, bytearray)) else int(st.level)
            run.diagnostics.append(LiveDiagnostic(
                msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec, int(level),
                st.message, {kv.key: kv.value for kv in st.values}))

        listener.create_subscription(
            DiagnosticArray, "/diagnostics", on_msg,
            QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10000,
                       reliability=ReliabilityPolicy.RELIABLE))
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(listener)
        cmd = [str(executable(_NODE)), "--ros-args", "-p", "use_sim_time:=true",
               "-p", "qos.reliability:=reliable", "-p", "qos.depth:=1000"]
        if params_file is not None:
            cmd += ["-p", f"motorcycle_params:={params_file}"]
        node_proc = subprocess.Popen(cmd, stdout=node_out, stderr=subprocess.STDOUT, text=True)
        deadline = time.monotonic() + min(60.0, timeout_s)
        ready = False
        while not ready and node_proc.poll() is None and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
            ready = (all(listener.count_subscribers(t) >= 1 for t in INPUT_TOPICS)
                     and listener.count_publishers("/diagnostics") >= 1)
        if ready:
            replay_cmd = [str(executable(_REPLAY)), str(bag), "--rate", repr(rate),
                          "--wait-for", *INPUT_TOPICS, "/clock"]
            if duration_s is not None:
                replay_cmd += ["--duration", repr(duration_s)]
            replay_cmd += list(replay_args)
            replay = subprocess.Popen(replay_cmd, stdout=replay_out, stderr=subprocess.STDOUT,
                                      text=True)
            try:
                end = time.monotonic() + timeout_s
                while replay.poll() is None and time.monotonic() < end:
                    executor.spin_once(timeout_sec=0.05)
            finally:
                run.replay_exit = stop_process(replay)
            settle = time.monotonic() + 1.5  # the last cycles' diagnostics
            while time.monotonic() < settle:
                executor.spin_once(timeout_sec=0.05)
        elif node_proc.poll() is None:
            raise TimeoutError(f"{_NODE} did not subscribe to its inputs within 60 s")
        executor.shutdown()
        listener.destroy_node()
    finally:
        if node_proc is not None:
            run.node_exit = stop_process(node_proc)
        for f, attr in ((node_out, "node_log"), (replay_out, "replay_output")):
            f.seek(0)
            setattr(run, attr, f.read())
            f.close()
        rclpy.try_shutdown(context=context)
    return run
