"""The live node under a 4 x 1 kHz load, against bare rclpy subscribers (docs/performance.md).

Three sessions, each in a ROS domain of its own: ``bare_events`` and ``bare_single_threaded``
(:mod:`bench.baresub`), then ``node`` (:mod:`bench.nodeprobe` at ``rate_hz`` 100, with
``bench.baresub --observe`` noting when its figures arrive), each loaded by :mod:`bench.loadpub`.
The figures are over the load's window (its START to END); latency is from the send stamp of
the newest input the publishing cycle held to the margin's arrival, split at the cycle start;
RSS growth from the end of the warm-up (a sixth of the run, 10 s at most) to the end.
"""

from __future__ import annotations

import json
import math
import select
import sys
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from bench.common import Row, Settings, percentile
from bench.procs import Children, proc_cpu_s, proc_rss_kb, ros_env
from bench.ros_domains import lease_domain_id
from chatter_monitor.bag.live import stop_process
from chatter_monitor.config_paths import config_file

if TYPE_CHECKING:
    import subprocess

__all__ = ["KEYS", "ROWS", "TITLE", "run"]

TITLE = "live node under a 4 x 1 kHz load"
KEYS = ("node_messages_lost", "node_missed_cycles", "node_latency_p99_ms",
        "node_cpu_ratio_to_bare", "node_rss_growth_mb")
ROWS = (
    Row("node_load_seconds", "load on the node (4 inputs x 1 kHz)", "s"),
    Row("node_load_rate_hz", "  achieved rate per input", "Hz"),
    Row("bare_events_cpu_percent", "floor: bare subscriber, EventsExecutor, CPU", "%"),
    Row("bare_events_messages_lost", "  messages lost", ""),
    Row("bare_events_latency_p99_ms", "  input latency p99", "ms"),
    Row("bare_single_threaded_cpu_percent", "bare subscriber, single-threaded, CPU", "%"),
    Row("bare_single_threaded_messages_lost", "  messages lost", ""),
    Row("bare_single_threaded_latency_p99_ms", "  input latency p99", "ms"),
    Row("node_executor", "node: executor", ""),
    Row("node_cpu_percent", "node CPU (of one core)", "%"),
    Row("node_cpu_ratio_to_bare", "node CPU / best bare subscriber's", "x", "<= 1.5"),
    Row("node_messages_lost", "messages lost", "", "== 0"),
    Row("node_missed_cycles", "cycles missed (real_part arrivals vs 100 Hz)", "", "== 0"),
    Row("node_missed_cycles_probe", "  cycles missed (the node's cycle starts)", ""),
    Row("node_cycle_jitter_p99_ms", "cycle period jitter p99", "ms"),
    Row("node_cycle_ms_p50", "cycle time p50", "ms"),
    Row("node_cycle_ms_p99", "cycle time p99", "ms"),
    Row("node_cycle_ms_max", "cycle time, longest", "ms"),
    Row("node_gc_full_collections", "  full garbage collections (generation 2)", ""),
    Row("node_gc_pause_max_ms", "  longest garbage-collection pause", "ms"),
    Row("node_latency_p50_ms", "input to published margin, p50", "ms"),
    Row("node_latency_p99_ms", "input to published margin, p99", "ms", "< 5"),
    Row("node_input_age_at_cycle_p99_ms", "  newest input's age at the cycle start, p99", "ms"),
    Row("node_cycle_to_margin_p99_ms", "  cycle start to the margin's arrival, p99", "ms"),
    Row("node_load_send_gap_p99_ms", "  the load's gap between sends, p99", "ms"),
    Row("node_load_send_gap_max_ms", "  the load's gap between sends, largest", "ms"),
    Row("node_rss_mb", "node RSS after the warm-up", "MB"),
    Row("node_rss_growth_mb", "RSS growth over the run", "MB", "< 5"),
)

RATE_HZ = 1000.0
"""each input's rate"""
NODE_RATE_HZ = 100.0
"""the node's rate_hz"""
_START_TIMEOUT_S = 90.0


class _Lines:
    """A child's stdout, read line by line with deadlines."""

    def __init__(self, proc: subprocess.Popen[Any], name: str, log_dir: Path) -> None:
        self.proc, self.name, self.log_dir = proc, name, log_dir

    def expect(self, word: str, timeout_s: float) -> str:
        """The next line starting with ``word`` (other lines are skipped)."""
        deadline = time.monotonic() + timeout_s
        stream = self.proc.stdout
        assert stream is not None
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise RuntimeError(f"{self.name}: no {word} within {timeout_s:.0f} s"
                                   f"{_log_tail(self.log_dir, self.name)}")
            ready, _, _ = select.select([stream], [], [], min(left, 0.5))
            if not ready and self.proc.poll() is None:
                continue
            line = stream.readline() if ready else ""
            if not line:  # the end of its output: it has exited or is exiting
                self.proc.wait(timeout=5)
                raise RuntimeError(f"{self.name} exited {self.proc.returncode} before "
                                   f"{word}{_log_tail(self.log_dir, self.name)}")
            if line.startswith(word):
                return line


