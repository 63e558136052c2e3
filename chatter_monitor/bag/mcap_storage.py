"""MCAP storage read with the mcap library chunk by chunk, past the chunks that are damaged.

Chunks are listed from the summary's chunk index, else from one pass over the records up to
where the file breaks off; each is read and CRC-checked on its own, so a damaged one is skipped.
A chunk whose records disagree with its message indexes (a damaged length field, which no CRC
catches where the writer left it 0) is read where those indexes say, record by record, so
only the damaged records are lost (docs/failures.md#bag-tools).
"""

from __future__ import annotations

import bisect
import contextlib
from dataclasses import dataclass, field
from operator import attrgetter
from typing import TYPE_CHECKING, Any, NamedTuple

from mcap.data_stream import ReadDataStream
from mcap.exceptions import EndOfFile, McapError
from mcap.opcode import Opcode
from mcap.reader import SeekingReader
from mcap.records import Channel, Chunk, Message, MessageIndex, Metadata, Schema, Statistics
from mcap.stream_reader import CRCValidationError, StreamReader, breakup_chunk

from chatter_monitor.bag.chunk_records import index_counts, leading_records, salvage

if TYPE_CHECKING:
    from collections.abc import Callable, Collection, Iterator
    from pathlib import Path

__all__ = ["LostSpan", "McapFile", "McapStorage", "NotMcapError", "RawMessage", "TopicSpan"]

_RECORD_LIMIT = 1 << 30
"""Largest record read (bytes): a damaged length field must not make a huge allocation."""
_MAGIC_SIZE = 8


class NotMcapError(Exception):
    """The file is not MCAP (no MCAP magic at its start)."""


class RawMessage(NamedTuple):
    """One message as stored: topic, type, log time, CDR bytes."""

    topic: str
    msgtype: str
    log_time_ns: int
    raw: bytes


_TIME = attrgetter("log_time_ns")


class TopicSpan(NamedTuple):
    """Messages of one topic in a stretch of the file: how many, first and last log time."""

    count: int
    first_ns: int
    last_ns: int


def _span(index: MessageIndex) -> TopicSpan:
    times = [t for t, _ in index.records]
    return TopicSpan(len(times), min(times), max(times))


def _spans_of(records: list[Any]) -> dict[int, TopicSpan]:
    """Per channel, the messages among a chunk's records (a chunk without message indexes)."""
    times: dict[int, list[int]] = {}
    for r in records:
        if isinstance(r, Message):
            times.setdefault(r.channel_id, []).append(r.log_time)
    return {cid: TopicSpan(len(t), min(t), max(t)) for cid, t in times.items()}


class LostSpan(NamedTuple):
    """Messages that could not be read: one damaged chunk, or all after the file breaks off."""

    file: str
    offset: int
    """byte offset of the damaged chunk, or where the file breaks off"""
    kind: str
    """``chunk`` (one chunk lost, the rest read), ``records`` (some records of a chunk lost,
    its other messages read) or ``cut`` (nothing after it readable)"""
    reason: str
    start_ns: int | None
    """the lost messages were logged from here: the first lost one's log time (a chunk's
    start) or, where that is gone, the last readable message's before them"""
    end_ns: int | None
    """to here: the last lost one's log time (a chunk's end); after a cut the end the bag's
    index gives (:attr:`chatter_monitor.bag.reader.BagReader.lost`), None without one"""
    per_topic: dict[str, TopicSpan] | None
    """lost messages per topic from the chunk's message indexes; None where they are lost"""


def _why(err: BaseException) -> str:
    if isinstance(err, CRCValidationError):
        return (f"checksum mismatch (CRC {err.expected:#010x} recorded, {err.actual:#010x} "
                "computed)")
    if isinstance(err, EndOfFile):
        return "the file ends inside it"
    return f"{type(err).__name__}: {err}"


