"""Every MCAP layout the format allows gives the same analysis (the conformance suite's axes).

A slice of bags/braking_turn_chatter is rewritten by the mcap library's own writer with
each of its options (tools/make_faulty_bags.rewrite_mcap): chunked or not; zstd, lz4 or
no compression; small chunks; with or without message indexes, chunk indexes, statistics,
summary offsets, repeated schemas and channels, CRCs; with or without metadata.yaml. Each
is analysed by run_session and must give the cycles, the per-topic counts and the
completeness of the slice written with the writer's defaults. The whole bag without
statistics and summary offsets (the layout whose analysis once never ended) must give the
bundled bag's analysis itself.
"""

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest
from mcap.writer import CompressionType, IndexType

from chatter_monitor.bag import AnalysisSettings, BagReader
from chatter_monitor.bag.pipeline import CYCLE_FIELDS, run_session

REPO = Path(__file__).resolve().parents[2]
SOURCE = REPO / "bags" / "braking_turn_chatter"
SLICE = {"start_s": 1.5, "duration_s": 2.5}

_spec = importlib.util.spec_from_file_location("make_faulty_bags",
                                               REPO / "tools" / "make_faulty_bags.py")
make_faulty_bags = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(make_faulty_bags)

NO_INDEX = IndexType.NONE
CHUNKS_ONLY = IndexType.CHUNK  # chunk indexes, no message indexes
MESSAGES_ONLY = IndexType.MESSAGE  # message indexes, no chunk index

VARIANTS = {
    "defaults_no_metadata": {"metadata": False},
    "unchunked": {"use_chunking": False},
    "unchunked_no_metadata": {"use_chunking": False, "metadata": False},
    "unchunked_no_summary": {"use_chunking": False, "use_statistics": False,
                             "use_summary_offsets": False, "index_types": NO_INDEX,
                             "metadata": False},
    "lz4": {"compression": CompressionType.LZ4},
    "lz4_no_metadata": {"compression": CompressionType.LZ4, "metadata": False},
    "uncompressed": {"compression": CompressionType.NONE},
    "uncompressed_no_crcs": {"compression": CompressionType.NONE, "enable_crcs": False,
                             "metadata": False},
    "chunks_4kb": {"chunk_size": 4096},
    "chunks_4kb_no_metadata": {"chunk_size": 4096, "metadata": False},
    "no_indexes": {"chunk_size": 4096, "index_types": NO_INDEX},
    "no_indexes_no_metadata": {"chunk_size": 4096, "index_types": NO_INDEX,
                               "metadata": False},
    "no_message_indexes": {"chunk_size": 4096, "index_types": CHUNKS_ONLY,
                           "metadata": False},
    "no_chunk_indexes": {"chunk_size": 4096, "index_types": MESSAGES_ONLY,
                         "metadata": False},
    "no_statistics": {"use_statistics": False},
    "no_statistics_no_metadata": {"use_statistics": False, "metadata": False},
    "no_summary_offsets_no_metadata": {"use_summary_offsets": False, "metadata": False},
    "no_repeated_records": {"repeat_channels": False, "repeat_schemas": False,
                            "metadata": False},
    "nothing_repeated_or_indexed": {"chunk_size": 4096, "repeat_channels": False,
                                    "repeat_schemas": False, "index_types": NO_INDEX,
                                    "use_statistics": False, "use_summary_offsets": False,
                                    "metadata": False},
    "no_crcs": {"enable_crcs": False},
    "no_crcs_no_metadata": {"enable_crcs": False, "metadata": False},
}


def analysed(path):
    """The parts of the analysis every layout must agree on."""
    run = run_session(path, AnalysisSettings.load())
    columns = {name: run.column(name) for name in CYCLE_FIELDS}
    return run, columns


