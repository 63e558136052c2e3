"""The driveline mode as observed, in the bag analysis: the node's estimates, reported.

The analysis asks the dispatcher's mode estimator at each cycle, as the node does; read in
bulk it feeds the estimator a cycle at a time, so the figures are those of reading the bag
message by message (the node's path) bit for bit. The timeline, the results bag, the summary
and the figure carry them; the observed onset comes from the verdict's "chatter observed" or
from the wheel speed's band amplitude above the node's threshold with a growth, never from a
multiple of the session's quiet level.
"""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest
from conftest import BAGS
from test_bag_bulk import _one_by_one, assert_same_run

from chatter_monitor.bag import AnalysisSettings, analyse_bags, run_session
from chatter_monitor.bag.chatter import (
    DetectorSettings,
    ObservedChatter,
    observe_chatter,
    with_verdict,
)
from chatter_monitor.bag.report import model_vs_observed, observed_windows
from chatter_monitor.bag.results import OBSERVED_TOPICS
from chatter_monitor.health import Level

FS = 500.0
OBSERVED_KEYS = {"observed frequency (Hz)": "observed_frequency_hz",
                 "observed frequency se (Hz)": "observed_frequency_hz_se",
                 "observed damping ratio": "observed_damping_ratio",
                 "observed damping ratio se": "observed_damping_ratio_se",
                 "observed real part (1/s)": "observed_real_part",
                 "observed real part se (1/s)": "observed_real_part_se"}


@pytest.fixture(scope="module")
def wheel_settings():
    """The node's parameters: the wheel spin the suspension's JointState carries observed."""
    return AnalysisSettings.load()


@pytest.fixture(scope="module")
def no_wheel_settings(tmp_path_factory):
    """The node's parameters with a wheel joint the bags do not have."""
    from chatter_monitor.config_paths import config_file

    text = config_file("chatter_monitor.yaml").read_text(encoding="utf-8")
    assert 'joint: "rear_wheel"' in text
    path = tmp_path_factory.mktemp("config") / "no_wheel.yaml"
    path.write_text(text.replace('joint: "rear_wheel"', 'joint: "no_such_wheel"'),
                    encoding="utf-8")
    return AnalysisSettings.load(path)


@pytest.fixture(scope="module")
def chatter_bag_path():
    bag = BAGS / "braking_turn_chatter"
    if not (bag / "metadata.yaml").is_file():
        pytest.skip("bundled bag missing (make bags)")
    return bag


@pytest.fixture(scope="module")
def reports(tmp_path_factory, wheel_settings):
    """The chatter and the stable bundled sessions analysed with the wheel speed."""
    names = ("braking_turn_chatter", "braking_turn_stable")
    if any(not (BAGS / n / "metadata.yaml").is_file() for n in names):
        pytest.skip("bundled bags missing (make bags)")
    out = tmp_path_factory.mktemp("observed")
    dirs = [out / n for n in names]
    outcomes = analyse_bags([BAGS / n for n in names], dirs, wheel_settings, jobs=2,
                            show_progress=False)
    for o in outcomes:
        assert o.exit_code == 0, o.error
    return dict(zip(names, dirs, strict=True))


def _summary(reports, name):
    return json.loads((reports[name] / "summary.json").read_text(encoding="utf-8"))


def test_the_observed_mode_read_in_bulk_is_the_node_path_bit_for_bit(chatter_bag_path,
                                                                    wheel_settings,
                                                                    monkeypatch):
    bulk = run_session(chatter_bag_path, wheel_settings)
    usable = np.count_nonzero(bulk.column("observed_mode") == "ok")
    assert usable > 100  # the comparison below compares figures, not NaNs
    assert np.all(np.isfinite(bulk.column("observed_frequency_hz")[
        bulk.column("observed_mode") == "ok"]))
    _one_by_one(monkeypatch)
    assert_same_run(bulk, run_session(chatter_bag_path, wheel_settings))


def test_without_a_wheel_speed_the_cycles_say_why_there_is_no_observed_mode(
        chatter_bag_path, no_wheel_settings):
    run = run_session(chatter_bag_path, no_wheel_settings)
    assert set(run.column("observed_mode").tolist()) == {"no wheel_speed samples"}
    assert np.all(np.isnan(run.column("observed_frequency_hz")))
    assert not np.any(run.column("observed_chatter"))


