"""The analysis cycles in a second process: the same run as in the reading one, to the bit.

A long bag's cycles run in a child process beside the reading (chatter_monitor.bag.
cycle_runner); everything they produce (rows, level changes, the results bag) must be what
running them inline produces, and a child that fails must say so, not hang or lose it.
"""

from __future__ import annotations

import dataclasses
import functools

import pytest
from conftest import BAGS
from test_bag_bulk import assert_same_run

from chatter_monitor.bag.cycle_runner import CycleWorkerError
from chatter_monitor.bag.pipeline import run_session
from chatter_monitor.bag.reader import BagReader
from chatter_monitor.bag.results import ResultsWriter


def _messages(results_dir):
    with BagReader(results_dir) as reader:
        return [(m.topic, m.log_time_ns, bytes(m.raw)) for m in reader.messages()]


@pytest.fixture(scope="module")
def bag():
    bag = BAGS / "braking_turn_chatter"
    if not (bag / "metadata.yaml").is_file():
        pytest.skip("bundled bag missing (make bags)")
    return bag


def test_the_cycles_in_a_second_process_give_the_same_run(bag, settings, tmp_path):
    runs = {}
    for worker in (True, False):
        results = tmp_path / f"results_{worker}"
        runs[worker] = run_session(
            bag, dataclasses.replace(settings, cycle_worker=worker),
            sink=functools.partial(ResultsWriter, results, settings.config))
        assert runs[worker].cycles_in_worker is worker
    child, inline = runs[True], runs[False]
    assert len(child.rows) > 500
    assert len(child.level_changes) >= 3  # STALE/OK, WARN, ERROR: the chatter bag's
    assert_same_run(child, inline)  # every row's every field, bit for bit (NaN as NaN)
    assert child.sink_counts == inline.sink_counts
    assert child.sink_counts["/diagnostics"] > 0
    assert _messages(tmp_path / "results_True") == _messages(tmp_path / "results_False")


def test_a_bag_this_short_runs_its_cycles_inline_unless_told(bag, settings):
    assert run_session(bag, settings).cycles_in_worker is False  # 21 282 messages


def test_a_failing_child_is_reported_with_its_error(bag, settings, tmp_path):
    taken = tmp_path / "results"
    taken.mkdir()  # the results bag cannot be written where a folder already is
    sink = functools.partial(ResultsWriter, taken, settings.config)
    with pytest.raises(CycleWorkerError, match="exists"):
        run_session(bag, dataclasses.replace(settings, cycle_worker=True), sink=sink)
    with pytest.raises(Exception, match="exists"):  # inline: the writer's own error
        run_session(bag, dataclasses.replace(settings, cycle_worker=False), sink=sink)


def test_a_reading_side_that_fails_ends_the_child(settings):
    from chatter_monitor.bag.cycle_runner import WorkerCycles
    from chatter_monitor.config_paths import reference_parameters_path
    from chatter_monitor.model import load_parameters

    params = load_parameters(reference_parameters_path())
    runner = WorkerCycles(params, settings.config, {"speed": 0.5})
    child = runner._process
    seen_alive = []

    def read_and_fail():
        with runner:
            seen_alive.append(child.is_alive())
            raise RuntimeError("reading failed")  # before finish(): nobody waits for it

    with pytest.raises(RuntimeError, match="reading failed"):
        read_and_fail()
    assert seen_alive == [True]
    assert not child.is_alive()
    assert child.exitcode == -9  # killed: it ignores SIGINT and SIGTERM
