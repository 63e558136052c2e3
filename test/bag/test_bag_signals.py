"""SIGINT and SIGTERM stop chatter_analyze in every stage with the partial report.

The installed executable on a long session (bags/braking_turn_chatter tiled ten times), a
real signal sent when its stderr says the stage has begun (reading: once it has spent CPU
on it). How long it took to stop is printed (``pytest -s``), not asserted: the machine is
shared; a hang fails on the timeout.
"""

import json
import signal
import subprocess
import time

import pytest
from ament_index_python.packages import get_package_prefix
from faults_support import two_copies

from bench.procs import proc_cpu_s

INPUT_TOPICS = {"/vehicle/speed", "/vehicle/imu", "/rear_suspension/joint_states",
                "/rear_tyre/wrench"}


def exe():
    from pathlib import Path

    return Path(get_package_prefix("chatter_monitor")) / "lib" / "chatter_monitor" / (
        "chatter_analyze")


def signal_at(args, stage_line, signum, cpu_s=0.0, timeout=300.0):
    """Run chatter_analyze, send ``signum`` once stderr shows ``stage_line`` (and the process
    spent ``cpu_s`` more CPU); (exit status, stderr, seconds from the signal to the exit)."""
    proc = subprocess.Popen([str(exe()), *map(str, args)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    seen = []
    try:
        for line in proc.stderr:
            seen.append(line)
            if stage_line in line:
                break
        else:
            raise AssertionError(f"no {stage_line!r} on stderr: {''.join(seen)}")
        if cpu_s:
            start, end = proc_cpu_s(proc.pid), time.monotonic() + timeout
            while proc_cpu_s(proc.pid) - start < cpu_s and time.monotonic() < end:
                time.sleep(0.02)
        sent = time.monotonic()
        proc.send_signal(signum)
        _, rest = proc.communicate(timeout=timeout)
        took = time.monotonic() - sent
    finally:
        proc.kill()
    print(f"\n{stage_line}: {signal.Signals(signum).name} -> exit {proc.returncode} "
          f"{took:.2f} s after the signal")
    return proc.returncode, "".join(seen) + rest, took


def check_partial(out, signum, stages):
    """The partial report: summary.json and timeline.csv only; stopped in one of ``stages``."""
    names = {p.name for p in out.iterdir()}
    assert names == {"summary.json", "timeline.csv"}, names
    s = json.loads((out / "summary.json").read_text())
    assert s["complete"] is False
    assert s["interrupted"] is True
    assert set(s["outputs"]) == {"summary", "timeline"}
    name = signal.Signals(signum).name
    said = [p for p in s["problems"] if p.startswith(f"interrupted ({name})")]
    assert len(said) == 1, s["problems"]
    assert any(stage in said[0] for stage in stages), said
    rows = (out / "timeline.csv").read_text().splitlines()
    assert len(rows) == s["cycles"]["count"] + 1  # whole: every cycle's row, the header
    return s


@pytest.mark.parametrize(("stage", "signum", "stopped_in"), [
    ("reading", signal.SIGINT, ["after"]),
    ("reading", signal.SIGTERM, ["after"]),
    # the detector takes a fraction of a second: the signal may land in the figures
    ("observing the chatter", signal.SIGTERM, ["observing the chatter", "drawing the figures"]),
    ("drawing the figures", signal.SIGINT, ["drawing the figures"]),
    ("writing the report", signal.SIGTERM, ["writing the report"]),
])
def test_a_signal_in_each_stage_stops_it_with_the_partial_report(long_bag, tmp_path, stage,
                                                                  signum, stopped_in):
    out = tmp_path / "report"
    code, stderr, _ = signal_at([long_bag, "--out", out], f"long_session: {stage}", signum,
                                cpu_s=1.0 if stage == "reading" else 0.0)
    assert code == 128 + signum, stderr
    assert f"{signal.Signals(signum).name}: stopping" in stderr
    s = check_partial(out, signum, stopped_in)
    not_read = sum(s["messages"][t]["skipped"]["not_read"] for t in INPUT_TOPICS)
    if stage == "reading":
        assert not_read > 0
        assert 0.0 < s["stopped_at_s"] < s["bag"]["duration_s"]
    else:  # every message was read and analysed; what was left is the rest of the report
        assert not_read == 0
        assert s["cycles"]["count"] == pytest.approx(s["bag"]["duration_s"] * 50, abs=2)


def test_a_signal_to_a_parallel_run_while_a_worker_draws_stops_every_bag(long_bag, tmp_path):
    bags = two_copies(long_bag, tmp_path / "bags")
    out = tmp_path / "reports"
    # to the parent alone: it tells the workers, whatever stage each is in
    code, stderr, _ = signal_at([bags, "--out", out, "--jobs", "2"], ": drawing the figures",
                                signal.SIGTERM)
    assert code == 143, stderr
    for name in ("a", "b"):
        check_partial(out / name, signal.SIGTERM, ["after", "observing", "drawing",
                                                   "writing"])
    assert (out / "sessions.csv").read_text().count("\n") == 3