def test_the_timeline_and_the_results_bag_carry_the_observed_figures(reports):
    from rosbags.highlevel import AnyReader

    folder = reports["braking_turn_chatter"]
    with (folder / "timeline.csv").open(encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    for column in ("observed_frequency_hz", "observed_damping_ratio_se", "observed_real_part",
                   "observed_amplitude", "observed_mode", "observed_window_end_s",
                   "observed_chatter"):
        assert column in rows[0], column
    usable = [r for r in rows if r["observed_mode"] == "ok"]
    assert usable
    assert all(r["observed_frequency_hz"] != "" for r in usable)
    unusable = [r for r in rows if r["observed_mode"] != "ok"]
    assert unusable
    assert all(r["observed_frequency_hz"] == "" for r in unusable)
    by_time = {round(float(r["time_s"]), 6): r for r in rows}
    start_ns = json.loads((folder / "summary.json").read_text())["bag"]["start_time_ns"]
    seen: dict[str, int] = {}
    with AnyReader([folder / "results"]) as reader:
        conns = [c for c in reader.connections if c.topic in OBSERVED_TOPICS]
        assert {c.topic for c in conns} == set(OBSERVED_TOPICS)
        for conn, t_ns, raw in reader.messages(connections=conns):
            value = reader.deserialize(raw, conn.msgtype).data
            row = by_time[round((t_ns - start_ns) * 1e-9, 6)]
            cell = row[f"observed_{OBSERVED_TOPICS[conn.topic]}"]
            if cell == "":
                assert math.isnan(value)
            else:
                assert value == pytest.approx(float(cell), rel=1e-8)
            seen[conn.topic] = seen.get(conn.topic, 0) + 1
        assert set(seen.values()) == {len(rows)}  # one of each topic every cycle
        diag = [c for c in reader.connections if c.topic == "/diagnostics"]
        statuses = [reader.deserialize(raw, c.msgtype).status[0]
                    for c, _, raw in reader.messages(connections=diag)]
    keys = [{kv.key: kv.value for kv in st.values} for st in statuses]
    assert all(k in kv for kv in keys for k in (*OBSERVED_KEYS, "observed mode"))
    assert any(kv["observed mode"] == "ok" for kv in keys)
    assert any(kv["observed mode"].startswith("window not full") for kv in keys)


def test_the_summary_gives_per_window_statistics_and_the_model_against_the_data(reports):
    s = _summary(reports, "braking_turn_chatter")
    om = s["observed_mode"]
    assert om["settings"]["window_s"] > 0
    assert om["settings"]["band_hz"] == [17.0, 22.0]
    # a fit a window, refitted at update_hz: as many windows as update instants analysed
    duration = s["analysed_until_s"]
    assert om["windows"] == pytest.approx(duration * om["settings"]["update_hz"], abs=2)
    assert 0 < om["usable_windows"] < om["windows"]
    assert om["unusable"]["window not full"] == pytest.approx(
        om["settings"]["window_s"] * om["settings"]["update_hz"], abs=2)
    assert om["first_usable_s"] >= 0.9 * om["settings"]["window_s"]  # a window nearly full
    f = om["frequency_hz"]
    assert 17.0 <= f["min"] <= f["median"] <= f["max"] <= 22.0
    assert f["median_se"] > 0
    mvo = s["model_vs_observed"]
    assert 0 < mvo["windows"] <= om["usable_windows"]
    for name in ("frequency_hz", "damping_ratio", "real_part"):
        assert set(mvo[name]) == {"windows", "bias", "rms_se", "within_90_percent"}
        assert mvo[name]["rms_se"] >= 0.0
        assert 0.0 <= mvo[name]["within_90_percent"] <= 1.0
    assert "observed_mode.png" in s["outputs"].values()
    assert (reports["braking_turn_chatter"] / "observed_mode.png").stat().st_size > 10_000


def test_model_vs_observed_is_the_windows_against_the_model_at_their_centres(
        chatter_bag_path, wheel_settings):
    run = run_session(chatter_bag_path, wheel_settings)
    w = observed_windows(run)
    t = run.times_s()
    half = 0.5 * wheel_settings.config.observed_mode.window_s
    diffs, z = [], []
    for k, end in zip(w.cycle[w.usable].tolist(), w.end_s[w.usable].tolist(), strict=True):
        at = min(int(np.searchsorted(t, end - half)), t.size - 1)
        obs, se = run.rows[k].observed_frequency_hz, run.rows[k].observed_frequency_hz_se
        pred = run.rows[at].driveline_frequency_hz
        if math.isfinite(pred) and se > 0:
            diffs.append(obs - pred)
            z.append((obs - pred) / se)
    got = model_vs_observed(run)["frequency_hz"]
    assert got["windows"] == len(diffs) > 0
    assert got["bias"] == pytest.approx(float(np.mean(diffs)), rel=1e-12)
    assert got["rms_se"] == pytest.approx(float(np.sqrt(np.mean(np.square(z)))), rel=1e-12)


def test_the_chatter_session_holds_error_from_the_observed_onset_to_its_end(reports):
    s = _summary(reports, "braking_turn_chatter")
    onset = s["observed"]["onset_s"]
    assert onset is not None
    assert s["observed"]["onset_rule"] in ("observed mode", "band amplitude")
    assert s["observed"]["verdict_intervals_s"], "the verdict never said chatter observed"
    with (reports["braking_turn_chatter"] / "timeline.csv").open(encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    after = [r for r in rows if float(r["time_s"]) >= onset]
    assert after
    assert all(r["level"] == Level.ERROR.name for r in after)
    first_observed = next(float(r["time_s"]) for r in rows if r["observed_chatter"] == "true")
    held = [r for r in rows if float(r["time_s"]) >= first_observed]
    assert all(r["observed_chatter"] == "true" for r in held)  # held to the session's end


def test_the_stable_session_observes_no_chatter_and_raises_no_error(reports):
    s = _summary(reports, "braking_turn_stable")
    assert s["observed"]["onset_s"] is None
    assert s["observed"]["intervals_s"] == []
    assert s["observed_mode"]["chatter_observed_cycles"] == 0
    assert s["cycles"]["levels"]["ERROR"] == 0


def _ringing(duration, amplitude, seed, f=19.0):
    """Stationary driveline ringing (a lightly damped mode under broadband excitation)."""
    from scipy.signal import lfilter

    rng = np.random.default_rng(seed)
    t = np.arange(int(duration * FS)) / FS
    r, w = math.exp(-2 * math.pi * f * 0.02 / FS), 2 * math.pi * f / FS
    x = lfilter([1.0], [1.0, -2 * r * math.cos(w), r * r], rng.standard_normal(t.size))
    x *= amplitude / (math.sqrt(2.0) * np.std(x[t.size // 4:]))
    return t, x


def test_road_ringing_far_above_the_quiet_level_but_below_the_threshold_is_not_chatter():
    # quiet (sensor noise only) for 4 s, then the driveline ringing at 0.19 rad/s under the
    # road: 40 dB over the session's quiet level, which the old rule (4x quiet) called chatter
    t, ring = _ringing(12.0, 0.19, seed=11)
    noise = 0.002 * np.random.default_rng(12).standard_normal(t.size)
    x = noise + np.where(t > 4.0, ring, 0.0)
    sc = observe_chatter({"wheel_speed": (t, x, "rad/s")}).signals["wheel_speed"]
    assert sc.peak_amplitude > 40 * sc.quiet_level
    assert sc.threshold == DetectorSettings().thresholds["wheel_speed"]
    assert sc.intervals == ()
    assert observe_chatter({"wheel_speed": (t, x, "rad/s")}).onset_s is None


def test_a_growth_through_the_physical_threshold_is_chatter_where_it_crosses_it():
    t = np.arange(int(10.0 * FS)) / FS
    e = np.exp(2.0 * (t - 5.0))
    envelope = 0.5 * e / (1.0 + 0.25 * (e - 1.0))  # 0.5 rad/s at 5 s, saturating at 2 rad/s
    x = 0.02 * np.random.default_rng(3).standard_normal(t.size) + envelope * np.sin(
        2 * math.pi * 19.0 * t)
    obs = observe_chatter({"wheel_speed": (t, x, "rad/s")})
    assert obs.onset_s == pytest.approx(5.0, abs=0.3)
    assert obs.onset_rule == "band amplitude"
    assert obs.growth is not None
    assert obs.growth.growth_rate > 0.0


def test_signals_without_a_threshold_are_described_not_judged():
    t = np.arange(int(6.0 * FS)) / FS
    x = np.where(t > 2.0, 5.0, 0.0) * np.sin(2 * math.pi * 19.0 * t)
    obs = observe_chatter({"fz": (t, x, "N")})
    assert math.isnan(obs.signals["fz"].threshold)
    assert obs.signals["fz"].intervals == ()
    assert obs.onset_s is None
    assert obs.signals["fz"].peak_amplitude == pytest.approx(5.0, rel=0.1)  # abrupt start


def test_the_verdict_intervals_join_the_band_amplitude_ones():
    base = ObservedChatter({}, ((6.0, 9.0),), DetectorSettings(), {},
                           envelope_intervals=((6.0, 9.0),))
    joined = with_verdict(base, ((5.0, 6.1), (9.5, 10.0)))
    assert joined.intervals == ((5.0, 9.0), (9.5, 10.0))
    assert joined.onset_s == 5.0
    assert joined.onset_rule == "observed mode"
    alone = with_verdict(base, ())
    assert alone.onset_s == 6.0
    assert alone.onset_rule == "band amplitude"
