"""Long sessions for the bag benchmark: a simulated bag tiled end to end, stamps shifted.

Simulating the nonlinear model for 30 minutes would take hours, so a long session repeats a
bundled one's messages (``bags/braking_turn_chatter``), each copy's log times and header
stamps shifted by the tile period (the source's span rounded up to a multiple of 20 ms, the
common period of every sensor, plus 20 ms); at each seam the signals jump back to the start
of the manoeuvre. ``/session/setup`` is kept once, at the start. Stamps are patched in the
raw CDR (bytes 4-12: the header stamp, after the encapsulation header), nothing is
re-serialised; the bag is written with rosbags as zstd MCAP, streamed, and cached under
``out/bench/bags/`` with a stamp naming its source.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import struct
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

if TYPE_CHECKING:
    from collections.abc import Iterator

__all__ = ["CACHE_DIR", "SOURCE_BAG", "TILE_STEP_NS", "SourceMessage", "load_source",
           "shift_stamp", "tiled_bag", "tiled_messages"]

REPO = Path(__file__).resolve().parents[1]
SOURCE_BAG = REPO / "bags" / "braking_turn_chatter"
"""The bundled session the long ones are tiled from."""
CACHE_DIR = REPO / "out" / "bench" / "bags"
"""Where tiled bags are kept between runs (out/ is gitignored)."""
TILE_STEP_NS = 20_000_000
"""Tile periods are multiples of this: 1 / the sensors' rates' greatest common divisor
(100, 200, 500, 50 Hz: 50 Hz)."""
_STAMPED = {"geometry_msgs/msg/TwistStamped", "sensor_msgs/msg/Imu",
            "sensor_msgs/msg/JointState", "geometry_msgs/msg/WrenchStamped"}
_ONCE = {"std_msgs/msg/String"}
_STAMP = struct.Struct("<iI")
_VERSION = 1
"""bump when the tiling changes: cached bags of another version are rebuilt"""


class SourceMessage(NamedTuple):
    """One raw message of the source (or of a tile)."""

    topic: str
    msgtype: str
    log_time_ns: int
    raw: bytes


class Source(NamedTuple):
    """The source bag, held in memory."""

    messages: list[SourceMessage]
    topics: list[tuple[str, str]]
    """(topic, msgtype), in connection order"""
    custom_data: dict[str, str]
    start_ns: int
    end_ns: int
    digest: str
    """sha256 of the source's storage file and metadata (the cache key)"""


def load_source(path: Path = SOURCE_BAG) -> Source:
    """Every raw message of the source bag, in log-time order, and its topics."""
    import yaml
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    h = hashlib.sha256()
    for f in sorted(path.iterdir()):
        if f.is_file():
            h.update(f.name.encode())
            h.update(f.read_bytes())
    meta = yaml.safe_load((path / "metadata.yaml").read_text(encoding="utf-8"))
    custom = dict(meta["rosbag2_bagfile_information"].get("custom_data") or {})
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        topics = [(c.topic, c.msgtype) for c in reader.connections]
        messages = [SourceMessage(c.topic, c.msgtype, int(t), bytes(raw))
                    for c, t, raw in reader.messages()]
    if not messages:
        raise ValueError(f"{path}: no messages")
    return Source(messages, topics, {str(k): str(v) for k, v in custom.items()},
                  messages[0].log_time_ns, messages[-1].log_time_ns, h.hexdigest())


def shift_stamp(raw: bytes, shift_ns: int) -> bytes:
    """A stamped message's CDR with its header stamp moved by ``shift_ns``."""
    if raw[1] != 1:  # encapsulation: CDR_LE is 0x0001 (what rmw and rosbags write)
        raise ValueError("only little-endian CDR is handled")
    sec, nsec = _STAMP.unpack_from(raw, 4)
    sec, nsec = divmod(sec * 1_000_000_000 + nsec + shift_ns, 1_000_000_000)
    return raw[:4] + _STAMP.pack(sec, nsec) + raw[12:]


