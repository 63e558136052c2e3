"""A chunk record's bytes: decompressed and CRC-checked, its message indexes, its records.

Shared by the bulk chunk reader (:mod:`chatter_monitor.bag.chunk_reader`) and the storage
reader (:mod:`chatter_monitor.bag.mcap_storage`), which reads a chunk with damaged records
where its message indexes say (:func:`salvage`), or up to the damage (:func:`leading_records`).
"""

from __future__ import annotations

import io
import struct
import zlib
from typing import TYPE_CHECKING, Protocol

import numpy as np
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Message, Schema

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = ["INDEX_HEADER", "MESSAGE_HEADER", "ChunkReadError", "StorageFile", "decompressed",
           "index_counts", "leading_records", "message_index", "salvage"]

INDEX_HEADER = struct.Struct("<BQHI")  # opcode, record length, channel id, entries' length
MESSAGE_HEADER = 1 + 8 + 2 + 4 + 8 + 8  # opcode, length, channel, sequence, log, publish


class StorageFile(Protocol):
    """What is read of an MCAP file here: bytes at an offset."""

    def read_bytes(self, offset: int, size: int) -> bytes:
        """Up to ``size`` bytes from ``offset``."""
        ...


class ChunkReadError(Exception):
    """A chunk cannot be read here (damaged): the caller reads on with the bag reader."""


def decompressed(f: StorageFile, offset: int) -> bytes:
    """The data of the chunk record at ``offset``; ChunkReadError if it is damaged."""
    head = f.read_bytes(offset, 9)
    if len(head) != 9 or head[0] != Opcode.CHUNK:
        raise ChunkReadError(f"no chunk record at byte {offset}")
    (length,) = struct.unpack_from("<Q", head, 1)
    body = f.read_bytes(offset + 9, length)
    if len(body) != length:
        raise ChunkReadError(f"the chunk at byte {offset} is cut short")
    chunk = Chunk.read(ReadDataStream(io.BytesIO(body)))
    try:
        if chunk.compression == "zstd":
            import zstandard

            data = zstandard.decompress(chunk.data, chunk.uncompressed_size)
        elif chunk.compression == "lz4":
            import lz4.frame

            data = lz4.frame.decompress(chunk.data)
        elif chunk.compression == "":
            data = bytes(chunk.data)
        else:
            raise ChunkReadError(f"compression {chunk.compression!r}")
    except ChunkReadError:
        raise
    except Exception as err:  # whatever the decompressor raises on damaged data
        raise ChunkReadError(f"the chunk at byte {offset} does not decompress: {err}") from err
    if chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc:
        raise ChunkReadError(f"the chunk at byte {offset} fails its CRC")
    if len(data) != chunk.uncompressed_size:
        raise ChunkReadError(f"the chunk at byte {offset} has the wrong size")
    return data


def message_index(f: StorageFile, channel_id: int, offset: int) -> NDArray:
    """A message index record: (n, 2) uint64 of log time and offset into the chunk."""
    head = f.read_bytes(offset, INDEX_HEADER.size)
    if len(head) != INDEX_HEADER.size:
        raise ChunkReadError(f"message index at byte {offset} is cut short")
    opcode, _, cid, size = INDEX_HEADER.unpack(head)
    if opcode != Opcode.MESSAGE_INDEX or cid != channel_id or size % 16:
        raise ChunkReadError(f"no message index of channel {channel_id} at byte {offset}")
    body = f.read_bytes(offset + INDEX_HEADER.size, size)
    if len(body) != size:
        raise ChunkReadError(f"message index at byte {offset} is cut short")
    return np.frombuffer(body, dtype="<u8").reshape(-1, 2)


def index_counts(f: StorageFile, index_offsets: dict[int, int]) -> dict[int, int] | None:
    """Per channel, the messages a chunk's message indexes list (from their headers alone).

    None where an index record is not there or not one.
    """
    out = {}
    for cid, at in index_offsets.items():
        head = f.read_bytes(at, INDEX_HEADER.size)
        if len(head) != INDEX_HEADER.size:
            return None
        opcode, _, channel, size = INDEX_HEADER.unpack(head)
        if opcode != Opcode.MESSAGE_INDEX or channel != cid or size % 16:
            return None
        if size:
            out[cid] = size // 16
    return out


def salvage(f: StorageFile, offset: int,
            index_offsets: dict[int, int]) -> tuple[list[Message], dict[int, list[int]]]:
    """A damaged chunk's messages where its message indexes say, each record checked.

    A record is intact where the index says a message of its channel and log time starts and
    it ends before the next indexed message starts (a damaged length field overlaps it).
    Returns the intact messages and, per channel, the log times of the damaged ones; raises
    ChunkReadError where the chunk's data itself is lost (cut short, no decompression, CRC).
    """
    data = decompressed(f, offset)
    size = len(data)
    entries = []
    for cid, at in index_offsets.items():
        entries += [(o, t, cid) for t, o in message_index(f, cid, at).tolist()]
    entries.sort()
    good: list[Message] = []
    bad: dict[int, list[int]] = {}
    for k, (o, t, cid) in enumerate(entries):
        stop = entries[k + 1][0] if k + 1 < len(entries) else size
        if o + MESSAGE_HEADER <= size and data[o] == Opcode.MESSAGE:
            length, channel, sequence, log, publish = struct.unpack_from("<QHIQQ", data, o + 1)
            end = o + 9 + length
            if channel == cid and log == t and length >= MESSAGE_HEADER - 9 and end <= stop:
                good.append(Message(channel_id=cid, sequence=sequence, log_time=log,
                                    publish_time=publish,
                                    data=data[o + MESSAGE_HEADER:end]))
                continue
        bad.setdefault(cid, []).append(t)
    return good, bad


def leading_records(f: StorageFile, offset: int) -> tuple[list[Message | Channel | Schema],
                                                        str]:
    """A damaged chunk without message indexes: its records up to the first damaged one.

    Returns them and what is wrong where reading stopped; raises ChunkReadError where the
    chunk's data itself is lost.
    """
    data = decompressed(f, offset)
    stream = ReadDataStream(io.BytesIO(data))
    out: list[Message | Channel | Schema] = []
    kinds = {Opcode.MESSAGE: Message, Opcode.CHANNEL: Channel, Opcode.SCHEMA: Schema}
    try:
        while stream.count < len(data):
            at = stream.count
            opcode, length = stream.read1(), stream.read8()
            if at + 9 + length > len(data):
                return out, f"the record at byte {at} of the chunk runs past its end"
            kind = kinds.get(opcode)
            if kind is Message:
                out.append(Message.read(stream, length))
            elif kind is not None:
                out.append(kind.read(stream))
            else:
                stream.read(length)
    except Exception as err:  # whatever the record parsers raise on damaged bytes
        return out, f"a record of the chunk cannot be read ({type(err).__name__}: {err})"
    return out, ""
