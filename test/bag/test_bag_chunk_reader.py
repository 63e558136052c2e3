"""An intact MCAP bag is read a chunk at a time: the same run as message by message.

The chunk path cuts the analysed topics' messages out of each chunk by its message indexes
and counts the others from the indexes alone; a chunk that proves damaged hands over to the
bag reader, which reads past it. Either way the run (rows, level changes, accounting,
signals, ground truth) is the message-by-message run's.
"""

import numpy as np
import pytest
from conftest import BAGS

from chatter_monitor.bag import run_session
from chatter_monitor.bag.chunk_reader import ChunkReadError
from chatter_monitor.bag.pipeline import CYCLE_FIELDS
from chatter_monitor.bag.reader import BagReader

ANALYSED = {"/vehicle/speed", "/vehicle/imu", "/rear_suspension/joint_states",
            "/rear_tyre/wrench", "/ground_truth/operating_point", "/session/setup"}


def _same_run(a, b):
    for name in CYCLE_FIELDS:
        x, y = a.column(name), b.column(name)
        if x.dtype == object:
            assert (x == y).all(), name
        else:
            assert np.array_equal(x, y, equal_nan=True), name
    assert a.level_changes == b.level_changes
    assert a.read_counts == b.read_counts
    assert a.accounts == b.accounts
    assert a.problems == b.problems
    assert a.skipped == b.skipped
    assert a.input_stats == b.input_stats
    assert a.stopped_at_ns == b.stopped_at_ns
    assert a.signals.keys() == b.signals.keys()
    for name, s in a.signals.items():
        assert np.array_equal(s.t_ns, b.signals[name].t_ns)
        assert np.array_equal(s.values, b.signals[name].values)
    assert np.array_equal(a.ground_truth.values, b.ground_truth.values)


@pytest.fixture
def message_by_message(monkeypatch):
    """run_session with the chunk path switched off (every bag read by BagReader.messages)."""
    def run(path, settings, **kwargs):
        with monkeypatch.context() as m:
            m.setattr(BagReader, "chunks", lambda self, topics: None)
            return run_session(path, settings, **kwargs)
    return run


@pytest.mark.parametrize("fault", [None, "bad_crc", "unknown_topics"])
def test_chunk_by_chunk_is_the_message_by_message_run(faulty_bags, settings,
                                                      message_by_message, fault):
    path = BAGS / "braking_turn_chatter" if fault is None else faulty_bags[fault]
    _same_run(run_session(path, settings), message_by_message(path, settings))


def test_the_long_bag_and_a_stop_mid_run_give_the_same_run(long_bag, settings,
                                                             message_by_message):
    _same_run(run_session(long_bag, settings), message_by_message(long_bag, settings))
    polls = []

    def stop():
        polls.append(1)
        return 2 if len(polls) > 4 else 0  # polled once a block

    run = run_session(long_bag, settings, stop=stop)
    assert run.interrupted == 2
    for account in run.accounts.values():  # the topics only counted too: up to the stop
        assert account.read + account.not_read == account.listed, account
        assert account.not_read > 0 or account.listed == 1, account
        assert account.last_ns is None or account.last_ns <= run.stopped_at_ns, account


def test_the_chunks_of_an_intact_bag_hold_every_listed_message(long_bag):
    with BagReader(long_bag) as bag:
        chunks = bag.chunks(ANALYSED)
        assert chunks is not None
        got: dict[str, int] = {}
        last = None
        for c in chunks:
            times = [m.log_time_ns for m in c.messages]
            assert times == sorted(times)
            if times:
                assert last is None or times[0] >= last
                last = times[-1]
            for m in c.messages:
                got[m.topic] = got.get(m.topic, 0) + 1
            for topic, t in c.others.items():
                assert topic not in ANALYSED
                got[topic] = got.get(topic, 0) + t.size
        assert got == {t: i.listed for t, i in bag.info.topics.items()}


def test_a_damaged_chunk_raises_before_anything_of_it_is_given(faulty_bags):
    with BagReader(faulty_bags["bad_crc"]) as bag:
        chunks = bag.chunks(ANALYSED)
        given = []

        def read_all():
            for c in chunks:
                given.extend(c.messages)

        with pytest.raises(ChunkReadError):
            read_all()
        listed = sum(t.listed for t in bag.info.topics.values() if t.name in ANALYSED)
        assert 0 < len(given) < listed
        # what was given is the reader's first messages, to the one
        first = list(bag.messages(ANALYSED))[:len(given)]
        assert given == first