def same_columns(a, b):
    assert a.keys() == b.keys()
    for name in a:
        x, y = a[name], b[name]
        if x.dtype.kind == "f":
            assert np.array_equal(x, y, equal_nan=True), name
        else:
            assert list(x) == list(y), name


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    if not (SOURCE / "metadata.yaml").is_file():
        pytest.skip("bundled bag missing (make bags)")
    path = make_faulty_bags.rewrite_mcap(SOURCE, tmp_path_factory.mktemp("ref") / "slice",
                                         **SLICE)
    return analysed(path)


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_every_mcap_layout_gives_the_same_analysis(reference, tmp_path, name):
    options = dict(VARIANTS[name])
    metadata = options.pop("metadata", True)
    path = make_faulty_bags.rewrite_mcap(SOURCE, tmp_path / name, metadata=metadata,
                                         **SLICE, **options)
    assert (path / "metadata.yaml").is_file() == metadata
    ref_run, ref_columns = reference
    run, columns = analysed(path)
    assert len(run.rows) == len(ref_run.rows) > 100
    same_columns(columns, ref_columns)
    assert run.read_counts == ref_run.read_counts
    assert run.info.start_ns == ref_run.info.start_ns
    assert run.info.end_ns == ref_run.info.end_ns
    assert run.lost == []
    # every message was read: nothing keeps it from complete, whatever index it has
    assert run.problems == [], run.problems
    assert run.complete
    if not metadata:
        assert any("no metadata.yaml" in n for n in run.notes)
    with BagReader(path) as bag:  # the bag's own counts, before it is read
        assert {t: i.count for t, i in bag.info.topics.items()} == ref_run.read_counts
        assert bag.info.index == ("metadata.yaml" if metadata else "mcap summary"
                                  if options.get("use_statistics", True) else "none")


def test_the_whole_bag_without_statistics_or_summary_offsets_is_the_bundled_analysis(
        tmp_path, bundled_reports):
    """The layout whose analysis never ended: finished, and the bundled bag's report."""
    from chatter_monitor.bag import analyse_bag

    path = make_faulty_bags.rewrite_mcap(SOURCE, tmp_path / "no_summary", metadata=False,
                                         use_statistics=False, use_summary_offsets=False)
    outcome = analyse_bag(path, tmp_path / "out", AnalysisSettings.load(), figures=False)
    assert outcome.exit_code == 0, outcome.error
    mine = json.loads((tmp_path / "out" / "summary.json").read_text())
    bundled = json.loads((bundled_reports["braking_turn_chatter"] / "summary.json").read_text())
    assert mine["complete"] is True
    assert mine["index"]["source"] == "none"
    for key in ("prediction", "comparison", "cycles", "observed"):
        assert mine[key] == bundled[key], key
    assert {t: m["read"] for t, m in mine["messages"].items()} == {
        t: m["read"] for t, m in bundled["messages"].items()}
    assert mine["bag"]["duration_s"] == bundled["bag"]["duration_s"]
    assert ((tmp_path / "out" / "timeline.csv").read_text()
            == (bundled_reports["braking_turn_chatter"] / "timeline.csv").read_text())


@pytest.mark.parametrize(("start_ns", "duration_ns"), [(0, 10**18), (None, 10**6)])
def test_the_cycles_span_the_messages_read_whatever_metadata_yaml_says(
        reference, tmp_path, start_ns, duration_ns):
    import yaml

    path = make_faulty_bags.rewrite_mcap(SOURCE, tmp_path / "lying", **SLICE)
    meta = yaml.safe_load((path / "metadata.yaml").read_text())
    info = meta["rosbag2_bagfile_information"]
    first = info["starting_time"]["nanoseconds_since_epoch"]
    info["starting_time"]["nanoseconds_since_epoch"] = first if start_ns is None else start_ns
    info["duration"]["nanoseconds"] = duration_ns
    (path / "metadata.yaml").write_text(yaml.safe_dump(meta))
    ref_run, ref_columns = reference
    run, columns = analysed(path)
    same_columns(columns, ref_columns)
    assert (run.info.start_ns, run.info.end_ns) == (ref_run.info.start_ns, ref_run.info.end_ns)
    assert run.complete