@dataclass
class _Chunk:
    """A chunk as listed by the chunk index or by the pass over the file."""

    file: McapFile
    offset: int
    start_ns: int
    end_ns: int
    index_offsets: dict[int, int] = field(default_factory=dict)
    """channel id -> offset of its message index record (from the chunk index)"""
    spans: dict[int, TopicSpan] | None = None
    """channel id -> its messages in the chunk (from the message indexes read in the pass)"""

    def channel_ids(self) -> set[int] | None:
        """Channels with messages in the chunk, None when not known."""
        if self.index_offsets:
            return set(self.index_offsets)
        return set(self.spans) if self.spans else None


class McapFile:
    """One MCAP storage file: its channels, schemas, chunks, statistics and damage."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.size = path.stat().st_size
        self._f = path.open("rb")
        self.channels: dict[int, Channel] = {}
        self.schemas: dict[int, Schema] = {}
        self.chunks: list[_Chunk] = []
        self.statistics: Statistics | None = None
        self.metadata: dict[str, dict[str, str]] = {}
        """Metadata records (name -> key-values): rosbag2 writes its own"""
        self.has_summary = False
        self.cut: LostSpan | None = None
        """where the file breaks off, if it does"""
        self.loose_messages = False
        """Message records outside chunks (an unchunked file)"""
        self.loose: dict[int, TopicSpan] = {}
        """channel id -> its messages outside chunks (found by the pass over the records)"""
        try:
            self._scan()
        except BaseException:
            self._f.close()
            raise

    def close(self) -> None:
        """Close the file."""
        self._f.close()

    def read_bytes(self, offset: int, size: int) -> bytes:
        """Up to ``size`` bytes of the file from ``offset`` (fewer where it ends)."""
        self._f.seek(offset)
        return self._f.read(size)

    # -- listing ----------------------------------------------------------------------

    def _scan(self) -> None:
        try:
            reader = SeekingReader(self._f, record_size_limit=_RECORD_LIMIT)
        except (McapError, OSError, ValueError) as err:
            raise NotMcapError(f"{self.path}: not an MCAP file ({err})") from err
        summary = None
        with contextlib.suppress(Exception):  # a damaged or missing footer: read record by record
            summary = reader.get_summary()
        if summary is not None and summary.chunk_indexes:
            self.has_summary = True
            self.channels.update(summary.channels)
            self.schemas.update(summary.schemas)
            self.statistics = summary.statistics
            for ci in summary.chunk_indexes:
                self.chunks.append(_Chunk(self, ci.chunk_start_offset, ci.message_start_time,
                                          ci.message_end_time, dict(ci.message_index_offsets)))
            with contextlib.suppress(Exception):  # metadata records are optional extras
                for m in reader.iter_metadata():
                    self.metadata[m.name] = dict(m.metadata)
        else:
            self._pass_over_records()
        self._learn_channels()

    def _pass_over_records(self) -> None:
        """List chunks, message indexes, channels and schemas up to where the file breaks."""
        f = self._f
        f.seek(0)
        pos = _MAGIC_SIZE
        last: _Chunk | None = None
        try:
            for rec in StreamReader(f, emit_chunks=True, record_size_limit=_RECORD_LIMIT).records:
                if isinstance(rec, Chunk):
                    last = _Chunk(self, pos, rec.message_start_time, rec.message_end_time,
                                  spans={})
                    self.chunks.append(last)
                elif isinstance(rec, MessageIndex):
                    if last is not None and last.spans is not None and rec.records:
                        last.spans[rec.channel_id] = _span(rec)
                        last.index_offsets[rec.channel_id] = pos
                elif isinstance(rec, Channel):
                    self.channels[rec.id] = rec
                elif isinstance(rec, Schema):
                    self.schemas[rec.id] = rec
                elif isinstance(rec, Message):
                    self.loose_messages = True
                    have = self.loose.get(rec.channel_id)
                    t = rec.log_time
                    self.loose[rec.channel_id] = TopicSpan(1, t, t) if have is None else (
                        TopicSpan(have.count + 1, min(have.first_ns, t), max(have.last_ns, t)))
                elif isinstance(rec, Metadata):
                    self.metadata[rec.name] = dict(rec.metadata)
                elif isinstance(rec, Statistics):
                    self.statistics = rec
                pos = f.tell()
        except Exception as err:  # where the file breaks off: any error of the reader
            self.cut = self._cut_at(pos, err)

    def _cut_at(self, pos: int, err: BaseException) -> LostSpan:
        """The file breaks off at ``pos``: the cut record's times if it is a chunk."""
        start = None
        # the record's own header, read by the library (the rest of it, or all, is missing)
        with contextlib.suppress(Exception):
            self._f.seek(pos)
            stream = ReadDataStream(self._f)
            if stream.read1() == Opcode.CHUNK:
                stream.read8()
                start = Chunk.read(stream).message_start_time
        record = "the chunk" if start is not None else "the record"
        if start is None:  # from the last message before the break
            times = [c.end_ns for c in self.chunks] + [s.last_ns for s in self.loose.values()]
            start = max(times) if times else None
        if isinstance(err, EndOfFile) and pos >= self.size:
            what = (f"the file ends at byte {self.size} without its summary and footer (not "
                    "closed when recorded?)")
        elif isinstance(err, EndOfFile):
            what = (f"the file is cut short: it ends at byte {self.size}, inside {record} "
                    f"that starts at byte {pos}; nothing from there on can be read")
        else:
            what = (f"unreadable from {record} at byte {pos} of {self.size} on "
                    f"({_why(err)}); nothing from there on can be read")
        return LostSpan(str(self.path), pos, "cut", what, start, None, None)

    def _learn_channels(self) -> None:
        """Read chunks until every channel with messages is known (rosbag2 puts them inside).

        A chunk without message indexes is read whatever: only its records say which
        channels it holds (and how many messages: its spans from then on).
        """
        needed: set[int] = set()
        for c in self.chunks:
            needed |= c.channel_ids() or set()
        for c in sorted(self.chunks, key=attrgetter("offset")):
            blind = c.channel_ids() is None
            if not blind and needed <= self.channels.keys():
                continue
            try:
                records = self.read_chunk(c)
            except Exception:  # a damaged chunk is reported when read
                continue
            if blind:
                c.spans = _spans_of(records)
            for r in records:
                if isinstance(r, Channel):
                    self.channels.setdefault(r.id, r)
                elif isinstance(r, Schema):
                    self.schemas.setdefault(r.id, r)

    def readable_counts(self) -> dict[int, int]:
        """Per channel, the messages the readable storage holds (its indexes, else its records).

        From each chunk's message indexes, or, without them, the chunk's own records (read
        when the file was opened); the messages outside chunks. A damaged chunk counts none.
        """
        out = {cid: s.count for cid, s in self.loose.items()}
        for c in self.chunks:
            for cid, span in (self.chunk_spans(c) or {}).items():
                out[cid] = out.get(cid, 0) + span.count
        return out

    def metadata_records(self) -> dict[str, dict[str, str]]:
        """The Metadata records, looked for in the whole file where no index lists them."""
        if not self.metadata and self.has_summary:  # a summary without a metadata index
            self._f.seek(0)
            with contextlib.suppress(Exception):  # up to where the file breaks off
                for rec in StreamReader(self._f, emit_chunks=True,
                                        record_size_limit=_RECORD_LIMIT).records:
                    if isinstance(rec, Metadata):
                        self.metadata[rec.name] = dict(rec.metadata)
        return self.metadata

    # -- reading ----------------------------------------------------------------------

    def read_chunk(self, chunk: _Chunk) -> list[Any]:
        """The chunk's records (messages, channels, schemas); raises if it is damaged."""
        self._f.seek(chunk.offset)
        rec = next(StreamReader(self._f, skip_magic=True, emit_chunks=True,
                                record_size_limit=_RECORD_LIMIT).records)
        if not isinstance(rec, Chunk):
            raise McapError(f"no chunk record at byte {chunk.offset}")
        return breakup_chunk(rec, validate_crc=True)

    def chunk_spans(self, chunk: _Chunk) -> dict[int, TopicSpan] | None:
        """Per channel, the chunk's messages from its message indexes; None if unreadable."""
        if chunk.spans:
            return chunk.spans
        if not chunk.index_offsets:
            return None
        out: dict[int, TopicSpan] = {}
        try:
            for cid, offset in chunk.index_offsets.items():
                self._f.seek(offset)
                rec = next(StreamReader(self._f, skip_magic=True,
                                        record_size_limit=_RECORD_LIMIT).records)
                if not isinstance(rec, MessageIndex):
                    return None
                if rec.records:
                    out[cid] = _span(rec)
        except Exception:  # the message indexes are damaged too
            return None
        return out

    def msgtype(self, channel: Channel) -> str:
        """The channel's message type (its schema's name; '' without a schema)."""
        schema = self.schemas.get(channel.schema_id)
        return schema.name if schema is not None else ""

    def sequential(self, read_chunk: Callable[[_Chunk], list[RawMessage]],
                   topics: Collection[str] | None, start_ns: int) -> Iterator[RawMessage]:
        """Every message in file order (an unchunked file); a chunk's through ``read_chunk``."""
        self._f.seek(0)
        pos = _MAGIC_SIZE
        with contextlib.suppress(Exception):  # the break was found (self.cut) when opened
            for rec in StreamReader(self._f, emit_chunks=True,
                                    record_size_limit=_RECORD_LIMIT).records:
                here = self._f.tell()
                if isinstance(rec, Chunk):
                    yield from read_chunk(_Chunk(self, pos, rec.message_start_time,
                                                 rec.message_end_time))
                elif isinstance(rec, Message):
                    ch = self.channels.get(rec.channel_id)
                    if ch is not None and (topics is None or ch.topic in topics) and (
                            rec.log_time >= start_ns):
                        yield RawMessage(ch.topic, self.msgtype(ch), rec.log_time, rec.data)
                elif isinstance(rec, Channel):
                    self.channels.setdefault(rec.id, rec)
                elif isinstance(rec, Schema):
                    self.schemas.setdefault(rec.id, rec)
                self._f.seek(here)
                pos = here


