"""braking_turn_chatter replayed into the running node and analysed offline agree.

The node (installed executable, use_sim_time, reliable inputs so that none is lost) hears
the bag from chatter_replay at half speed (room for it on a 2-core machine; in sim time
the speed does not change what it computes); its /diagnostics are compared with the
offline analysis of the same bag with the same motorcycle parameters: the same level
changes within one cycle, the same driveline figures within 1 %, and the same driveline mode
as observed (the mode estimator's figures and status) as the offline cycle it came from.
"""

import bisect
import itertools
import math

import pytest

from chatter_monitor.bag import AnalysisSettings, run_session
from chatter_monitor.bag.end_to_end import write_parameters
from chatter_monitor.bag.live import executable, run_live

CYCLE_NS = 20_000_000  # 50 Hz
FIGURES = {"driveline frequency (Hz)": "driveline_frequency_hz",
           "driveline damping ratio (-)": "driveline_damping_ratio",
           "driveline real part (1/s)": "driveline_real_part"}
OBSERVED = {"observed frequency (Hz)": "observed_frequency_hz",
            "observed frequency se (Hz)": "observed_frequency_hz_se",
            "observed damping ratio": "observed_damping_ratio",
            "observed damping ratio se": "observed_damping_ratio_se",
            "observed real part (1/s)": "observed_real_part",
            "observed real part se (1/s)": "observed_real_part_se"}
OPERATING_POINT = {"operating point speed (m/s)": "speed", "operating point roll (rad)": "roll",
                   "operating point swingarm angle (rad)": "swingarm_angle",
                   "operating point fx (N)": "fx", "operating point fy (N)": "fy",
                   "operating point fz (N)": "fz"}


@pytest.fixture(scope="module")
def offline(bag, tmp_path_factory):
    """The offline run, and its motorcycle parameters (the bag's setup) as a file."""
    run = run_session(bag, AnalysisSettings.load())
    params = tmp_path_factory.mktemp("offline") / "motorcycle_parameters.yaml"
    assert write_parameters(params, run.parameters)  # reads back as the very same set
    return run, params


@pytest.fixture(scope="module")
def live(bag, offline):
    try:
        executable("chatter_monitor_node")
    except FileNotFoundError:
        pytest.skip("chatter_monitor_node is not installed")
    _, params = offline
    run = run_live(bag, params_file=params, rate=0.5, timeout_s=120.0)
    assert run.replay_exit == 0, run.replay_output
    assert run.node_exit == 0, run.node_log[-3000:]
    return run


def test_the_same_level_changes_within_one_cycle(offline, live):
    run, _ = offline
    expected = [(c.t_ns, int(c.after)) for c in run.level_changes]
    # the node's first status is STALE before any input: the offline run starts at the
    # first cycle, which already has data
    got = [(d.t_ns, d.level) for d in live.level_changes() if d.t_ns >= run.rows[0].t_ns]
    assert [lv for _, lv in got] == [lv for _, lv in expected], (got, expected)
    for (t_live, _), (t_off, _) in zip(got, expected, strict=True):
        assert abs(t_live - t_off) <= CYCLE_NS, (t_live - t_off) / 1e6


def test_the_same_driveline_figures_within_one_percent(offline, live):
    run, _ = offline
    rows = run.rows
    times = [r.t_ns for r in rows]
    compared = 0
    for d in live.diagnostics:
        values = {k: float(d.values[k]) for k in FIGURES if k in d.values}
        if len(values) < len(FIGURES) or any(math.isnan(v) for v in values.values()):
            continue
        # The status carries the node's last cycle's figures: the cycle at or just before
        # its stamp (the last /clock tick the node took), so they lie between those of the
        # offline cycles around the stamp; within 1 %.
        k = bisect.bisect_right(times, d.t_ns) - 1
        around = [rows[i] for i in (k - 1, k, k + 1) if 0 <= i < len(rows)]
        for key, col in FIGURES.items():
            near = [getattr(r, col) for r in around]
            tol = 0.01 * abs(values[key]) + 1e-12
            assert min(near) - tol <= values[key] <= max(near) + tol, (
                key, d.t_ns, values[key], [(r.t_ns, getattr(r, col)) for r in around])
        compared += 1
    assert compared >= 10  # one a second over the 11 s bag, and the level changes


def _same_observed(values, row):
    """The status's observed figures and ``observed mode`` are those of offline ``row``."""
    if values["observed mode"] != row.observed_mode:
        return False
    for key, col in OBSERVED.items():
        live_value, offline = float(values[key]), getattr(row, col)
        if math.isnan(live_value) != math.isnan(offline):
            return False
        if not math.isnan(offline) and live_value != pytest.approx(offline, rel=1e-9,
                                                                    abs=1e-12):
            return False
    return True


