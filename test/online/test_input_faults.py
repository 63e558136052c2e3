"""Bad input through the dispatcher and the estimator, without ROS: what is refused, why, and
that time going back restarts the estimator exactly once.

Messages are plain objects read by attribute access, as the adapters read rclpy's.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from chatter_monitor.estimator import CHANNELS, OperatingPointEstimator
from chatter_monitor.health import HealthMonitor, Level
from chatter_monitor.inputs import FUTURE_STAMP_TOLERANCE_S, InputDispatcher
from chatter_monitor.node_config import config_from_values, load_node_config
from chatter_monitor.online import CycleResult

S = 1_000_000_000
NS = SimpleNamespace
T0 = 1_000 * S
OP = {"speed": 40.0, "roll": 0.3, "yaw_rate": 0.07, "swingarm_angle": 0.2,
      "fx": -300.0, "fy": 400.0, "fz": -1200.0}


def _header(stamp_ns):
    sec, nanosec = divmod(int(stamp_ns), S) if stamp_ns else (0, 0)
    return NS(stamp=NS(sec=sec, nanosec=nanosec))


def messages(stamp_ns, **change):
    """The four default inputs' messages for OP (REP-103, as the node receives them)."""
    v = {**OP, **change}
    half = v["roll"] / 2.0
    qx, qw = (math.sin(half), math.cos(half)) if math.isfinite(half) else (half, 1.0)
    return {
        "speed": NS(header=_header(stamp_ns), twist=NS(linear=NS(x=v["speed"]))),
        "roll": NS(header=_header(stamp_ns),
                   orientation=NS(x=qx, y=0.0, z=0.0, w=qw),
                   angular_velocity=NS(z=-v["yaw_rate"])),
        "suspension": NS(header=_header(stamp_ns), name=["swingarm"],
                         position=[v["swingarm_angle"]], velocity=[]),
        "tyre_force": NS(header=_header(stamp_ns),
                         wrench=NS(force=NS(x=v["fx"], y=-v["fy"], z=-v["fz"]))),
    }


def feed_all(d, stamp_ns, receive_ns=None, **change):
    return [d.feed(role, msg, stamp_ns if receive_ns is None else receive_ns)
            for role, msg in messages(stamp_ns, **change).items()]


def run(d, start_ns, seconds, step_ns=10_000_000, **change):
    t = start_ns
    while t < start_ns + seconds * S:
        feed_all(d, t, **change)
        t += step_ns
    return t


@pytest.fixture
def dispatcher():
    return InputDispatcher(load_node_config())


def test_a_non_finite_value_refuses_the_whole_message_and_the_input_goes_stale(dispatcher):
    d = dispatcher
    t = run(d, T0, 1.0)
    fz_before = d.estimator.estimate(t).op.fz
    for value in (math.nan, math.inf, -math.inf):
        result = d.feed("tyre_force", messages(t, fx=value)["tyre_force"], t)
        assert not result.accepted
        t += 10_000_000
    assert d.rejected["tyre_force"] == 3
    assert d.refused_run["tyre_force"] == 3
    assert "fx = -inf is not a finite number" in d.last_problem["tyre_force"]
    # fx's companions were not taken either: fz is as old as fx, so the input goes stale
    t_bad = t
    while t < t_bad + S:
        feed_all(d, t, fx=math.nan)
        t += 10_000_000
    estimate = d.estimator.estimate(t)
    assert estimate.op.fz == fz_before
    ages = d.ages(estimate)
    assert ages["tyre_force"] > 0.5
    assert ages["speed"] < 0.05
    level, message = HealthMonitor().update(
        CycleResult("ok", ""), ages, d.timeouts(),
        {r: d.problem(r, d.timeouts()[r]) for r in ages})
    assert level is Level.STALE
    assert "tyre_force" in message
    assert "refused" in message
    assert "fx = nan is not a finite number" in message
    assert "speed" not in message.split("tyre_force")[0]
    # good data again: taken, the run of refusals over, the input fresh
    run(d, t, 0.1)
    assert d.refused_run["tyre_force"] == 0
    assert d.problem("tyre_force") == ""
    assert d.last_problem["tyre_force"]  # the last problem is still shown


def test_duplicated_and_out_of_order_stamps_are_refused_and_said_why(dispatcher):
    d = dispatcher
    t = run(d, T0, 0.5)
    last = t - 10_000_000
    assert not d.feed("speed", messages(last)["speed"], t).accepted
    assert "stamp repeated (duplicate)" in d.last_problem["speed"]
    assert not d.feed("speed", messages(last - 50_000_000)["speed"], t).accepted
    assert "50.0 ms before its last sample (out of order)" in d.last_problem["speed"]
    assert d.rejected["speed"] == 2
    assert d.estimator.rejected_out_of_order == 2
    assert d.estimator.resets == 0
    assert d.feed("speed", messages(t)["speed"], t).accepted


def test_time_going_back_restarts_once_even_with_old_messages_still_in_flight(dispatcher):
    d = dispatcher
    t_end = run(d, T0, 5.0)
    # the bag loops: the speed input is first to come round; the others' last messages,
    # stamped before the jump, arrive after it
    first = d.feed("speed", messages(T0)["speed"], T0)
    assert first.reset
    assert d.estimator.resets == 1
    assert "time went back" in d.estimator.last_reset
    for role, msg in messages(t_end).items():
        if role != "speed":
            assert not d.feed(role, msg, T0).accepted
    assert "left over from before time went back" in d.estimator.last_rejection
    run(d, T0 + 10_000_000, 2.0)
    assert d.estimator.resets == 1
    estimate = d.estimator.estimate(T0 + 2 * S)
    assert estimate.op is not None
    assert all(age < 0.05 for age in d.ages(estimate).values())


