"""A road-excited session the tests simulate with a seed of their own: the estimate holds."""

import math

import pytest
from rosbags.highlevel import AnyReader

from chatter_monitor.inputs import InputDispatcher
from chatter_monitor.node_config import load_node_config
from chatter_monitor.sessions.manoeuvre import manoeuvre_from_mapping
from chatter_monitor.sessions.session import make_session
from validation.observed_mode_accuracy import BUNDLED_MANOEUVRE, CASES, held_manoeuvre, truth

SEED = 4242  # the tests' own: a road and sensor noise no bundled bag has


@pytest.fixture(scope="module")
def session_bag(tmp_path_factory):
    doc = held_manoeuvre(CASES[0], SEED, 6.0)
    assert "road" in doc  # the bundled sessions ride a rough road
    bag = tmp_path_factory.mktemp("road") / "held"
    make_session(manoeuvre_from_mapping(doc, "held.yaml", BUNDLED_MANOEUVRE.parent), bag)
    return bag


def test_the_driveline_of_a_road_excited_session_is_found_through_the_dispatcher(session_bag):
    d = InputDispatcher(load_node_config())
    topics = {i.topic for i in d.inputs}
    estimates = []
    next_cycle = None
    with AnyReader([session_bag]) as reader:
        conns = [c for c in reader.connections if c.topic in topics]
        for conn, log_ns, raw in reader.messages(connections=conns):
            if next_cycle is None:
                next_cycle = log_ns // 10**8 * 10**8 + 10**8
            while log_ns >= next_cycle:  # the node's cycles between the messages
                estimates.append(d.mode_estimator.estimate(next_cycle))
                next_cycle += 10**8
            fed = d.feed_raw(conn.topic, bytes(raw), log_ns,
                             lambda b, t=conn.msgtype: reader.deserialize(b, t))
            assert fed.accepted, fed
    assert not estimates[0].usable
    assert estimates[0].status.startswith(("window not full", "no fit yet", "no wheel_speed"))
    usable = [m for m in estimates if m.usable]
    assert len(usable) >= 10  # from 4 s on
    lam = truth(CASES[0])
    f_true, zeta_true = lam.imag / (2 * math.pi), -lam.real / abs(lam)
    last = usable[-1]
    assert abs(last.frequency_hz - f_true) < max(3 * last.frequency_hz_se, 0.05)
    assert abs(last.frequency_hz - f_true) < 0.2
    assert abs(last.damping_ratio - zeta_true) < 3 * last.damping_ratio_se
    assert last.damping_ratio_se < 0.01
    # the road makes the driveline ring clearly above the wheel speed sensor's noise
    assert last.amplitude > 0.03