def tile_period_ns(source: Source) -> int:
    """The shift between copies: the span rounded up to TILE_STEP_NS, plus one step."""
    span = source.end_ns - source.start_ns
    return (span // TILE_STEP_NS + 2) * TILE_STEP_NS


def tiled_messages(source: Source, duration_s: float) -> Iterator[SourceMessage]:
    """The source repeated with shifted stamps, in log-time order, ``duration_s`` long."""
    period = tile_period_ns(source)
    end = source.start_ns + round(duration_s * 1e9)
    k = 0
    while True:
        shift = k * period
        for m in source.messages:
            t = m.log_time_ns + shift
            if t > end:
                return
            if k and m.msgtype in _ONCE:
                continue
            raw = shift_stamp(m.raw, shift) if m.msgtype in _STAMPED and shift else m.raw
            yield SourceMessage(m.topic, m.msgtype, t, raw)
        k += 1


def _write(target: Path, source: Source, duration_s: float) -> int:
    from rosbags.rosbag2 import Writer
    from rosbags.rosbag2.enums import CompressionFormat, CompressionMode, StoragePlugin
    from rosbags.typesys import Stores, get_typestore

    typestore = get_typestore(Stores.ROS2_JAZZY)
    writer = Writer(target, version=8, storage_plugin=StoragePlugin.MCAP)
    writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    for key, value in source.custom_data.items():
        writer.set_custom_data(key, value)
    writer.set_custom_data("chatter_monitor.bench.tiled", json.dumps({
        "source": source.digest, "duration_s": duration_s,
        "tile_period_s": tile_period_ns(source) * 1e-9,
        "note": "the source session repeated with shifted stamps (bench."
                "longbag); the setup above is the source's"}))
    n = 0
    with writer:
        conns = {topic: writer.add_connection(topic, msgtype, typestore=typestore)
                 for topic, msgtype in source.topics}
        for m in tiled_messages(source, duration_s):
            writer.write(conns[m.topic], m.log_time_ns, m.raw)
            n += 1
    return n


def tiled_bag(duration_s: float, *, source_path: Path = SOURCE_BAG,
              cache_dir: Path = CACHE_DIR, log: object = None) -> Path:
    """A ``duration_s`` session tiled from ``source_path``: built once, then from the cache.

    Returns the bag folder (``cache_dir/tiled_<seconds>s_<source digest>``).
    """
    source_digest = _quick_digest(source_path)
    name = f"tiled_{round(duration_s)}s_{source_digest[:12]}"
    path = cache_dir / name
    stamp = cache_dir / f"{name}.json"
    if path.is_dir() and stamp.is_file():
        try:
            if json.loads(stamp.read_text())["version"] == _VERSION:
                return path
        except (ValueError, KeyError, OSError):
            pass
    if log is not None:
        print(f"[bench] making a {duration_s:g} s session tiled from {source_path.name} in "
              f"{path} (once; cached)", file=log, flush=True)  # type: ignore[arg-type]
    source = load_source(source_path)
    cache_dir.mkdir(parents=True, exist_ok=True)
    staging = cache_dir / f".{name}.partial"
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir()
    try:
        n = _write(staging / name, source, duration_s)
        shutil.rmtree(path, ignore_errors=True)
        (staging / name).rename(path)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    stamp.write_text(json.dumps({"version": _VERSION, "source": str(source_path),
                                 "digest": source.digest, "duration_s": duration_s,
                                 "messages": n}))
    return path


def _quick_digest(path: Path) -> str:
    """sha256 over the source's file names, sizes and metadata (cheap; the cache key)."""
    h = hashlib.sha256(str(_VERSION).encode())
    for f in sorted(path.iterdir()):
        if f.is_file():
            h.update(f"{f.name}:{f.stat().st_size}".encode())
    meta = path / "metadata.yaml"
    if meta.is_file():
        h.update(meta.read_bytes())
    return h.hexdigest()
