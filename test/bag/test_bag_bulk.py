"""Bulk decoding of the inputs, direct packing of the outputs: as message by message.

The bag analysis decodes its inputs in bulk (msg_adapters.cdr) and packs its Float64
outputs itself; the answers must be those of decoding and serialising one message at a time.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import BAGS
from hypothesis import given
from hypothesis import strategies as st
from rosbags.typesys import Stores, get_typestore

from chatter_monitor.bag import pipeline
from chatter_monitor.bag.pipeline import run_session

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


def _one_by_one(monkeypatch):
    monkeypatch.setattr(pipeline, "bulk_adapter", lambda *args, **kwargs: None)
    monkeypatch.setattr(pipeline, "float64_multiarray_rows", lambda raws: None)


def _same(a, b):
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    return a == b


def assert_same_run(bulk, single):
    assert len(bulk.rows) == len(single.rows)
    for r, s in zip(bulk.rows, single.rows, strict=True):
        assert all(_same(x, y) for x, y in zip(r, s, strict=True)), (r, s)
    assert bulk.level_changes == single.level_changes
    assert bulk.input_stats == single.input_stats
    assert bulk.notes == single.notes
    assert bulk.problems == single.problems
    assert bulk.accounts == single.accounts
    assert set(bulk.signals) == set(single.signals)
    for name, sig in bulk.signals.items():
        np.testing.assert_array_equal(sig.t_ns, single.signals[name].t_ns)
        np.testing.assert_array_equal(sig.values, single.signals[name].values)
    assert (bulk.ground_truth is None) == (single.ground_truth is None)
    if bulk.ground_truth is not None:
        assert bulk.ground_truth.labels == single.ground_truth.labels
        np.testing.assert_array_equal(bulk.ground_truth.t_ns, single.ground_truth.t_ns)
        np.testing.assert_array_equal(bulk.ground_truth.values, single.ground_truth.values)


@pytest.mark.parametrize("name", ["braking_turn_chatter"])
def test_a_bundled_session_gives_the_same_rows_decoded_in_bulk(name, settings, monkeypatch):
    bag = BAGS / name
    if not (bag / "metadata.yaml").is_file():
        pytest.skip("bundled bag missing (make bags)")
    bulk = run_session(bag, settings)
    assert len(bulk.rows) > 500
    _one_by_one(monkeypatch)
    assert_same_run(bulk, run_session(bag, settings))


def test_a_damaged_session_gives_the_same_account_decoded_in_bulk(faulty_bags, settings,
                                                                   monkeypatch):
    runs = {}
    for fault, path in sorted(faulty_bags.items()):
        runs[fault] = run_session(path, settings)
    _one_by_one(monkeypatch)
    for fault, path in sorted(faulty_bags.items()):
        assert_same_run(runs[fault], run_session(path, settings))


@given(st.floats(width=64))
def test_float64_outputs_are_packed_as_rosbags_serialises_them(value):
    from msg_adapters.cdr import float64_cdr

    msg = TYPESTORE.types["std_msgs/msg/Float64"](data=value)
    assert float64_cdr(value) == bytes(TYPESTORE.serialize_cdr(msg, "std_msgs/msg/Float64"))
