"""The offline cycles a block at a time on the array path: the node's cycle, to rounding.

Each bag's cycles are run by chatter_monitor.bag.cycle_runner.BlockCycles (the model on
arrays, then the node's state cycle by cycle) and, on the very same estimates, ages and
counts, by the node's own OnlineAnalyzer and HealthMonitor one cycle at a time: the levels,
statuses and crossings must be the same at every cycle, the figures the same within 1e-9
(the critical speed and the margin within the searches' tolerance on the root, XTOL: each
stops within it, on brackets of its own).
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from conftest import BAGS, BUNDLED

import chatter_monitor.bag.cycle_runner as cycle_runner
from chatter_monitor.bag.pipeline import run_session
from chatter_monitor.bag.results import ResultsWriter
from chatter_monitor.health import HealthMonitor
from chatter_monitor.inputs import InputDispatcher
from chatter_monitor.model import MODE_NAMES
from chatter_monitor.model.critical_speed import XTOL
from chatter_monitor.online import OnlineAnalyzer

FIGURES = [f"{m}_{q}" for m in MODE_NAMES for q in ("frequency_hz", "damping_ratio",
                                                     "real_part")]


def _run_capturing(bag, settings, monkeypatch, **kwargs):
    """run_session, and every cycle's input as the block cycles were given it."""
    seen = []
    queue = cycle_runner.BlockCycles.cycle

    def cycle(self, inp):
        seen.append(inp)
        queue(self, inp)

    with monkeypatch.context() as m:
        m.setattr(cycle_runner.BlockCycles, "cycle", cycle)
        run = run_session(bag, settings, **kwargs)
    return run, seen


def _node_rows(run, inputs, settings):
    """The node's cycle on the same inputs: (level, status, crossing, figures...) per cycle."""
    config = settings.config
    analyzer = OnlineAnalyzer(run.parameters.params,
                              risk_every=int(config["analysis.risk_every"]),
                              speed_range=config.speed_range, input_sd=config.input_sd)
    health = HealthMonitor(config.thresholds)
    timeouts = InputDispatcher(config).timeouts()
    rows = []
    for inp in inputs:
        r = analyzer.cycle(inp.estimate, inp.observed)
        level, _ = health.update(r, inp.ages, timeouts, faulty=inp.faulty, t_ns=inp.t_ns)
        modes = [math.nan] * 9
        if r.report is not None:
            modes = [x for name in MODE_NAMES for m in [r.report.modes.by_name(name)]
                     for x in (m.frequency_hz, m.damping_ratio, m.real_part)]
        rows.append((int(level), r.status, r.crossing, modes, r.critical_speed,
                     r.speed_margin, r.chatter_risk))
    return rows


def _assert_close(got, want, scale, what):
    if math.isnan(want):
        assert math.isnan(got), what
    else:
        assert abs(got - want) <= 1e-9 * scale, (what, got, want)


@pytest.mark.parametrize("name", BUNDLED)
def test_the_block_cycles_are_the_node_s_cycles(name, settings, monkeypatch):
    bag = BAGS / name
    if not (bag / "metadata.yaml").is_file():
        pytest.skip("bundled bag missing (make bags)")
    run, inputs = _run_capturing(bag, settings, monkeypatch)
    node = _node_rows(run, inputs, settings)
    assert len(run.rows) == len(node) > 300
    crossings = set()
    for row, (level, status, crossing, modes, crit, margin, risk) in zip(
            run.rows, node, strict=True):
        assert (row.level, row.status, row.crossing) == (level, status, crossing), row
        crossings.add(crossing)
        for field, want in zip(FIGURES, modes, strict=True):
            _assert_close(getattr(row, field), want, abs(want), field)
        # both searches stop within the refinement's tolerance of the root, XTOL m/s
        _assert_close(row.critical_speed, crit, XTOL / 1e-9, "critical_speed")
        _assert_close(row.speed_margin, margin, XTOL / 1e-9, "speed_margin")
        _assert_close(row.chatter_risk, risk, 1.0, "chatter_risk")
    assert "found" in crossings  # the sessions exercise the warm and the full search
    changes = [(c.t_ns, int(c.after)) for c in run.level_changes]
    expected = [(inp.t_ns, n[0]) for k, (inp, n) in enumerate(zip(inputs, node, strict=True))
                if k == 0 or n[0] != node[k - 1][0]]
    assert changes == expected


def test_the_blocks_boundaries_change_no_answer(settings, monkeypatch):
    bag = BAGS / "braking_turn_chatter"
    if not (bag / "metadata.yaml").is_file():
        pytest.skip("bundled bag missing (make bags)")
    whole = run_session(bag, settings)
    monkeypatch.setattr(cycle_runner, "_BLOCK", 37)
    monkeypatch.setattr(cycle_runner, "_SAMPLE", 5)
    pieces = run_session(bag, settings)
    assert pieces.level_changes == whole.level_changes
    assert np.array_equal(pieces.column("crossing"), whole.column("crossing"))
    for field in [*FIGURES, "chatter_risk"]:
        np.testing.assert_allclose(pieces.column(field), whole.column(field), rtol=1e-9,
                                   atol=1e-12, equal_nan=True)
    np.testing.assert_allclose(pieces.column("critical_speed"), whole.column("critical_speed"),
                               rtol=2e-9, equal_nan=True)


def test_the_results_bag_has_every_cycle_and_a_failing_writer_says_why(settings, tmp_path):
    bag = BAGS / "braking_turn_chatter"
    if not (bag / "metadata.yaml").is_file():
        pytest.skip("bundled bag missing (make bags)")
    run = run_session(bag, settings, sink=functools.partial(
        ResultsWriter, tmp_path / "results", settings.config))
    assert run.sink_counts["/chatter_monitor/speed_margin"] == len(run.rows)
    assert run.sink_counts["/diagnostics"] >= len(run.level_changes)
    taken = tmp_path / "taken"
    taken.mkdir()  # the results bag cannot be written where a folder already is
    with pytest.raises(Exception, match="exists"):
        run_session(bag, settings, sink=functools.partial(ResultsWriter, taken,
                                                          settings.config))
