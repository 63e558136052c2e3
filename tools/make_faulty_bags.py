"""Make damaged copies of a bundled session for the robustness tests (never committed).

    python tools/make_faulty_bags.py SOURCE_BAG OUT_DIR

writes, under OUT_DIR, one rosbag2 folder per fault:

- ``truncated``: the .mcap cut in the middle of its second chunk (no summary, no index);
- ``truncated_bare``: the same cut .mcap without its metadata.yaml (no index survives);
- ``bad_crc``: the second chunk's uncompressed-data CRC flipped (the data decompresses,
  the check fails);
- ``no_metadata``: the .mcap without its metadata.yaml;
- ``empty``: a bag with the topics but no messages;
- ``unknown_topics``: the bag plus a topic of a type no adapter knows (std_msgs/msg/String
  on /pit/notes);
- ``partial_inputs``: the bag without the IMU topic (no roll);
- ``fz_glitch``: three consecutive WrenchStamped messages from 3.0 s on with ``force.z`` =
  4.9e305 N (finite garbage; rosbags' chunk CRCs are 0, so storage cannot catch it);
- ``flipped_length``: the bag with uncompressed chunks and no CRCs (as rosbags writes), the
  length field of the first /rear_tyre/wrench message at or after 7.30 s with bit 16 flipped
  (its record now runs over the records after it, inside the chunk);
- ``cut_47``: the .mcap cut at 47 % of its size, metadata.yaml kept;
- ``unused_topic``: the bag plus the IMU's messages again on ``/vehicle/imu_front``, a topic
  of an input type the configuration does not use;
- ``wheel_speed_missing``: the bag as it is, and beside it ``wheel_speed_input.yaml``, a node
  parameter file that configures a wheel-speed input (``/rear_wheel/joint_states``) the bag
  lacks: ``chatter_analyze --config OUT_DIR/wheel_speed_input.yaml OUT_DIR/wheel_speed_missing``;
- ``no_summary``: the .mcap rewritten by the mcap library's own writer with
  ``use_statistics=False, use_summary_offsets=False``, without metadata.yaml (a valid MCAP
  whose only counts are its message indexes).

Offsets come from the MCAP summary's chunk index (the mcap library), so the damage lands
where it is meant to; rewritten bags are written with rosbags, or with the mcap library's
writer (:func:`rewrite_mcap`, whose options are the MCAP variants the tests write).
"""

from __future__ import annotations

import shutil
import struct
import sys
from pathlib import Path
from typing import Any

import yaml
from mcap.reader import make_reader
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

# Chunk record: opcode (1), record length (8), message start and end time (8 + 8),
# uncompressed size (8), then the uncompressed CRC (4)
_CRC_OFFSET = 1 + 8 + 8 + 8 + 8


def _mcap_file(bag: Path) -> Path:
    files = sorted(bag.glob("*.mcap"))
    if len(files) != 1:
        raise SystemExit(f"{bag}: expected one .mcap file, found {len(files)}")
    return files[0]


def _chunks(path: Path) -> list[tuple[int, int]]:
    """(start offset, length) of every chunk, from the summary's chunk index."""
    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
    if summary is None or not summary.chunk_indexes:
        raise SystemExit(f"{path}: no chunk index to damage")
    return sorted((c.chunk_start_offset, c.chunk_length) for c in summary.chunk_indexes)


def _copy(source: Path, target: Path) -> Path:
    if target.exists():
        shutil.rmtree(target)
    shutil.copytree(source, target)
    return _mcap_file(target)


