"""The bag analysis: ``chatter_analyze BAG`` against reading the bag with rosbags alone.

The sessions: 30 minutes and 1 minute tiled from the bundled ``braking_turn_chatter``
(:mod:`bench.longbag`; cached under ``out/bench/bags/``). Each command runs in a fresh
process, one after the other in the same run: the floor, :mod:`bench.bagread` (reading and
deserialising every message with rosbags, keeping nothing), and the whole
``chatter_analyze BAG --out DIR``, report, figures and results bag included. Wall times are
whole processes, start-up included; peak memory is the VmHWM of the command's processes as
polled from /proc while they run, summed (``Measured.tree_peak_kb``). ``--quick`` uses 24 s
and 12 s sessions.
"""

from __future__ import annotations

import json
import shutil
import sys
import tempfile
from pathlib import Path
from typing import Any

from bench.common import PartUnavailable, Row, Settings
from bench.longbag import CACHE_DIR, SOURCE_BAG, tiled_bag
from bench.procs import Measured, ros_env, run_measured

__all__ = ["KEYS", "ROWS", "TITLE", "run"]

TITLE = "bag analysis against a bare rosbags read"
KEYS = ("bag_ratio_to_rosbags_read", "bag_realtime_factor", "bag_memory_ratio_30_to_1")
ROWS = (
    Row("bag_long_duration_s", "long session (tiled, see longbag.py)", "s"),
    Row("bag_long_messages", "  messages in it", ""),
    Row("bag_floor_read_s", "floor: rosbags read + deserialise, whole process", "s"),
    Row("bag_floor_messages_per_s", "  messages per second (its read loop)", "1/s"),
    Row("bag_analysis_s", "chatter_analyze on the long session, whole process", "s"),
    Row("bag_analysis_pipeline_s", "  of which the pipeline (summary wall_time_s)", "s"),
    Row("bag_ratio_to_rosbags_read", "analysis / bare rosbags read", "x", "<= 0.8"),
    Row("bag_realtime_factor", "session duration / analysis wall time", "x"),
    Row("bag_analysis_peak_mb_long", "analysis peak RSS, long session", "MB"),
    Row("bag_analysis_reader_peak_mb_long", "  of its main process (its VmHWM)", "MB"),
    Row("bag_analysis_peak_mb_short", "analysis peak RSS, 1-min session", "MB"),
    Row("bag_floor_peak_mb_long", "bare read peak RSS, long session", "MB"),
    Row("bag_memory_ratio_to_rosbags_read", "analysis peak RSS / bare read's, long session",
        "x", "<= 3"),
    Row("bag_memory_ratio_30_to_1", "peak memory, 30-min session / 1-min session", "x",
        "<= 1.5"),
)

_TIMEOUT_S = 1200.0


def _analyse(bag: Any, out_dir: Any, *options: str) -> Measured:
    m = run_measured([sys.executable, "-m", "chatter_monitor.cli.analyze", str(bag), "--out",
                      str(out_dir), *options], env=ros_env(), timeout_s=_TIMEOUT_S)
    if m.returncode != 0:
        raise RuntimeError(f"chatter_analyze {bag} exited {m.returncode}: {m.stderr[-2000:]}")
    return m


def _read(bag: Any) -> tuple[Measured, dict[str, Any]]:
    m = run_measured([sys.executable, "-m", "bench.bagread", str(bag)],
                     env=ros_env(), timeout_s=_TIMEOUT_S)
    if m.returncode != 0:
        raise RuntimeError(f"bare read of {bag} exited {m.returncode}: {m.stderr[-2000:]}")
    return m, json.loads(m.stdout.strip().splitlines()[-1])


def run(settings: Settings | None = None) -> dict[str, Any]:
    """Measure the bag figures (see the module docstring)."""
    settings = settings or Settings()
    if not (SOURCE_BAG / "metadata.yaml").is_file():
        raise PartUnavailable(f"the bundled session {SOURCE_BAG} is missing (make bags)")
    long_s = float(settings.scale(1800, 24))
    short_s = float(settings.scale(60, 12))
    long_bag = tiled_bag(long_s, log=sys.stderr)
    short_bag = tiled_bag(short_s, log=sys.stderr)
    work = tempfile.mkdtemp(prefix="analyze_", dir=CACHE_DIR.parent)
    try:
        short = _analyse(short_bag, f"{work}/short")
        floor, read = _read(long_bag)
        analysis = _analyse(long_bag, f"{work}/long")
        summary = json.loads((Path(work) / "long" / "summary.json").read_text())
    finally:
        shutil.rmtree(work, ignore_errors=True)
    duration = float(summary["bag"]["duration_s"])
    return {
        "bag_long_duration_s": duration,
        "bag_long_messages": read["messages"],
        "bag_floor_read_s": floor.wall_s,
        "bag_floor_messages_per_s": read["messages_per_s"],
        "bag_analysis_s": analysis.wall_s,
        "bag_analysis_pipeline_s": summary.get("wall_time_s"),
        "bag_ratio_to_rosbags_read": analysis.wall_s / floor.wall_s,
        "bag_realtime_factor": duration / analysis.wall_s,
        "bag_analysis_peak_mb_long": analysis.tree_peak_kb / 1024.0,
        "bag_analysis_reader_peak_mb_long": analysis.max_rss_kb / 1024.0,
        "bag_analysis_peak_mb_short": short.tree_peak_kb / 1024.0,
        "bag_floor_peak_mb_long": floor.max_rss_kb / 1024.0,
        "bag_memory_ratio_to_rosbags_read": analysis.tree_peak_kb / floor.max_rss_kb,
        "bag_memory_ratio_30_to_1": analysis.tree_peak_kb / short.tree_peak_kb,
        "bag_analysis_cpu_s": analysis.user_s + analysis.system_s,
        "bag_floor_cpu_s": floor.user_s + floor.system_s,
    }
