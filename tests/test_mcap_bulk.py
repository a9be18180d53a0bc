"""The bulk MCAP writer (orchestrator/log/mcap_file.py, signal_batch.py, signal_buffer.py) against independent
references: each message record byte for byte against ``SignalMessage.render`` packed with ``struct`` as the
MCAP spec lays a Message record out (opcode 0x05, u64 length, u16 channel, u32 sequence, u64 log and publish
time, data); the file read back by the ``mcap`` package's readers (CRCs checked, summary, statistics, chunk
and message indexes, stream order)."""
import io
import json
import struct

import numpy as np
import pytest
from mcap.reader import SeekingReader
from mcap.stream_reader import StreamReader

from orchestrator.log.mcap_file import McapFile
from orchestrator.log.signal_batch import BatchTopic, build_records
from orchestrator.log.signal_buffer import SignalBuffer
from orchestrator.log.signal_json import SignalMessage

NAMES = [["x", "v"], ["F"], ["a", "b", 'c[1].y"q'], [], [f"node[{k}].w" for k in range(40)]]


def _topics(names=NAMES):
    return [BatchTopic(c + 1, SignalMessage(nm).keys) for c, nm in enumerate(names)]


def _values(rng, n, m):
    bits = rng.integers(0, 2 ** 63, size=(n, m), dtype=np.int64)
    bits[rng.random((n, m)) < 0.5] *= -1
    v = bits.view(np.float64).copy()
    v[~np.isfinite(v)] = 1.5
    if n > 10 and m:
        v[3, 0], v[4, 0], v[5, 0], v[6, 0], v[7, 0] = np.inf, -np.inf, np.nan, -0.0, 1e-7
        v[8:10, 0] = rng.standard_normal(2)
    return v


def _reference(plan, names, t, values, seq0):
    """Records of the messages ``plan`` [(step, topic)] one by one, as the spec lays them out."""
    out, seq = [], seq0
    for k, c in plan:
        data = SignalMessage(names[c]).render(t[k], values[c][k])
        ns = int(round(t[k] * 1e9))
        out.append(struct.pack("<BQHIQQ", 5, 22 + len(data), c + 1, seq, ns, ns) + data)
        seq += 1
    return out


@pytest.mark.parametrize("layout", ["interleaved", "permuted", "decimated"])
def test_records_are_the_per_message_records_byte_for_byte(layout):
    rng = np.random.default_rng(7)
    n = 300
    t = rng.random(n).cumsum() * 1e-3
    values = [_values(rng, n, len(nm)) for nm in NAMES]
    order = {"interleaved": [0, 1, 2, 3, 4], "permuted": [2, 0, 4, 3, 1], "decimated": [0, 1, 2, 3, 4]}[layout]
    every = {2: 3, 4: 2} if layout == "decimated" else {}
    plan = [(k, c) for k in range(n) for c in order if k % every.get(c, 1) == 0]
    keys = {c: [i for i, (_, cc) in enumerate(plan) if cc == c] for c in range(len(NAMES))}
    steps = {c: [k for k, cc in plan if cc == c] for c in range(len(NAMES))}
    rows = [(np.array(keys[c]), t[steps[c]], values[c][steps[c]]) for c in range(len(NAMES))]
    blob, channels, times_ns, lengths = build_records(_topics(), rows, 41)
    ref = _reference(plan, NAMES, t, values, 41)
    assert blob == b"".join(ref)
    assert lengths.tolist() == [len(r) for r in ref]
    assert channels.tolist() == [c + 1 for _, c in plan]
    assert times_ns.tolist() == [int(round(t[k] * 1e9)) for k, _ in plan]
    for r in ref[:50]:                           # and every message is JSON with the bit-identical values
        json.loads(r[31:])


def test_row_topics_and_single_puts_give_the_same_records():
    rng = np.random.default_rng(3)
    names = NAMES[:2]
    sources = [np.zeros(2), np.zeros(1)]
    rows_buf, put_buf = SignalBuffer([2, 1]), SignalBuffer([2, 1])
    record = rows_buf.set_rows([0, 1], sources) or rows_buf.row_recorder(1e9)
    for k in range(50):
        sources[0][:] = rng.standard_normal(2)
        sources[1][:] = rng.standard_normal(1)
        record(k * 1e-3)
        put_buf.put(0, k * 1e-3, sources[0])
        put_buf.put(1, k * 1e-3, sources[1])
    a = build_records(_topics(names), [b[1:] for b in rows_buf.take()], 0)
    b = build_records(_topics(names), [b[1:] for b in put_buf.take()], 0)
    assert a[0] == b[0] and len(a[0]) > 0 and rows_buf.empty and put_buf.empty


