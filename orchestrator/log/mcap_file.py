"""An MCAP file writer that takes message records in bulk (the MCAP format: https://mcap.dev/spec).

``McapFile`` writes the same file layout as the ``mcap`` package's ``Writer`` (magic, header, schemas and
channels, metadata and attachments, zstd/lz4 chunks each followed by its message indexes, data end, a summary
with schemas, channels, statistics, chunk, attachment and metadata indexes and summary offsets, footer, magic;
CRCs of chunks and summary), except that schemas and channels are written in the data section outside the
chunks (the spec allows either) and that messages come in two ways:

- ``add_message``: one record (events, FMU log, errors...), built with ``struct``;
- ``add_records``: many message records already laid out in one ``bytes`` (orchestrator/log/signal_batch.py
  builds them for whole batches of steps), with their channel ids, log times and record lengths as arrays;
  the chunk's message indexes are then built with numpy, not per message.

The rare records (header, schema, channel, metadata, attachment, indexes, statistics, footer) are
serialised with the ``mcap`` package's record classes, so their layout is that package's; the chunk record's
fields are packed here and its compressed data written as it is (no copy).
"""
from __future__ import annotations

import struct
import zlib

import numpy as np

MAGIC = b"\x89MCAP0\r\n"
_MESSAGE_HEAD = struct.Struct("<BQHIQQ")     # opcode, record length, channel id, sequence, log time, publish time
MESSAGE_OPCODE = 0x05
MESSAGE_HEAD_BYTES = _MESSAGE_HEAD.size      # 31: a message record is this plus its data
_CHUNK_HEAD = struct.Struct("<BQQQQII")    # opcode, length, start/end time, uncompressed size, crc, len(compression)
_INDEX_HEAD = struct.Struct("<BQHI")          # opcode, record length, channel id, bytes of the (time, offset) pairs
_MESSAGE_INDEX_OPCODE = 0x07
ZSTD_LEVEL = 1      # on the logs' JSON chunks: about twice as fast as zstd's default 3, and smaller (docs/performance.md)


def _compressor(compression: str):
    if compression == "zstd":
        import zstandard

        return zstandard.ZstdCompressor(level=ZSTD_LEVEL).compress
    if compression == "lz4":
        import lz4.frame

        return lz4.frame.compress
    if compression in ("", "none"):
        return None
    raise ValueError(f"unknown MCAP chunk compression {compression!r} (zstd, lz4, none)")


def _bytes(record) -> bytes:
    """One record of the ``mcap`` package serialised."""
    from mcap.data_stream import RecordBuilder

    b = RecordBuilder()
    record.write(b)
    return b.end()