def truncated(source: Path, target: Path) -> None:
    """Cut the .mcap inside its second chunk."""
    path = _copy(source, target)
    start, length = _chunks(path)[1]
    with path.open("r+b") as f:
        f.truncate(start + length // 2)


def truncated_bare(source: Path, target: Path) -> None:
    """The cut .mcap without its metadata.yaml: neither index survives."""
    truncated(source, target)
    (target / "metadata.yaml").unlink()


def bad_crc(source: Path, target: Path) -> None:
    """Flip the second chunk's CRC."""
    path = _copy(source, target)
    start, _ = _chunks(path)[1]
    with path.open("r+b") as f:
        f.seek(start + _CRC_OFFSET)
        crc = bytearray(f.read(4))
        crc[0] ^= 0xFF
        f.seek(start + _CRC_OFFSET)
        f.write(crc)


def no_metadata(source: Path, target: Path) -> None:
    """The storage file alone."""
    _copy(source, target)
    (target / "metadata.yaml").unlink()


def _rewrite(source: Path, target: Path, keep: set[str] | None, extra: bool,
             messages: bool = True, edit: Any = None, copy_topic: tuple[str, str] | None = None
             ) -> None:
    """Copy a bag through rosbags, keeping some topics and optionally adding foreign ones.

    ``edit(topic, log_time_ns, raw)`` gives each message's bytes to write (a damaged value);
    ``copy_topic`` (source, new) writes the source topic's messages on the new one too.
    """
    if target.exists():
        shutil.rmtree(target)
    store = get_typestore(Stores.ROS2_JAZZY)
    with AnyReader([source], default_typestore=store) as reader, \
            Writer(target, version=8, storage_plugin=StoragePlugin.MCAP) as writer:
        out = {}
        for conn in reader.connections:
            if keep is None or conn.topic in keep:
                out[conn.id] = writer.add_connection(conn.topic, conn.msgtype, typestore=store)
        if extra:
            notes = writer.add_connection("/pit/notes", "std_msgs/msg/String", typestore=store)
            string = store.types["std_msgs/msg/String"]
            for i in range(5):
                data = store.serialize_cdr(string(data=f"lap {i}"), "std_msgs/msg/String")
                writer.write(notes, reader.start_time + i * 1_000_000_000, data)
        copies = {}
        if copy_topic is not None:
            for conn in reader.connections:
                if conn.topic == copy_topic[0]:
                    copies[conn.id] = writer.add_connection(copy_topic[1], conn.msgtype,
                                                            typestore=store)
        if not messages:
            return
        for conn, stamp, raw in reader.messages():
            if conn.id in out:
                data = raw if edit is None else edit(conn.topic, stamp, bytes(raw))
                writer.write(out[conn.id], stamp, data)
            if conn.id in copies:
                writer.write(copies[conn.id], stamp, raw)


GLITCH_FZ = 4.9e305
"""force.z of the ``fz_glitch`` messages (N): finite, absurd"""
GLITCH_AT_S = 3.0
GLITCH_COUNT = 3


def fz_glitch(source: Path, target: Path) -> None:
    """Three WrenchStamped messages from GLITCH_AT_S on with force.z = GLITCH_FZ."""
    store = get_typestore(Stores.ROS2_JAZZY)
    with AnyReader([source], default_typestore=store) as reader:
        t0 = reader.start_time
    left = [GLITCH_COUNT]

    def edit(topic: str, t_ns: int, raw: bytes) -> bytes:
        if topic != "/rear_tyre/wrench" or t_ns < t0 + GLITCH_AT_S * 1e9 or not left[0]:
            return raw
        left[0] -= 1
        msg = store.deserialize_cdr(raw, "geometry_msgs/msg/WrenchStamped")
        msg.wrench.force.z = GLITCH_FZ
        return bytes(store.serialize_cdr(msg, "geometry_msgs/msg/WrenchStamped"))

    _rewrite(source, target, keep=None, extra=False, edit=edit)


FLIP_AT_S = 7.30
FLIP_BIT = 16
FLIP_TOPIC = "/rear_tyre/wrench"


def flipped_length(source: Path, target: Path) -> None:
    """Uncompressed chunks without CRCs; one message record's length with FLIP_BIT flipped."""
    rewrite_mcap(source, target, compression=CompressionType.NONE, enable_crcs=False)
    path = _mcap_file(target)
    with path.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        t0 = summary.statistics.message_start_time
        chunks = sorted(summary.chunk_indexes, key=lambda c: c.message_start_time)
        wrench = {cid for cid, ch in summary.channels.items() if ch.topic == FLIP_TOPIC}
    at = t0 + round(FLIP_AT_S * 1e9)
    chunk = next(c for c in chunks if c.message_end_time >= at)
    with path.open("r+b") as f:
        f.seek(chunk.chunk_start_offset)
        data = f.read(chunk.chunk_length)
    # the chunk record: opcode, length, start, end, uncompressed size, CRC, compression
    # (a 4-byte length and the string), records length, then the records
    (n,) = struct.unpack_from("<I", data, 1 + 8 + 8 + 8 + 8 + 4)
    records = 1 + 8 + 8 + 8 + 8 + 4 + 4 + n + 8
    pos = records
    while pos < len(data):
        opcode = data[pos]
        (length,) = struct.unpack_from("<Q", data, pos + 1)
        if opcode == 0x05:  # a message: channel (2), sequence (4), log time (8)
            (channel,) = struct.unpack_from("<H", data, pos + 9)
            (log,) = struct.unpack_from("<Q", data, pos + 9 + 2 + 4)
            if log >= at and channel in wrench:
                break
        pos += 9 + length
    else:
        raise SystemExit(f"{path}: no {FLIP_TOPIC} message at or after {FLIP_AT_S} s")
    with path.open("r+b") as f:
        f.seek(chunk.chunk_start_offset + pos + 1)
        f.write(struct.pack("<Q", length ^ (1 << FLIP_BIT)))


def cut_at(source: Path, target: Path, fraction: float) -> None:
    """The .mcap cut at ``fraction`` of its size."""
    path = _copy(source, target)
    with path.open("r+b") as f:
        f.truncate(int(path.stat().st_size * fraction))


def wheel_speed_missing(source: Path, target: Path, config: Path) -> None:
    """The bag as it is, and a node parameter file with a wheel-speed input it lacks."""
    _copy(source, target)
    repo = Path(__file__).resolve().parents[1]
    text = (repo / "config" / "chatter_monitor.yaml").read_text(encoding="utf-8")
    params = yaml.safe_load(text)
    params["/**"]["ros__parameters"]["inputs"]["wheel_speed"]["topic"] = (
        "/rear_wheel/joint_states")
    config.write_text(yaml.safe_dump(params, sort_keys=False), encoding="utf-8")


def rewrite_mcap(source: Path, target: Path, *, metadata: bool = True,
                 start_s: float | None = None, duration_s: float | None = None,
                 **options: Any) -> Path:
    """Copy a bag's MCAP file through the mcap library's own writer, with its ``options``.

    ``options`` are the writer's (``use_chunking``, ``compression``, ``chunk_size``,
    ``index_types``, ``use_statistics``, ``use_summary_offsets``, ``repeat_channels``,
    ``repeat_schemas``, ``enable_crcs``); ``start_s`` and ``duration_s`` keep only that
    slice of the session (seconds from its first message). The target folder gets
    metadata.yaml (its counts and times those of the copy) only with ``metadata``.
    """
    if target.exists():
        shutil.rmtree(target)
    target.mkdir(parents=True)
    mcap_path = target / f"{target.name}.mcap"
    counts: dict[str, int] = {}
    times: list[int] = []
    with _mcap_file(source).open("rb") as f, mcap_path.open("wb") as out:
        reader = make_reader(f)
        summary = reader.get_summary()
        first = summary.statistics.message_start_time if summary and summary.statistics else 0
        lo = None if start_s is None else first + round(start_s * 1e9)
        hi = None if duration_s is None else (lo or first) + round(duration_s * 1e9)
        writer = McapWriter(out, **options)
        writer.start(profile=reader.get_header().profile, library="make_faulty_bags")
        schemas: dict[int, int] = {}
        channels: dict[int, int] = {}
        for schema, channel, message in reader.iter_messages(starting_at=lo, ending_before=hi):
            if schema is not None and schema.id not in schemas:
                schemas[schema.id] = writer.register_schema(schema.name, schema.encoding,
                                                            schema.data)
            if channel.id not in channels:
                channels[channel.id] = writer.register_channel(
                    channel.topic, channel.message_encoding,
                    schemas.get(channel.schema_id, 0), dict(channel.metadata))
            writer.add_message(channels[channel.id], message.log_time, message.data,
                               message.publish_time, message.sequence)
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            times.append(message.log_time)
        for record in reader.iter_metadata():
            writer.add_metadata(record.name, dict(record.metadata))
        writer.finish()
    if metadata:
        _metadata_for(source, target, mcap_path, counts, min(times), max(times))
    return target


def _metadata_for(source: Path, target: Path, mcap_path: Path, counts: dict[str, int],
                  start_ns: int, end_ns: int) -> None:
    """The source's metadata.yaml with the copy's file, counts and times."""
    meta = yaml.safe_load((source / "metadata.yaml").read_text(encoding="utf-8"))
    info = meta["rosbag2_bagfile_information"]
    info["relative_file_paths"] = [mcap_path.name]
    info["starting_time"] = {"nanoseconds_since_epoch": start_ns}
    info["duration"] = {"nanoseconds": end_ns - start_ns}
    info["message_count"] = sum(counts.values())
    info["files"] = [{"path": mcap_path.name, "starting_time": info["starting_time"],
                      "duration": info["duration"], "message_count": info["message_count"]}]
    kept = []
    for entry in info.get("topics_with_message_count") or []:
        name = entry["topic_metadata"]["name"]
        if name in counts:
            kept.append({**entry, "message_count": counts[name]})
    info["topics_with_message_count"] = kept
    (target / "metadata.yaml").write_text(yaml.safe_dump(meta, sort_keys=False),
                                          encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    """Write every damaged copy."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    source, out = Path(args[0]), Path(args[1])
    out.mkdir(parents=True, exist_ok=True)
    truncated(source, out / "truncated")
    truncated_bare(source, out / "truncated_bare")
    bad_crc(source, out / "bad_crc")
    no_metadata(source, out / "no_metadata")
    _rewrite(source, out / "empty", keep=None, extra=False, messages=False)
    _rewrite(source, out / "unknown_topics", keep=None, extra=True)
    with AnyReader([source]) as reader:
        inputs = {c.topic for c in reader.connections} - {"/vehicle/imu"}
    _rewrite(source, out / "partial_inputs", keep=inputs, extra=False)
    fz_glitch(source, out / "fz_glitch")
    flipped_length(source, out / "flipped_length")
    cut_at(source, out / "cut_47", 0.47)
    _rewrite(source, out / "unused_topic", keep=None, extra=False,
             copy_topic=("/vehicle/imu", "/vehicle/imu_front"))
    wheel_speed_missing(source, out / "wheel_speed_missing", out / "wheel_speed_input.yaml")
    rewrite_mcap(source, out / "no_summary", metadata=False, use_statistics=False,
                 use_summary_offsets=False)
    for fault in sorted(p.name for p in out.iterdir() if p.is_dir()):
        print(out / fault)
    return 0


if __name__ == "__main__":
    sys.exit(main())
