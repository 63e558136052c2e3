"""Smoke tests of ``make bench`` (no timing assertions: the figures are the bench's job)."""

import itertools
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import bench
from bench import runner
from bench.common import PartUnavailable, Row, Settings, trajectory

REPO = Path(__file__).resolve().parents[2]

REQUIRED = (
    "online_ratio", "online_full_ratio", "batched_ratio_to_eigvals",
    "bag_ratio_to_rosbags_read", "bag_realtime_factor", "bag_memory_ratio_30_to_1",
    "node_messages_lost", "node_missed_cycles", "node_latency_p99_ms",
    "node_cpu_ratio_to_bare", "node_rss_growth_mb",
)


def _last_json(text):
    lines = [ln for ln in text.splitlines() if ln.strip()]
    return json.loads(lines[-1])


def _children_of(pid):
    """Live processes whose parent is ``pid``."""
    out = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                stat = f.read()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()
        if fields[0] != "Z" and int(fields[1]) == pid:
            out.append(int(entry))
    return out


def test_quick_run_ends_with_one_json_line_holding_every_figure(capsys):
    # processes other tests started and the OS has not reaped yet are not the bench's
    before = set(_children_of(os.getpid()))
    assert runner.main(["--quick"]) == 0
    out = capsys.readouterr().out
    record = _last_json(out)
    for key in REQUIRED:
        assert key in record
    for key in ("online_ratio", "online_full_ratio", "batched_ratio_to_eigvals",
                "online_share_at_100hz_percent", "bag_ratio_to_rosbags_read",
                "bag_realtime_factor", "bag_memory_ratio_30_to_1", "node_latency_p99_ms",
                "node_cpu_ratio_to_bare"):
        assert record[key] > 0.0, key
    for key in ("node_messages_lost", "node_missed_cycles"):
        assert isinstance(record[key], int)
    assert record["unavailable"] == {}
    assert isinstance(record["goals_met"], dict)
    assert "of the cycle period" in out
    assert "online path" in out  # the table
    # every process the bench started has been ended
    assert set(_children_of(os.getpid())) - before == set()


def test_every_part_declares_its_figures_and_rows():
    keys = set()
    for name in bench.PARTS:
        module = runner._load(name)
        assert module.TITLE
        assert module.KEYS
        assert {r.key for r in module.ROWS} >= set(module.KEYS)
        assert callable(module.run)
        keys |= set(module.KEYS)
    assert keys >= set(REQUIRED)


def test_a_failing_part_is_reported_and_the_others_still_run(monkeypatch, capsys):
    from bench import bag_analysis

    def broken(settings=None):
        raise RuntimeError("boom")

    monkeypatch.setattr(bag_analysis, "run", broken)
    assert runner.main(["--quick", "--parts", "bag_analysis,batched"]) == 1
    record = _last_json(capsys.readouterr().out)
    assert record["unavailable"]["bag_analysis"] == "failed: RuntimeError: boom"
    assert record["bag_realtime_factor"] is None
    assert record["batched_ratio_to_eigvals"] > 0.0


def test_unknown_parts_are_refused():
    with pytest.raises(SystemExit):
        runner.main(["--parts", "online,nope"])


def test_part_unavailable_carries_its_reason(monkeypatch):
    from bench import node

    def unavailable(settings=None):
        raise PartUnavailable("not here")

    monkeypatch.setattr(node, "run", unavailable)
    figures, missing, _ = runner.collect(["node"], Settings(quick=True))
    assert figures["node_rss_growth_mb"] is None
    assert missing["node"] == "not here"
    assert issubclass(PartUnavailable, Exception)


def test_goal_rows():
    assert Row("x", "x", goal="<= 5").met(4.9) is True
    assert Row("x", "x", goal="<= 5").met(5.1) is False
    assert Row("x", "x", goal=">= 0.7").met(0.69) is False
    assert Row("x", "x", goal="== 0").met(0) is True
    assert Row("x", "x").met(1.0) is None
    assert Row("x", "x", goal="< 5").met(None) is None


def test_trajectory_interpolates_the_region_cycle_by_cycle(params, region):
    traj = trajectory(region.points, rate_hz=100.0)
    assert len(traj) == 120
    assert traj[0] == region.points[0]
    assert traj[-1].speed == pytest.approx(region.points[-1].speed)
    speeds = [op.speed for op in traj]
    assert all(b <= a for a, b in itertools.pairwise(speeds))


def test_python_m_runs_the_bench():
    done = subprocess.run([sys.executable, "-m", "bench", "--quick", "--parts", "node"],
                          cwd=REPO, capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stderr
    record = _last_json(done.stdout)
    assert record["unavailable"] == {}
    assert record["node_messages_sent"] > 0
    assert record["node_executor"] in ("events", "single_threaded")