class McapStorage:
    """The MCAP storage files of one bag, read as one stream in log-time order."""

    def __init__(self, paths: list[Path]) -> None:
        self.files: list[McapFile] = []
        try:
            for p in paths:
                self.files.append(McapFile(p))
        except BaseException:
            self.close()
            raise
        self._lost: dict[tuple[str, int], LostSpan] = {
            (f.cut.file, f.cut.offset): f.cut for f in self.files if f.cut is not None}
        self._unattributed: dict[tuple[str, int], int] = {}

    def close(self) -> None:
        """Close every file."""
        for f in self.files:
            f.close()

    @property
    def lost(self) -> list[LostSpan]:
        """Everything that could not be read, in file and byte order."""
        return [self._lost[k] for k in sorted(self._lost)]

    @property
    def unattributed(self) -> int:
        """Messages read on channels that no surviving channel record defines."""
        return sum(self._unattributed.values())

    def topics(self) -> dict[str, tuple[str, int | None]]:
        """Topic -> (message type, messages the files' statistics list, None without)."""
        out: dict[str, tuple[str, int | None]] = {}
        for f in self.files:
            counts = f.statistics.channel_message_counts if f.statistics is not None else None
            for cid, ch in sorted(f.channels.items()):
                n = None if counts is None else counts.get(cid, 0)
                msgtype, have = out.get(ch.topic, (f.msgtype(ch), 0))
                out[ch.topic] = (msgtype or f.msgtype(ch),
                                 None if n is None or have is None else have + n)
        return out

    def time_range(self) -> tuple[int, int] | None:
        """(first, last) log time from the statistics, else the chunks; None if unknown."""
        starts, ends = [], []
        for f in self.files:
            if f.statistics is not None and f.statistics.message_count:
                starts.append(f.statistics.message_start_time)
                ends.append(f.statistics.message_end_time)
            elif f.chunks or f.loose:
                starts.append(min([c.start_ns for c in f.chunks]
                                  + [s.first_ns for s in f.loose.values()]))
                ends.append(max([c.end_ns for c in f.chunks]
                                + [s.last_ns for s in f.loose.values()]))
        return (min(starts), max(ends)) if starts else None

    def _lose(self, chunk: _Chunk, err: BaseException) -> None:
        key = (str(chunk.file.path), chunk.offset)
        if key in self._lost:
            return
        spans = chunk.file.chunk_spans(chunk)
        per_topic: dict[str, TopicSpan] | None = None
        if spans is not None:
            per_topic = {}
            for cid, s in spans.items():
                ch = chunk.file.channels.get(cid)
                topic = ch.topic if ch is not None else f"<channel {cid}>"
                have = per_topic.get(topic)
                per_topic[topic] = s if have is None else TopicSpan(
                    have.count + s.count, min(have.first_ns, s.first_ns),
                    max(have.last_ns, s.last_ns))
        self._lost[key] = LostSpan(str(chunk.file.path), chunk.offset, "chunk",
                                   f"chunk at byte {chunk.offset}: {_why(err)}",
                                   chunk.start_ns, chunk.end_ns, per_topic)

    def _salvaged(self, chunk: _Chunk, err: BaseException,
                  unindexed: list[Any] | None = None) -> list[Any]:
        """What can be read of a chunk the library cannot read whole; the rest is lost.

        With its message indexes, every message whose record is intact
        (:func:`~.chunk_records.salvage`); without, the records before the first damaged one.
        Where its data is lost (CRC, decompression, cut short) the whole chunk is.
        ``unindexed``: the records read of channels no surviving message index lists.
        """
        f = chunk.file
        try:
            if chunk.index_offsets:
                records, bad = salvage(f, chunk.offset, dict(chunk.index_offsets))
                records += unindexed or []
            else:
                records, why = leading_records(f, chunk.offset)
        except Exception:  # its data is lost: said with the library's reason
            self._lose(chunk, err)
            return []
        key = (str(f.path), chunk.offset)
        if chunk.index_offsets:
            if bad:
                per_topic = {}
                for cid, times in bad.items():
                    ch = f.channels.get(cid)
                    topic = ch.topic if ch is not None else f"<channel {cid}>"
                    per_topic[topic] = TopicSpan(len(times), min(times), max(times))
                n = sum(len(t) for t in bad.values())
                self._lost.setdefault(key, LostSpan(
                    str(f.path), chunk.offset, "records",
                    f"chunk at byte {chunk.offset}: {n} message records damaged (not what "
                    "its message indexes say is there, or running over the next); its other "
                    "messages read where its message indexes say",
                    min(s.first_ns for s in per_topic.values()),
                    max(s.last_ns for s in per_topic.values()), per_topic))
            return records
        times = [r.log_time for r in records if isinstance(r, Message)]
        self._lost.setdefault(key, LostSpan(
            str(f.path), chunk.offset, "records",
            f"chunk at byte {chunk.offset}: {why or _why(err)}; the records after it are lost "
            "(no message index says where they are)",
            max(times) if times else chunk.start_ns, chunk.end_ns, None))
        return records

    def _listed(self, chunk: _Chunk) -> dict[int, int] | None:
        """Per channel, the messages the chunk's message indexes list; None without them."""
        if chunk.index_offsets:
            return index_counts(chunk.file, chunk.index_offsets)
        return None

    def _chunk_messages(self, chunk: _Chunk, topics: Collection[str] | None,
                        start_ns: int) -> list[RawMessage]:
        f = chunk.file
        try:
            records = f.read_chunk(chunk)
        except Exception as err:  # a damaged chunk: any error of the reader or decompressor
            records = self._salvaged(chunk, err)
        else:
            listed = self._listed(chunk)
            if listed is None:  # nothing to check against: every record's length checked
                with contextlib.suppress(Exception):  # what breakup_chunk read stands
                    why = leading_records(f, chunk.offset)[1]
                    if why:
                        records = self._salvaged(chunk, McapError(why))
            else:
                read: dict[int, int] = {}
                for r in records:
                    if r.__class__ is Message:
                        read[r.channel_id] = read.get(r.channel_id, 0) + 1
                if any(read.get(cid, 0) != n for cid, n in listed.items()):
                    # a damaged length field: records read past, or skipped
                    records = self._salvaged(chunk, McapError(
                        f"{sum(read.values())} message records read, its message indexes "
                        f"list {sum(listed.values())}"), [
                            r for r in records if not isinstance(r, Message)
                            or r.channel_id not in listed])
        out: list[RawMessage] = []
        append, new = out.append, tuple.__new__  # the hot loop: every message of the bag
        channels = f.channels
        types: dict[int, tuple[str, str] | None] = {}
        orphans = 0
        for r in records:
            if r.__class__ is Message:
                cid = r.channel_id
                try:
                    info = types[cid]
                except KeyError:
                    info = types[cid] = self._channel_info(f, cid, topics)
                if info is None:
                    if cid not in channels:
                        orphans += 1
                    continue
                if r.log_time >= start_ns:
                    append(new(RawMessage, (info[0], info[1], r.log_time, r.data)))
            elif isinstance(r, Channel):
                channels.setdefault(r.id, r)
                types.pop(r.id, None)
            elif isinstance(r, Schema):
                f.schemas.setdefault(r.id, r)
        if orphans and topics is None:
            self._unattributed[(str(f.path), chunk.offset)] = orphans
        out.sort(key=_TIME)
        return out

    @staticmethod
    def _channel_info(f: McapFile, cid: int,
                      topics: Collection[str] | None) -> tuple[str, str] | None:
        """(topic, type) of a channel whose messages are wanted; None: unknown or not wanted."""
        ch = f.channels.get(cid)
        if ch is None or (topics is not None and ch.topic not in topics):
            return None
        return ch.topic, f.msgtype(ch)

    def messages(self, topics: Collection[str] | None = None,
                 start_ns: int | None = None) -> Iterator[RawMessage]:
        """Messages of ``topics`` (None: all) from ``start_ns`` on, in log-time order."""
        start = -1 if start_ns is None else start_ns
        if any(f.loose_messages for f in self.files):
            for f in self.files:
                yield from f.sequential(
                    lambda c: self._chunk_messages(c, topics, start), topics, start)
            return
        wanted: set[tuple[int, int]] | None = None
        if topics is not None:
            wanted = {(i, cid) for i, f in enumerate(self.files)
                      for cid, ch in f.channels.items() if ch.topic in topics}
        order = {id(f): i for i, f in enumerate(self.files)}
        chunks = []
        for c in sorted((c for f in self.files for c in f.chunks),
                        key=lambda c: (c.start_ns, order[id(c.file)], c.offset)):
            if c.end_ns < start:
                continue
            ids = c.channel_ids()
            if wanted is not None and ids is not None and not any(
                    (order[id(c.file)], cid) in wanted for cid in ids):
                continue
            chunks.append(c)
        pending: list[RawMessage] = []
        for c in chunks:
            if pending:  # what comes before this chunk's first message can go
                k = bisect.bisect_right(pending, c.start_ns, key=_TIME)
                yield from pending[:k]
                del pending[:k]
            got = self._chunk_messages(c, topics, start)
            pending = sorted(pending + got, key=_TIME) if pending else got
        yield from pending
