"""A silent input on the installed chatter_monitor_node over real DDS: it goes stale, and when
it comes back after longer than the estimator's settling time its channels restart and the
cycles are ``settling`` (no figures) before the verdict returns; the session start settles
the same way.

No timing is asserted: every wait is a bounded poll with a generous timeout.
"""

from __future__ import annotations

import math

import pytest
from node_harness import DISCOVERY_TIMEOUT_S, Feeder, with_yaw_rate

OK, WARN, ERROR, STALE = 0, 1, 2, 3
WAIT_S = 30.0
FAST = {"rate_hz": 20.0, "diagnostics_period": 0.2}


@pytest.fixture
def op(region, params):
    return with_yaw_rate(region.points[0], params)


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
