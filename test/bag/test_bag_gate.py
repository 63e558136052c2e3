"""Implausible samples in a bag: rejected, counted, named as a problem, and harmless.

The spoiled bags are copies of a real one written with rosbags' Writer, a few messages
deserialised, changed and serialised again (what another logger's glitch would leave).
"""

from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

import pytest
import yaml
from ament_index_python.packages import get_package_prefix
from conftest import BAGS
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore
from synthetic_bag import write_session
from test_bag_bulk import _one_by_one, assert_same_run

from chatter_monitor.bag import AnalysisSettings
from chatter_monitor.bag.pipeline import run_session
from chatter_monitor.input_gate import DEFAULT_LIMITS
from chatter_monitor.node_config import load_node_config

STORE = get_typestore(Stores.ROS2_JAZZY)
WRENCH = "/rear_tyre/wrench"
EXIT_INCOMPLETE = 3


def spoil(source: Path, target: Path, topic: str, at: dict[int, tuple[str, float]]) -> Path:
    """Copy ``source`` to ``target``, the ``topic`` messages numbered in ``at`` changed.

    ``at``: message number (0 the topic's first) -> (attribute path, value), e.g.
    ``("wrench.force.z", 4.9e305)`` or ``("position.0", 1e305)`` (a sequence's element).
    """
    with AnyReader([source], default_typestore=STORE) as reader, \
            Writer(target, version=8, storage_plugin=StoragePlugin.MCAP) as writer:
        out = {c.id: writer.add_connection(c.topic, c.msgtype, typestore=STORE)
               for c in reader.connections}
        n = 0
        for conn, stamp, raw in reader.messages():
            if conn.topic == topic:
                if n in at:
                    msg = STORE.deserialize_cdr(raw, conn.msgtype)
                    path, value = at[n]
                    *parents, leaf = path.split(".")
                    parent = obj = msg
                    for p in parents:
                        parent, obj = obj, getattr(obj, p)
                    if leaf.isdigit():  # an element of an array field
                        array = obj.copy()
                        array[int(leaf)] = value
                        setattr(parent, parents[-1], array)
                    else:
                        setattr(obj, leaf, value)
                    raw = STORE.serialize_cdr(msg, conn.msgtype)
                n += 1
            writer.write(out[conn.id], stamp, raw)
    return target


def _analyse(bag: Path, out: Path) -> tuple[int, dict]:
    exe = Path(get_package_prefix("chatter_monitor")) / "lib" / "chatter_monitor" / \
        "chatter_analyze"  # the installed executable, as `ros2 run` resolves it
    done = subprocess.run([str(exe), str(bag), "--out", str(out)], capture_output=True,
                          text=True, timeout=600, check=False)
    summary = json.loads((out / "summary.json").read_text())
    return done.returncode, summary


@pytest.fixture(scope="module")
def chatter_reports(tmp_path_factory):
    """The bundled chatter session and its copy with three wrenches of Fz = 4.9e305 N."""
    source = BAGS / "braking_turn_chatter"
    if not (source / "metadata.yaml").is_file():
        pytest.skip("bundled bag missing (make bags)")
    tmp = tmp_path_factory.mktemp("fz_glitch")
    glitch = spoil(source, tmp / "glitch", WRENCH,
                   dict.fromkeys((1500, 1501, 1502), ("wrench.force.z", 4.9e305)))
    clean = _analyse(source, tmp / "clean_report")
    spoiled = _analyse(glitch, tmp / "glitch_report")
    return glitch, clean, spoiled


def test_three_absurd_wrenches_are_rejected_named_and_exit_3(chatter_reports):
    _, (clean_code, _), (code, summary) = chatter_reports
    assert clean_code == 0
    assert code == EXIT_INCOMPLETE
    assert summary["complete"] is False
    stats = summary["inputs"]["tyre_force"]
    assert stats["rejected_limits"] == 3
    assert stats["rejected"] == 3
    assert all(summary["inputs"][r]["rejected"] == 0 for r in ("speed", "roll", "suspension"))
    named = [p for p in summary["problems"] if WRENCH in p]
    assert len(named) == 1, summary["problems"]
    assert "3 messages rejected" in named[0]
    assert "fz = -4.9e+305 outside its limits" in named[0]


def test_three_absurd_wrenches_neither_poison_the_estimator_nor_hide_the_onset(
        chatter_reports):
    _, (_, clean), (_, spoiled) = chatter_reports
    assert spoiled["observed"]["onset_s"] == clean["observed"]["onset_s"]
    assert spoiled["observed"]["signals"]["fz"]["onset_s"] == \
        clean["observed"]["signals"]["fz"]["onset_s"]
    assert "fz" not in spoiled["observed"]["skipped_signals"]
    assert spoiled["prediction"]["onset_s"] == clean["prediction"]["onset_s"]
    assert spoiled["cycles"]["statuses"].get("solver_failed", 0) == 0
    worst = spoiled["prediction"]["min_speed_margin"]
    assert math.isclose(worst["value"], clean["prediction"]["min_speed_margin"]["value"],
                        abs_tol=0.5)
    assert DEFAULT_LIMITS["fz"].lo <= worst["fz"] <= DEFAULT_LIMITS["fz"].hi


