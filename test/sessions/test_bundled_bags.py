"""The bundled sessions in bags/: made from the current manoeuvre files, under 10 MB, the
road keeps the driveline ringing above the sensor noise in each, and the chatter in
braking_turn_chatter is the model's own (it grows where the linear model says the driveline
is unstable, at its rate, and settles into a bounded limit cycle), while braking_turn_stable,
the same manoeuvre with the stabilising change, only rings."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest
import yaml
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from scipy.signal import butter, sosfiltfilt
from sessions_support import BAGS, MANOEUVRES, REPO

from chatter_monitor.config_paths import reference_parameters_path

SESSIONS = {"braking_turn_chatter": "braking_turn.yaml",
            "braking_turn_stable": "braking_turn.yaml",
            "straight_braking": "straight_braking.yaml"}
BAND_HZ = (17.0, 22.0)
WINDOW_S = 0.5


def _read(bag, topics):
    """topic -> (stamps in s from the start, messages), and the setup record."""
    out = {}
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        conns = [c for c in reader.connections if c.topic in (*topics, "/session/setup")]
        for conn, log_time, raw in reader.messages(connections=conns):
            out.setdefault(conn.topic, []).append((log_time, reader.deserialize(raw,
                                                                                conn.msgtype)))
    setup = yaml.safe_load(out.pop("/session/setup")[0][1].data)
    start = setup["start_time_ns"]
    series = {}
    for topic, items in out.items():
        stamps = np.array([(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec - start) / 1e9
                           for _, m in items])
        series[topic] = (stamps, [m for _, m in items])
    return series, setup


def _band_rms(t, y, fs):
    """RMS of y band-passed to 17-22 Hz in consecutive 0.5 s windows: (window starts, rms)."""
    sos = butter(4, BAND_HZ, btype="band", fs=fs, output="sos")
    filtered = sosfiltfilt(sos, y - np.mean(y))
    starts = np.arange(0.0, t[-1] - WINDOW_S + 1e-9, WINDOW_S)
    rms = np.array([np.sqrt(np.mean(filtered[(t >= a) & (t < a + WINDOW_S)] ** 2))
                    for a in starts])
    return starts, rms


def _theta_dot(bag):
    series, setup = _read(bag, ("/ground_truth/joint_states", "/rear_tyre/wrench"))
    t, msgs = series["/ground_truth/joint_states"]
    assert list(msgs[0].name) == ["alpha", "theta", "phi"]
    theta_dot = np.array([m.velocity[1] for m in msgs])
    tw, wrench = series["/rear_tyre/wrench"]
    load = np.array([m.wrench.force.z for m in wrench])  # REP-103: the ground pushing up
    return t, theta_dot, (tw, load), setup


@pytest.fixture(scope="module")
def chatter():
    return _theta_dot(BAGS / "braking_turn_chatter")


@pytest.fixture(scope="module")
def stable():
    return _theta_dot(BAGS / "braking_turn_stable")


@pytest.mark.parametrize("name", SESSIONS)
def test_bundled_bag_is_under_10_mb_and_made_from_the_current_files(name):
    bag = BAGS / name
    assert (bag / "metadata.yaml").is_file()
    assert (bag / f"{name}.mcap").is_file()
    size = sum(p.stat().st_size for p in bag.iterdir())
    assert size < 10e6
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    setup = yaml.safe_load(meta["custom_data"]["chatter_monitor.setup"])
    assert setup["session"] == name
    manoeuvre = MANOEUVRES / SESSIONS[name]
    assert (REPO / setup["manoeuvre"]["file"]) == manoeuvre
    # stale bags (a manoeuvre or the reference set edited since): run `make bags`
    assert setup["manoeuvre"]["sha256"] == hashlib.sha256(manoeuvre.read_bytes()).hexdigest()
    assert setup["parameters"]["sha256"] == \
        hashlib.sha256(reference_parameters_path().read_bytes()).hexdigest()


def test_chatter_grows_inside_the_predicted_unstable_interval_at_the_predicted_rate(chatter):
    t, theta_dot, _, setup = chatter
    prediction = setup["prediction"]
    onset = prediction["onset"]["time_s"]
    assert prediction["unstable_intervals_s"] == [[onset, setup["duration_s"]]]
    assert 1.2 < onset < 2.0  # in the turn-in, as roll builds towards the region's (at 2 s)
    assert prediction["max_real_part_per_s"] > 1.5  # a few 1/s: chatter builds in seconds
    starts, rms = _band_rms(t, theta_dot, 500.0)
    by_start = dict(zip(np.round(starts, 3), rms, strict=True))
    # before the onset the band holds the road's ringing, a few hundredths of a rad/s
    assert max(by_start[a] for a in (0.5, 1.0, 1.5)) < 0.05  # rad/s
    # inside the unstable interval it grows out of it, by more than an order in 2 s
    assert by_start[4.5] > 15.0 * max(by_start[2.5], by_start[3.0])
    # at the rate the linear model predicts: the slope of the log amplitude over 2.5-4 s
    # (before it nears the limit cycle) is the mean real part there (the waypoints 2.55,
    # 3.1 and 3.65 s); the road's forcing keeps single windows off the exponential
    span = [2.5, 3.0, 3.5, 4.0]
    observed = np.polyfit(span, np.log([by_start[a] for a in span]), 1)[0]
    times, real = setup["waypoint_times_s"], prediction["waypoint_real_part_per_s"]
    predicted = np.mean([r for w, r in zip(times, real, strict=True) if 2.5 <= w <= 4.0])
    assert observed == pytest.approx(predicted, abs=0.3)


def test_chatter_settles_into_a_bounded_limit_cycle_with_the_tyre_leaving_the_ground(chatter):
    t, theta_dot, (tw, load), _ = chatter
    starts, rms = _band_rms(t, theta_dot, 500.0)
    cycle = rms[(starts >= 9.0) & (starts <= 10.5)]  # the corner, clear of the filter's end
    assert np.all(cycle > 1.0)  # rad/s: three orders above the onset's
    assert np.max(cycle) / np.min(cycle) < 1.15  # it has stopped growing
    late = t >= 9.0
    assert np.max(np.abs(theta_dot[late])) < 10.0  # bounded: the wheel spins at ~195 rad/s
    # its frequency is the driveline's, in the chatter band
    y = theta_dot[late] - np.mean(theta_dot[late])
    freqs = np.fft.rfftfreq(y.size, 1 / 500.0)
    peak = freqs[np.argmax(np.abs(np.fft.rfft(y * np.hanning(y.size))))]
    assert BAND_HZ[0] < peak < BAND_HZ[1]
    # what bounds it: the tyre leaves the ground for part of each cycle (load ~0, noise 2 N)
    airborne = np.mean(load[tw >= 9.0] < 6.0)
    assert 0.1 < airborne < 0.6


def test_stable_setup_rings_under_the_road_and_shows_no_growth(stable, chatter):
    t, theta_dot, (_, load), setup = stable
    assert setup["parameters"]["changes"] == {"c_s": 1000.0}
    prediction = setup["prediction"]
    assert prediction["unstable"] is False
    assert prediction["onset"] is None
    assert prediction["max_real_part_per_s"] < 0.0
    starts, rms = _band_rms(t, theta_dot, 500.0)
    _, chatter_rms = _band_rms(*chatter[:2], 500.0)
    # the road's ringing: up to about 0.2 rad/s, a tenth of the chatter's limit cycle, and
    # never growing into it (the last seconds no stronger than the corner's first)
    assert np.max(rms) < 0.3 < 0.2 * np.max(chatter_rms)
    corner = rms[starts >= 7.5]
    assert np.max(corner[-4:]) < 2.0 * np.max(corner[:4])
    assert np.all(load > 60.0)  # the tyre never leaves the ground


@pytest.mark.parametrize("name", SESSIONS)
def test_the_road_keeps_the_driveline_ringing_above_the_sensor_noise(name):
    """What bags/README.md's table gives: validation.bag_ringing's figures, per bag."""
    from validation.bag_ringing import ringing

    rows = {r["signal"]: r for r in ringing(BAGS / name)}
    for signal, least_ratio in (("wheel speed", 2.0), ("swingarm angle", 3.0), ("Fz", 5.0)):
        r = rows[signal]
        assert r["least"] > least_ratio * r["noise"], (signal, r["least"], r["noise"])
        assert r["median"] > 8.0 * r["noise"], (signal, r["median"], r["noise"])
    setup = yaml.safe_load(yaml.safe_load((BAGS / name / "metadata.yaml").read_text())
                           ["rosbag2_bagfile_information"]["custom_data"]
                           ["chatter_monitor.setup"])
    assert setup["road"]["gd_n0"] == pytest.approx(4e-8)