def _log_tail(log_dir: Path, name: str) -> str:
    """': ' and the end of a child's log, to say why it failed ('' without a log)."""
    path = log_dir / f"{name}.log"
    text = path.read_text(errors="replace")[-1500:] if path.exists() else ""
    return f": {text}" if text else ""


def _py(module: str, *args: str) -> list[str]:
    return [sys.executable, "-m", module, *args]


def _session(kind: str, seconds: float, warmup: float, log_dir: Path) -> dict[str, Any]:
    """One subject under the load: its output file, the load's counts, CPU and RSS."""
    out = log_dir / f"{kind}.json"
    obs_out = log_dir / "observer.json"
    with lease_domain_id() as domain, Children(log_dir) as children:
        env = ros_env(domain)
        if kind == "node":
            subject = children.start("node", _py(
                "bench.nodeprobe", "--probe-out", str(out), "--ros-args", "--params-file",
                str(config_file("chatter_monitor.yaml")), "-p", f"rate_hz:={NODE_RATE_HZ!r}"), env)
            observer = _Lines(children.start("observer", _py(
                "bench.baresub", "--observe", "--out", str(obs_out)), env, lines=True),
                "observer", log_dir)
            observer.expect("READY", _START_TIMEOUT_S)
        else:
            executor = kind.removeprefix("bare_")
            subject = children.start(kind, _py("bench.baresub", "--executor",
                                               executor, "--out", str(out)), env)
        load = _Lines(children.start("load", _py(
            "bench.loadpub", "--rate", repr(RATE_HZ), "--duration",
            repr(seconds), "--warmup", repr(warmup)), env, lines=True), "load", log_dir)
        load.expect("READY", _START_TIMEOUT_S)
        load.expect("START", 30.0)
        cpu0, t0 = proc_cpu_s(subject.pid), time.perf_counter()
        load.expect("WARM", warmup + 30.0)
        rss_warm = proc_rss_kb(subject.pid)
        load.expect("END", seconds + 60.0)
        cpu1, t1 = proc_cpu_s(subject.pid), time.perf_counter()
        rss_end = proc_rss_kb(subject.pid)
        sent = json.loads(load.expect("{", 30.0))  # the load's final JSON line
        time.sleep(1.0)  # the last messages in flight
        code = stop_process(subject, 20.0)
        if kind == "node":
            stop_process(observer.proc, 20.0)
    if not out.is_file():
        raise RuntimeError(f"{kind} wrote no results (exit {code}){_log_tail(log_dir, kind)}")
    return {"result": json.loads(out.read_text()),
            "observer": json.loads(obs_out.read_text()) if kind == "node" else None,
            "load": sent, "cpu_share": (cpu1 - cpu0) / (t1 - t0), "rss_warm_kb": rss_warm,
            "rss_end_kb": rss_end, "exit": code}


def _lost(session: dict[str, Any]) -> int:
    sent = session["load"]["sent"]
    received = session["result"]["received"]
    return int(sum(sent.values()) - sum(received.get(role, 0) for role in sent))


def _missed(times_ns: np.ndarray, period_ns: float) -> int:
    """Cycles missing from ``times_ns`` (one per period expected over their span)."""
    if len(times_ns) < 2:
        return 0
    expected = round((times_ns[-1] - times_ns[0]) / period_ns) + 1
    return max(0, int(expected - len(times_ns)))


def _bare_figures(name: str, s: dict[str, Any]) -> dict[str, Any]:
    lat = s["result"]["latency_us"]
    return {f"{name}_cpu_percent": 100.0 * s["cpu_share"],
            f"{name}_messages_lost": _lost(s),
            f"{name}_messages_sent": int(sum(s["load"]["sent"].values())),
            f"{name}_latency_p50_ms": percentile(lat, 50) / 1000.0,
            f"{name}_latency_p99_ms": percentile(lat, 99) / 1000.0}