def _write_file(chunk_size: int, compression: str = "zstd"):
    """A file with bulk batches and single messages between them; returns (bytes, [(channel, t_ns, data)])."""
    rng = np.random.default_rng(11)
    stream = io.BytesIO()
    f = McapFile(stream, chunk_size=chunk_size, compression=compression)
    f.start(library="test")
    f.add_metadata("run", {"k": "v"})
    f.add_attachment(0, 0, "a.txt", "text/plain", b"hello")
    sid = f.register_schema("s", "jsonschema", b"{}")
    for topic in ("/a", "/b", "/c", "/d", "/e", "/events"):
        f.register_channel(topic, "json", sid)
    written, step = [], 0
    for batch in range(6):
        n = 40 + 13 * batch
        t = (step + np.arange(n)) * 1e-3
        step += n
        values = [_values(rng, n, len(nm)) for nm in NAMES]
        rows = [(np.arange(n) * len(NAMES) + c, t, values[c]) for c in range(len(NAMES))]
        blob, channels, times_ns, lengths = build_records(_topics(), rows, f.sequence)
        f.sequence += len(lengths)
        f.add_records(blob, channels, times_ns, lengths)
        for k in range(n):
            for c in range(len(NAMES)):
                written.append((c + 1, int(round(t[k] * 1e9)), SignalMessage(NAMES[c]).render(t[k], values[c][k])))
        ev = json.dumps({"t": float(t[-1]), "kind": "x"}).encode()
        f.add_message(6, int(round(t[-1] * 1e9)), ev, int(round(t[-1] * 1e9)))
        written.append((6, int(round(t[-1] * 1e9)), ev))
        if batch == 2:
            f.flush()
    f.finish()
    return stream.getvalue(), written


@pytest.mark.parametrize("chunk_size,compression", [(4096, "zstd"), (1 << 20, "zstd"), (3000, "lz4"),
                                                     (2048, "none")])
def test_file_reads_back_with_mcap_summary_and_indexes(chunk_size, compression):
    data, written = _write_file(chunk_size, compression)
    reader = SeekingReader(io.BytesIO(data), validate_crcs=True)
    summary = reader.get_summary()
    st = summary.statistics
    assert st.message_count == len(written) and st.channel_count == 6 and st.schema_count == 1
    assert st.attachment_count == 1 and st.metadata_count == 1 and st.chunk_count == len(summary.chunk_indexes)
    assert st.message_start_time == min(w[1] for w in written) and st.message_end_time == max(w[1] for w in written)
    assert dict(st.channel_message_counts) == {c: sum(1 for w in written if w[0] == c) for c in range(1, 7)}
    # in file order (stream reader: every record, chunk CRCs checked) and through the indexes
    stream = [(m.channel_id, m.log_time, m.data) for m in StreamReader(io.BytesIO(data), skip_magic=False).records
              if type(m).__name__ == "Message"]
    assert stream == written
    seqs = [m.sequence for m in StreamReader(io.BytesIO(data), skip_magic=False).records
            if type(m).__name__ == "Message"]
    assert seqs == list(range(len(written)))
    indexed = [(ch.id, m.log_time, m.data) for _, ch, m in reader.iter_messages(log_time_order=False)]
    assert indexed == written
    by_time = [m.log_time for _, _, m in reader.iter_messages(log_time_order=True)]
    assert by_time == sorted(w[1] for w in written)
    one = [m.data for _, _, m in reader.iter_messages(topics=["/c"])]
    assert one == [w[2] for w in written if w[0] == 3]
    # chunks close after the record that takes them over chunk_size (as mcap's Writer does)
    biggest = max(len(w[2]) for w in written) + 31
    for ci in summary.chunk_indexes:
        assert ci.uncompressed_size <= chunk_size + biggest and ci.compression == ("" if compression == "none"
                                                                                     else compression)
    assert _indexed_messages(data, summary) == len(written)
    assert [a.name for a in reader.iter_attachments()] == ["a.txt"]
    assert [m.name for m in reader.iter_metadata()] == ["run"]


def _indexed_messages(data: bytes, summary) -> int:
    """Follow every chunk index to its message indexes, and every (log time, offset) entry to the message
    record it points at in the decompressed chunk; returns how many entries there are."""
    import lz4.frame
    import zstandard

    count = 0
    for ci in summary.chunk_indexes:
        op, _, _, _, size, crc, n_comp = struct.unpack_from("<BQQQQII", data, ci.chunk_start_offset)
        at = ci.chunk_start_offset + struct.calcsize("<BQQQQII")
        comp = data[at:at + n_comp].decode()
        (n_data,) = struct.unpack_from("<Q", data, at + n_comp)
        raw = data[at + n_comp + 8:at + n_comp + 8 + n_data]
        chunk = {"zstd": zstandard.decompress, "lz4": lz4.frame.decompress, "": bytes}[comp](raw)
        assert op == 0x06 and len(chunk) == size and ci.chunk_length == at + n_comp + 8 + n_data - ci.chunk_start_offset
        for channel, offset in ci.message_index_offsets.items():
            op, _, ch, n_pairs = struct.unpack_from("<BQHI", data, offset)
            assert op == 0x07 and ch == channel
            pairs = np.frombuffer(data, dtype="<u8", count=n_pairs // 8, offset=offset + 15).reshape(-1, 2)
            for log_time, rec in pairs.tolist():
                op, _, ch, _, lt, _ = struct.unpack_from("<BQHIQQ", chunk, rec)
                assert (op, ch, lt) == (0x05, channel, log_time)
            count += len(pairs)
    return count