def test_the_same_observed_mode_as_offline(offline, live):
    run, _ = offline
    rows = run.rows
    times = [r.t_ns for r in rows]
    compared = usable = 0
    for d in live.diagnostics:
        if "observed mode" not in d.values or d.t_ns < times[0]:
            continue
        # the node's last cycle's estimate: that of an offline cycle around the stamp (a
        # fit is redone at each update instant, so those around agree but at one)
        k = bisect.bisect_right(times, d.t_ns) - 1
        around = [rows[i] for i in (k - 1, k, k + 1) if 0 <= i < len(rows)]
        assert any(_same_observed(d.values, r) for r in around), (
            d.t_ns, {k: d.values[k] for k in (*OBSERVED, "observed mode")},
            [(r.t_ns, r.observed_mode, r.observed_frequency_hz) for r in around])
        compared += 1
        usable += d.values["observed mode"] == "ok"
    assert compared >= 10
    assert usable >= 3  # figures compared, not only the window filling


def test_the_node_heard_every_message(bag, live):
    from chatter_monitor.bag import BagReader

    last = live.diagnostics[-1]
    with BagReader(bag) as reader:
        logged = {t: sum(1 for m in reader.messages({t}) if m.log_time_ns <= last.t_ns)
                  for t in ("/rear_tyre/wrench", "/vehicle/speed")}
    # all those logged up to the last status's stamp, but the few still in flight
    for role, topic in (("tyre_force", "/rear_tyre/wrench"), ("speed", "/vehicle/speed")):
        received = int(last.values[f"{role} input messages"])
        assert logged[topic] - 5 <= received <= logged[topic], role


def test_a_looping_replay_restarts_the_node_estimator(bag, offline):
    _, params = offline
    run = run_live(bag, params_file=params, rate=1.0, duration_s=2.0,
                   replay_args=["--loop"], timeout_s=15.0)
    assert run.node_exit == 0, run.node_log[-3000:]
    assert run.replay_exit == 0, run.replay_output  # a looping replay ends on SIGINT
    resets = [int(d.values["estimator resets"]) for d in run.diagnostics
              if "estimator resets" in d.values]
    assert max(resets) >= 1, run.node_log[-3000:]
    after = [d for d in run.diagnostics if int(d.values.get("estimator resets", 0)) >= 1]
    assert any(d.level != 3 for d in after)  # back to a verdict after the restart, not STALE
    stamps = [d.t_ns for d in run.diagnostics]
    assert any(b < a for a, b in itertools.pairwise(stamps))  # time went back


def test_a_replay_faster_than_the_node_gives_the_offline_cycles(bag, offline):
    """At 4x the node falls behind the replay and its queues hold the backlog.

    rclpy's clock then runs ahead of the inputs still queued (its /clock subscription keeps
    only the newest tick); the node's cycles follow its own /clock subscription, taken in
    turn with the inputs, so every cycle still sees just what was published before its
    tick: the offline level changes at the very same cycles, with the same figures (within
    1e-9).
    """
    run, params = offline
    end_ns = run.rows[0].t_ns + 1_000_000_000
    live = run_live(bag, params_file=params, rate=4.0, duration_s=1.0, timeout_s=60.0)
    assert live.replay_exit == 0, live.replay_output
    assert live.node_exit == 0, live.node_log[-3000:]
    expected = [c for c in run.level_changes if c.t_ns < end_ns]
    got = [d for d in live.level_changes() if run.rows[0].t_ns <= d.t_ns < end_ns]
    assert [(d.t_ns, d.level) for d in got] == [(c.t_ns, int(c.after)) for c in expected]
    assert got  # WARN at the first cycle with data: the estimator settling
    rows = {r.t_ns: r for r in run.rows}
    for d in got:
        # the operating point the cycle saw: what was published before its tick, exactly
        for key, col in OPERATING_POINT.items():
            assert float(d.values[key]) == pytest.approx(getattr(rows[d.t_ns], col),
                                                         rel=1e-12, abs=1e-12), (key, d.t_ns)
        assert _same_observed(d.values, rows[d.t_ns]), d.t_ns  # the window filling
        if rows[d.t_ns].status == "settling":  # no figures yet, live or offline
            assert all(math.isnan(float(d.values[key])) for key in FIGURES)
            continue
        for key, col in FIGURES.items():
            # the offline cycles evaluate the model on arrays: the node's figures to rounding
            assert float(d.values[key]) == pytest.approx(getattr(rows[d.t_ns], col),
                                                         rel=1e-9, abs=1e-12), (key, d.t_ns)