def test_the_glitch_gives_the_same_run_in_bulk_and_message_by_message(
        chatter_reports, monkeypatch):
    glitch = chatter_reports[0]
    settings_ = AnalysisSettings.load()
    bulk = run_session(glitch, settings_)
    assert bulk.input_stats["tyre_force"]["rejected_limits"] == 3
    _one_by_one(monkeypatch)
    assert_same_run(bulk, run_session(glitch, settings_))


# -- any absurd value in any field the adapters read ---------------------------------------

FIELDS = [
    ("/vehicle/speed", "twist.linear.x"),
    ("/vehicle/imu", "orientation.x"), ("/vehicle/imu", "orientation.y"),
    ("/vehicle/imu", "orientation.z"), ("/vehicle/imu", "orientation.w"),
    ("/vehicle/imu", "angular_velocity.z"),
    ("/rear_suspension/joint_states", "position.0"),
    ("/rear_suspension/joint_states", "velocity.1"),
    (WRENCH, "wrench.force.x"), (WRENCH, "wrench.force.y"), (WRENCH, "wrench.force.z"),
]
ABSURD = st.one_of(st.sampled_from([1e305, -1e305, 4.9e305, 1e-300, -1e-300, 1e3, -1e3,
                                    5e4, -5e4, 1e9]),
                   st.floats(allow_nan=False, allow_infinity=False, width=64))


@pytest.fixture(scope="module")
def quiet_source(tmp_path_factory):
    return write_session(tmp_path_factory.mktemp("gate_src") / "quiet", duration=2.5,
                         chatter_at=None, ride=2.0, seed=4)


@pytest.fixture(scope="module")
def wheel_settings(tmp_path_factory):
    """The default parameters plus a wheel-speed input on the suspension's JointState."""
    path = tmp_path_factory.mktemp("gate_cfg") / "node.yaml"
    path.write_text(yaml.safe_dump({"/**": {"ros__parameters": {"inputs": {"wheel_speed": {
        "topic": "/rear_suspension/joint_states"}}}}}))
    load_node_config(path)
    return AnalysisSettings.load(path)


@settings(max_examples=12, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(field=st.sampled_from(FIELDS), value=ABSURD, first=st.integers(100, 200),
       count=st.integers(1, 3))
@example(field=(WRENCH, "wrench.force.z"), value=4.9e305, first=150, count=3)
@example(field=("/rear_suspension/joint_states", "velocity.1"), value=-1e305, first=120,
         count=1)
def test_any_absurd_value_in_any_field_is_harmless_and_the_same_in_bulk(
        quiet_source, wheel_settings, tmp_path_factory, monkeypatch, field, value, first,
        count):
    topic, path = field
    bag = spoil(quiet_source, tmp_path_factory.mktemp("spoiled") / "bag", topic,
                {first + k: (path, value) for k in range(count)})
    bulk = run_session(bag, wheel_settings)
    for row in bulk.rows:  # nothing out of its limits ever reaches the operating point
        for q, lim in DEFAULT_LIMITS.items():
            v = getattr(row, q, None)
            if v is not None and not math.isnan(v):
                assert lim.lo <= v <= lim.hi, (q, v)
    rejected = sum(s["rejected"] for s in bulk.input_stats.values())
    gated = sum(s[f"rejected_{k}"] for s in bulk.input_stats.values()
                for k in ("non_finite", "limits", "rate"))
    assert rejected == gated  # nothing refused for its order
    named = [p for p in bulk.problems if "messages rejected" in p]
    assert bool(named) == bool(gated)
    assert all(topic in p for p in named)
    with monkeypatch.context() as m:
        _one_by_one(m)
        assert_same_run(bulk, run_session(bag, wheel_settings))


def test_a_run_of_absurd_wrenches_is_a_faulty_input_in_the_bag_analysis_too(
        quiet_source, tmp_path, monkeypatch):
    bag = spoil(quiet_source, tmp_path / "bag", WRENCH,
                dict.fromkeys(range(600, 700), ("wrench.force.z", 4.9e305)))
    settings_ = AnalysisSettings.load()
    bulk = run_session(bag, settings_)
    errors = [c for c in bulk.level_changes if c.message.startswith("input faulty: tyre_force")]
    assert errors, bulk.level_changes
    assert "fz = -4.9e+305 outside its limits" in errors[0].message
    after = [c for c in bulk.level_changes if c.t_ns > errors[-1].t_ns]
    assert after, "never left the faulty ERROR"  # good wrenches again: the verdicts return
    assert not any(c.message.startswith("input faulty") for c in after)
    assert bulk.input_stats["tyre_force"]["rejected_limits"] == 100
    _one_by_one(monkeypatch)
    assert_same_run(bulk, run_session(bag, settings_))