class _Chunk:
    """The records of the chunk being built and where each message record starts in it."""

    def __init__(self):
        self.pieces: list[bytes] = []
        self.size = 0
        self.bulk: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []   # (channel ids, log times, offsets)
        self.single: list[tuple[int, int, int]] = []

    @property
    def empty(self) -> bool:
        return not self.bulk and not self.single

    def index_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Channel ids, log times and offsets of every message in the chunk, in file order."""
        parts = list(self.bulk)
        if self.single:
            s = np.array(self.single, dtype=np.int64).reshape(-1, 3)
            parts.append((s[:, 0], s[:, 1], s[:, 2]))
        ch = np.concatenate([p[0] for p in parts]).astype(np.int64, copy=False)
        lt = np.concatenate([p[1] for p in parts]).astype(np.int64, copy=False)
        off = np.concatenate([p[2] for p in parts]).astype(np.int64, copy=False)
        if not self.single:              # the bulk parts were appended in file order
            return ch, lt, off
        order = np.argsort(off, kind="stable")
        return ch[order], lt[order], off[order]


def message_indexes_numpy(ch: np.ndarray, lt: np.ndarray, off: np.ndarray) -> tuple[bytes, dict[int, int]]:
    """The message index records of a chunk's messages (channel ids, log times, offsets in file order), one
    per channel by increasing id, and where each starts (relative to the first)."""
    indexes, offsets, at = [], {}, 0
    by_channel = np.argsort(ch, kind="stable")          # each channel's messages in file order
    pairs = np.empty((len(ch), 2), dtype="<u8")
    pairs[:, 0], pairs[:, 1] = lt[by_channel], off[by_channel]
    cids, first = np.unique(ch[by_channel], return_index=True)
    for cid, a, b in zip(cids.tolist(), first.tolist(), first[1:].tolist() + [len(ch)]):
        body = pairs[a:b].tobytes()
        offsets[cid] = at
        indexes.append(_INDEX_HEAD.pack(_MESSAGE_INDEX_OPCODE, 6 + len(body), cid, len(body)) + body)
        at += len(indexes[-1])
    return b"".join(indexes), offsets


class McapFile:
    """Writes one MCAP file; ``chunk_size`` bytes of uncompressed records close a chunk, so does ``flush``.
    ``message_indexes``: the function that makes a chunk's message index records (default
    ``message_indexes_numpy``; the compiled one: orchestrator/log/batch_records.py)."""

    def __init__(self, stream, chunk_size: int = 1 << 20, compression: str = "zstd", message_indexes=None):
        self._f = stream
        self._message_indexes = message_indexes or message_indexes_numpy
        self.chunk_size = chunk_size
        self.compression = "" if compression == "none" else compression
        self._compress = _compressor(compression)
        self._chunk = _Chunk()
        self._schemas: list = []
        self._channels: list = []
        self._chunk_indexes: list = []
        self._attachment_indexes: list = []
        self._metadata_indexes: list = []
        self._counts = np.zeros(1, dtype=np.int64)     # messages per channel id
        self.message_count = 0
        self._start_ns: int | None = None
        self._end_ns = 0
        self.sequence = 0                  # the next message's sequence number (one counter over the file)
        self._scratch = bytearray()        # _joined's buffer

    # -- data section: rare records ---------------------------------------------------------------------
    def start(self, profile: str = "", library: str = "") -> None:
        from mcap.records import Header

        self._f.write(MAGIC + _bytes(Header(profile=profile, library=library)))

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        from mcap.records import Schema

        schema = Schema(id=len(self._schemas) + 1, name=name, encoding=encoding, data=data)
        self._schemas.append(schema)
        self._f.write(_bytes(schema))
        return schema.id

    def register_channel(self, topic: str, message_encoding: str, schema_id: int) -> int:
        from mcap.records import Channel

        channel = Channel(id=len(self._channels) + 1, topic=topic, message_encoding=message_encoding,
                          schema_id=schema_id, metadata={})
        self._channels.append(channel)
        self._counts = np.append(self._counts, 0)
        self._f.write(_bytes(channel))
        return channel.id

    def add_metadata(self, name: str, data: dict) -> None:
        from mcap.records import Metadata, MetadataIndex

        self._finish_chunk()
        record = _bytes(Metadata(name=name, metadata=data))
        self._metadata_indexes.append(MetadataIndex(offset=self._f.tell(), length=len(record), name=name))
        self._f.write(record)

    def add_attachment(self, log_time: int, create_time: int, name: str, media_type: str, data: bytes) -> None:
        from mcap.records import Attachment, AttachmentIndex

        self._finish_chunk()
        record = _bytes(Attachment(create_time=create_time, log_time=log_time, name=name, media_type=media_type,
                                   data=data))
        self._attachment_indexes.append(AttachmentIndex(offset=self._f.tell(), length=len(record),
                                                        create_time=create_time, log_time=log_time,
                                                        data_size=len(data), name=name, media_type=media_type))
        self._f.write(record)

    # -- messages --------------------------------------------------------------------------------------
    def add_message(self, channel_id: int, log_time: int, data: bytes, publish_time: int) -> None:
        """One message record (its sequence number is the file's next)."""
        c = self._chunk
        c.single.append((channel_id, log_time, c.size))
        record = _MESSAGE_HEAD.pack(MESSAGE_OPCODE, 22 + len(data), channel_id, self.sequence & 0xFFFFFFFF,
                                    log_time, publish_time) + data
        c.pieces.append(record)
        c.size += len(record)
        self.sequence += 1
        self._counts[channel_id] += 1
        self._times(log_time, log_time)
        self.message_count += 1
        if c.size > self.chunk_size:
            self._finish_chunk()

    def add_records(self, blob: bytes, channel_ids: np.ndarray, log_times: np.ndarray,
                    record_bytes: np.ndarray) -> None:
        """Message records laid out back to back in ``blob`` (sequence numbers already in them: the caller
        took them from ``sequence``, which it advanced), one entry per record in the arrays. A chunk is
        closed after the record that takes it over ``chunk_size``, as for single messages."""
        n = len(record_bytes)
        ends = np.cumsum(record_bytes)
        i = 0
        while i < n:
            c = self._chunk
            done = int(ends[i - 1]) if i else 0
            stop = min(int(np.searchsorted(ends, done + self.chunk_size - c.size, side="right")) + 1, n)
            offsets = np.empty(stop - i, dtype=np.int64)
            offsets[0] = c.size
            offsets[1:] = ends[i:stop - 1] - done + c.size
            c.bulk.append((channel_ids[i:stop], log_times[i:stop], offsets))
            c.pieces.append(blob[done:int(ends[stop - 1])] if (i or stop < n) else blob)
            c.size += int(ends[stop - 1]) - done
            i = stop
            if c.size > self.chunk_size:
                self._finish_chunk()
        if n:
            self._counts += np.bincount(channel_ids, minlength=len(self._counts))
            self._times(int(log_times.min()), int(log_times.max()))
            self.message_count += n

    def _times(self, first_ns: int, last_ns: int) -> None:
        self._start_ns = first_ns if self._start_ns is None else min(self._start_ns, first_ns)
        self._end_ns = max(self._end_ns, last_ns)

    # -- chunks ----------------------------------------------------------------------------------------
    def _finish_chunk(self) -> None:
        """Write the chunk being built (if it has messages) and its message indexes."""
        from mcap.records import ChunkIndex

        c = self._chunk
        if c.empty:
            return
        self._chunk = _Chunk()
        data = self._joined(c.pieces)
        ch, lt, off = c.index_arrays()
        packed = self._compress(data) if self._compress is not None else data
        t0, t1 = int(lt.min()), int(lt.max())
        comp = self.compression.encode()
        head = _CHUNK_HEAD.pack(0x06, 8 + 8 + 8 + 4 + 4 + len(comp) + 8 + len(packed), t0, t1, len(data),
                                zlib.crc32(data), len(comp)) + comp + struct.pack("<Q", len(packed))
        start = self._f.tell()
        self._f.write(head)
        self._f.write(packed)
        chunk_length = len(head) + len(packed)
        index_bytes, relative = self._message_indexes(ch, lt, off)
        offsets = {cid: start + chunk_length + at for cid, at in relative.items()}
        self._f.write(index_bytes)
        self._chunk_indexes.append(ChunkIndex(
            message_start_time=t0, message_end_time=t1, chunk_start_offset=start, chunk_length=chunk_length,
            message_index_offsets=offsets, message_index_length=len(index_bytes), compression=self.compression,
            compressed_size=len(packed), uncompressed_size=len(data)))

    JOIN_PIECES = 64      # chunks of more pieces (many single messages) are joined by bytes.join

    def _joined(self, pieces: list):
        """The chunk's records in one buffer, used before the next chunk: one piece as it is; a few copied into
        a scratch buffer kept for the whole file, whose pages are touched once (a new bytes object of ~1 MB a
        chunk costs its page faults with the GIL held: in the writer thread, time the master waits for)."""
        if len(pieces) == 1:
            return pieces[0]
        if len(pieces) > self.JOIN_PIECES:
            return b"".join(pieces)
        size = sum(map(len, pieces))
        if len(self._scratch) < size:
            self._scratch = bytearray(size)
        buf, at = self._scratch, 0
        for piece in pieces:
            buf[at:at + len(piece)] = piece
            at += len(piece)
        return memoryview(buf)[:size]

    def flush(self) -> None:
        """Close the chunk being built and flush the file: everything so far can be read after a kill."""
        self._finish_chunk()
        self._f.flush()

    # -- summary ---------------------------------------------------------------------------------------
    def finish(self) -> None:
        """The last chunk, data end, the summary (with its offsets) and the footer; the stream stays open."""
        from mcap.records import DataEnd, Footer, Statistics, SummaryOffset

        self._finish_chunk()
        self._f.write(_bytes(DataEnd(data_section_crc=0)))
        summary_start = self._f.tell()
        counts = {cid: int(n) for cid, n in enumerate(self._counts.tolist()) if cid and n}
        stats = Statistics(message_count=self.message_count, schema_count=len(self._schemas),
                           channel_count=len(self._channels), attachment_count=len(self._attachment_indexes),
                           metadata_count=len(self._metadata_indexes), chunk_count=len(self._chunk_indexes),
                           message_start_time=self._start_ns or 0, message_end_time=self._end_ns,
                           channel_message_counts=counts)
        groups = [(0x03, self._schemas), (0x04, self._channels), (0x0B, [stats]), (0x08, self._chunk_indexes),
                  (0x0A, self._attachment_indexes), (0x0D, self._metadata_indexes)]
        summary, offsets = b"", []
        for opcode, records in groups:
            data = b"".join(_bytes(r) for r in records)
            offsets.append(SummaryOffset(group_opcode=opcode, group_start=summary_start + len(summary),
                                         group_length=len(data)))
            summary += data
        offset_start = summary_start + len(summary)
        summary += b"".join(_bytes(o) for o in offsets)
        crc = zlib.crc32(struct.pack("<BQQQ", 0x02, 20, summary_start, offset_start), zlib.crc32(summary))
        self._f.write(summary)
        self._f.write(_bytes(Footer(summary_start=summary_start, summary_offset_start=offset_start,
                                    summary_crc=crc)))
        self._f.write(MAGIC)