def _node_figures(s: dict[str, Any]) -> dict[str, Any]:
    r, obs, load = s["result"], s["observer"], s["load"]
    w0, w1 = load["start_ns"], load["end_ns"]
    period = 1e9 / NODE_RATE_HZ
    starts = np.asarray(r["cycle_start_ns"], dtype=np.int64)
    ends = np.asarray(r["cycle_end_ns"], dtype=np.int64)
    newest = np.asarray(r["newest_input_ns"], dtype=np.int64)
    inside = (starts >= w0) & (starts <= w1)
    st, en, nw = starts[inside], ends[inside], newest[inside]
    jitter = np.abs(np.diff(st) - period) * 1e-6
    real = np.asarray(obs["real_part"], dtype=np.int64)
    real = real[(real >= w0) & (real <= w1)]
    margin = np.asarray(obs["speed_margin"], dtype=np.int64)
    margin = margin[(margin >= w0 + period) & (margin <= w1)]
    k = np.searchsorted(starts, margin, side="right") - 1
    ok = (k >= 0) & (newest[np.maximum(k, 0)] > 0)
    latency = (margin[ok] - newest[k[ok]]) * 1e-6
    input_age = (starts[k[ok]] - newest[k[ok]]) * 1e-6  # newest input -> cycle start
    to_arrival = (margin[ok] - starts[k[ok]]) * 1e-6  # cycle start -> margin arrival
    publish = (en - nw)[nw > 0] * 1e-6
    cycle_ms = (en - st) * 1e-6
    pauses = [(gen, dur * 1e-6) for gen, at, dur in r.get("gc_pauses", []) if w0 <= at <= w1]
    return {
        "node_load_seconds": (w1 - w0) * 1e-9,
        "node_load_rate_hz": load["achieved_rate_hz"],
        "node_executor": r.get("executor"),
        "node_cpu_percent": 100.0 * s["cpu_share"],
        "node_messages_lost": _lost(s),
        "node_messages_sent": int(sum(load["sent"].values())),
        "node_missed_cycles": _missed(real, period),
        "node_missed_cycles_probe": _missed(st, period),
        "node_cycles": len(st),
        "node_cycle_jitter_p99_ms": percentile(jitter, 99),
        "node_cycle_ms_p50": percentile(cycle_ms, 50),
        "node_cycle_ms_p99": percentile(cycle_ms, 99),
        "node_cycle_ms_max": float(cycle_ms.max()) if len(cycle_ms) else None,
        "node_gc_full_collections": sum(1 for gen, _ in pauses if gen == 2),
        "node_gc_pause_max_ms": max((ms for _, ms in pauses), default=0.0),
        "node_latency_p50_ms": percentile(latency, 50),
        "node_latency_p99_ms": percentile(latency, 99),
        "node_latency_max_ms": float(latency.max()) if len(latency) else None,
        "node_latency_samples": len(latency),
        "node_publish_latency_p99_ms": percentile(publish, 99),
        "node_input_age_at_cycle_p99_ms": percentile(input_age, 99),
        "node_cycle_to_margin_p99_ms": percentile(to_arrival, 99),
        "node_load_send_gap_p99_ms": load.get("send_gap_p99_ms"),
        "node_load_send_gap_max_ms": load.get("send_gap_max_ms"),
        "node_load_send_gaps_over_2ms": load.get("send_gaps_over_2ms"),
        "node_rss_mb": s["rss_warm_kb"] / 1024.0,
        "node_rss_growth_mb": (s["rss_end_kb"] - s["rss_warm_kb"]) / 1024.0,
        "node_input_rejected": int(sum(r.get("rejected", {}).values())),
        "node_input_unreadable": int(sum(r.get("unreadable", {}).values())),
    }


def run(settings: Settings | None = None) -> dict[str, Any]:
    """Measure the node figures (see the module docstring)."""
    settings = settings or Settings()
    seconds = float(settings.node_seconds) if not settings.quick else 6.0
    bare_seconds = min(60.0, max(20.0, seconds / 3.0)) if not settings.quick else 4.0
    out: dict[str, Any] = {}
    sessions: dict[str, dict[str, Any]] = {}
    with tempfile.TemporaryDirectory(prefix="chatter_bench_node_") as tmp:
        log_dir = Path(tmp)
        plan = (("bare_events", bare_seconds), ("node", seconds),
                ("bare_single_threaded", bare_seconds))
        for kind, length in plan:
            print(f"[bench] node: {kind}, {length:g} s of load ...", file=sys.stderr,
                  flush=True)
            sessions[kind] = _session(kind, length, min(10.0, length / 6.0), log_dir)
    for name in ("bare_events", "bare_single_threaded"):
        out.update(_bare_figures(name, sessions[name]))
    out.update(_node_figures(sessions["node"]))
    best = min(sessions["bare_events"]["cpu_share"], sessions["bare_single_threaded"]["cpu_share"])
    out["node_cpu_ratio_to_bare"] = sessions["node"]["cpu_share"] / best
    out["node_cpu_ratio_to_bare_events"] = (sessions["node"]["cpu_share"]
                                            / sessions["bare_events"]["cpu_share"])
    out["node_seconds_asked"] = seconds
    # a figure without samples (NaN) is null in the JSON line
    return {k: None if isinstance(v, float) and not math.isfinite(v) else v
            for k, v in out.items()}