def test_the_clock_going_back_first_restarts_once_and_the_data_then_follow(dispatcher):
    d = dispatcher
    t_end = run(d, T0, 5.0)
    est = d.estimator
    assert not est.follow_clock(t_end)
    assert est.follow_clock(T0)  # /clock looped before the messages did
    assert est.resets == 1
    assert "the clock went back" in est.last_reset
    assert all(age is None for age in d.ages(est.estimate(T0)).values())
    feed_all(d, t_end, receive_ns=T0)  # in flight from before the loop: dropped
    run(d, T0, 1.0)
    assert not est.follow_clock(T0 + S)
    assert est.resets == 1
    assert all(age < 0.05 for age in d.ages(est.estimate(T0 + S)).values())


def test_the_data_going_back_first_then_the_clock_restarts_once(dispatcher):
    d = dispatcher
    est = d.estimator
    t_end = run(d, T0, 5.0)
    est.follow_clock(t_end)
    feed_all(d, T0, receive_ns=t_end)  # the messages looped, /clock not yet
    assert est.resets == 1
    assert not est.follow_clock(T0 + 10_000_000)  # now the clock: the data are there already
    run(d, T0 + 20_000_000, 1.0)
    assert est.resets == 1


def test_a_looping_replay_restarts_once_per_loop():
    est = OperatingPointEstimator()
    for loop in range(3):
        for k in range(300):
            t = T0 + k * 10_000_000
            est.follow_clock(t)
            for channel in CHANNELS:
                est.update(channel, t, 1.0)
        assert est.resets == loop


def test_an_input_stamped_ahead_of_the_clock_ages_from_its_receive_time(dispatcher):
    d = dispatcher
    ahead = round(5.0 * S)
    notes = []
    t = T0
    while t < T0 + S:
        notes += [r.note for r in feed_all(d, t + ahead, receive_ns=t) if r.note]
        t += 10_000_000
    assert d.future_stamped["speed"] == 100
    assert len([n for n in notes if "/vehicle/speed" in n]) == 1  # said once per input
    assert "5.000 s ahead of the receive time" in notes[0]
    estimate = d.estimator.estimate(t)
    assert estimate.ages["speed"] < -4.0  # by its stamp it is from the future
    assert 0.0 <= d.ages(estimate)["speed"] < 0.05  # but it arrived 10 ms ago
    # it stops: stale after its timeout, not 5 s later
    later = d.estimator.estimate(t + S)
    assert d.ages(later)["speed"] == pytest.approx(1.01, abs=1e-6)
    assert FUTURE_STAMP_TOLERANCE_S < 5.0


def test_an_input_stamped_behind_the_clock_says_so_when_stale(dispatcher):
    d = dispatcher
    t = T0
    while t < T0 + S:
        feed_all(d, t - 3 * S, receive_ns=t)
        t += 10_000_000
    ages = d.ages(d.estimator.estimate(t))
    assert ages["speed"] == pytest.approx(3.0, abs=0.02)
    assert "arrive stamped 3.000 s old (a clock problem?)" in d.problem("speed", 0.5)


def test_an_unreadable_message_is_counted_and_named(dispatcher):
    d = dispatcher
    bad = NS(header=_header(T0), name=["fork"], position=[0.1], velocity=[])
    result = d.feed("suspension", bad, T0)
    assert result.error
    assert d.unreadable["suspension"] == 1
    assert "joint 'swingarm' not in the JointState" in d.last_problem["suspension"]
    garbage = NS(header=_header(T0), wrench=NS(force=NS(x="x", y=None, z=10**400)))
    assert d.feed("tyre_force", garbage, T0).error
    assert d.unreadable["tyre_force"] == 1


def test_counters_and_state_survive_a_change_of_adapter_options():
    config = load_node_config()
    d = InputDispatcher(config)
    feed_all(d, T0, fz=math.nan)
    changed = config_from_values({**config.values, "inputs.suspension.offset": 0.01})
    d2 = InputDispatcher(changed, estimator=d.estimator)
    d2.keep_state_of(d)
    assert d2.rejected == d.rejected
    assert d2.last_problem["tyre_force"] == d.last_problem["tyre_force"]
    assert d2.problem("tyre_force")


# -- any message sequence ----------------------------------------------------------------

anything = st.floats(allow_nan=True, allow_infinity=True, width=64)
fields = st.sampled_from(sorted(OP))
events = st.tuples(
    st.sampled_from(["speed", "roll", "suspension", "tyre_force"]),
    st.integers(-3 * S, 3 * S),  # stamp offset from the running time: back, dup, ahead
    st.one_of(st.none(), st.tuples(fields, anything)),
    st.integers(0, 50_000_000),  # time to the next message
)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seq=st.lists(events, max_size=60))
def test_any_message_sequence_never_raises_and_every_message_is_counted(seq):
    d = InputDispatcher(load_node_config())
    t = T0
    accepted = dict.fromkeys(d.received, 0)
    for role, offset, change, step in seq:
        t += step
        changes = dict([change]) if change else {}
        result = d.feed(role, messages(max(1, t + offset), **changes)[role], t)
        accepted[role] += result.accepted
        d.estimator.follow_clock(t)
        estimate = d.estimator.estimate(t)
        if estimate.op is not None:  # nothing non-finite ever reaches the operating point
            assert all(math.isfinite(getattr(estimate.op, c)) for c in OP
                       if getattr(estimate.op, c) is not None)
        ages = d.ages(estimate)
        assert set(ages) == set(d.received)
    for role in d.received:
        assert d.received[role] == accepted[role] + d.unreadable[role] + d.rejected[role]
