"""A silent input on the installed chatter_monitor_node over real DDS: it goes stale, and when
it comes back after longer than the estimator's settling time its channels restart and the
cycles are ``settling`` (no figures) before the verdict returns; the session start settles
the same way. A bag with a lost span, replayed into the node, settles where the offline
analysis does.

No timing is asserted: every wait is a bounded poll with a generous timeout.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from node_harness import DISCOVERY_TIMEOUT_S, Feeder, stable_point, with_yaw_rate
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from chatter_monitor.bag import AnalysisSettings, run_session
from chatter_monitor.bag.end_to_end import write_parameters
from chatter_monitor.bag.live import executable, run_live

OK, WARN, ERROR, STALE = 0, 1, 2, 3
WAIT_S = 30.0
FAST = {"rate_hz": 20.0, "diagnostics_period": 0.2}


@pytest.fixture
def op(region, params):
    return with_yaw_rate(stable_point(region), params)


def _first(ros, predicate, since, what, timeout=WAIT_S):
    return ros.wait_for(lambda: next((d for d in ros.diagnostics_since(since) if predicate(d)),
                                     None), timeout, what)


def test_an_input_silent_for_longer_than_the_settling_time_restarts_and_settles(
        ros, start_node, op):
    node = start_node(FAST)
    feeder = Feeder(ros, op)
    first = _first(ros, lambda d: d.values.get("cycle status") == "settling", 0,
                   "the session start settling", timeout=DISCOVERY_TIMEOUT_S)
    assert first.level == WARN
    assert "started: its filters need 0.92 s of data to settle" in first.values["cycle reason"]
    assert math.isnan(first.number("speed margin (m/s)"))
    ros.wait_for_level(OK, timeout=DISCOVERY_TIMEOUT_S)

    since = len(ros.diagnostics_since(0))
    feeder.paused.add("tyre_force")
    stale = ros.wait_for_level(STALE, since=since)
    assert "tyre_force" in stale.message
    # silent for well over the settling time (by the inputs' age), then heard again
    _first(ros, lambda d: d.level == STALE and d.number("tyre_force input age (s)") > 1.5,
           since, "the tyre force silent for 1.5 s")
    since = len(ros.diagnostics_since(0))
    feeder.paused.clear()
    settling = _first(ros, lambda d: d.values.get("cycle status") == "settling", since,
                      "the cycles settling after the gap")
    reason = settling.values["cycle reason"]
    assert reason.split()[0] in ("fx", "fy", "fz"), reason
    assert "restarted after a" in reason, reason
    assert settling.level == WARN
    assert int(settling.values["estimator gap restarts"]) == 3  # fx, fy, fz; nothing else
    assert int(settling.values["estimator resets"]) == 0
    assert "no sample for" in settling.values["estimator last reset"]
    ok = ros.wait_for_level(OK, since=since)
    assert ok.values["cycle status"] == "ok"
    assert math.isfinite(ok.number("speed margin (m/s)"))
    assert node.stop() == 0, node.log
    assert "WARN: settling: fz restarted after a" in node.log, node.log


def _without_span(source: Path, target: Path, start_s: float, end_s: float) -> Path:
    """``source`` rewritten by rosbags without the messages logged ``start_s``-``end_s``."""
    store = get_typestore(Stores.ROS2_JAZZY)
    with AnyReader([source], default_typestore=store) as reader:
        conns = [(c.id, c.topic, c.msgtype) for c in reader.connections]
        messages = [(c.id, int(t), bytes(raw)) for c, t, raw in reader.messages()]
    t0 = messages[0][1]
    with Writer(target, version=8, storage_plugin=StoragePlugin.MCAP) as writer:
        out = {cid: writer.add_connection(topic, msgtype, typestore=store)
               for cid, topic, msgtype in conns}
        for cid, t, raw in messages:
            if not start_s <= (t - t0) * 1e-9 < end_s:
                writer.write(out[cid], t, raw)
    return target


def test_a_bag_with_a_lost_span_replayed_settles_where_the_offline_analysis_does(
        tmp_path, domain_id, monkeypatch):
    """The bundled chatter session without 7.30-8.76 s (all topics), replayed into the
    installed node at half speed and analysed offline: the same level changes at the same
    cycles, the settling after the gap, and the same restarts counted."""
    source = Path(__file__).resolve().parents[2] / "bags" / "braking_turn_chatter"
    if not (source / "metadata.yaml").is_file():
        pytest.skip("bundled bag missing (make bags)")
    try:
        executable("chatter_monitor_node")
    except FileNotFoundError:
        pytest.skip("chatter_monitor_node is not installed")
    monkeypatch.setenv("ROS_DOMAIN_ID", str(domain_id))  # the replay and node: leased too
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    bag = _without_span(source, tmp_path / "lost_span", 7.30, 8.76)
    run = run_session(bag, AnalysisSettings.load())
    params = tmp_path / "motorcycle_parameters.yaml"
    assert write_parameters(params, run.parameters)
    live = run_live(bag, params_file=params, rate=0.5, timeout_s=120.0)
    assert live.replay_exit == 0, live.replay_output
    assert live.node_exit == 0, live.node_log[-3000:]
    expected = [(c.t_ns, int(c.after), c.message) for c in run.level_changes]
    got = [(d.t_ns, d.level, d.message) for d in live.level_changes()
           if d.t_ns >= run.rows[0].t_ns]
    assert [g[:2] for g in got] == [e[:2] for e in expected], (got, expected)
    # after the gap the estimator restarts and the cycles settle; the chatter the data showed
    # until the gap is held through it (the observed mode's window refills), so the level
    # stays ERROR and the settling is in the cycle's status
    settling = [d for d in live.diagnostics
                if "restarted after a" in d.values.get("cycle reason", "")]
    assert settling, got
    assert all(d.values["cycle status"] == "settling" for d in settling)
    held = [t for t, _, m in got if m.startswith("chatter observed (held: ")]
    assert held, got
    assert held[0] >= settling[0].t_ns - 1_000_000_000, got
    assert int(live.diagnostics[-1].values["estimator gap restarts"]) == \
        run.estimator_gap_restarts == 7
