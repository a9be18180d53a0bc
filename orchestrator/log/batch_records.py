"""The message records of a batch of signal messages, built by the compiled record builder (logrec.c).

The same bytes as ``build_records`` (orchestrator/log/signal_batch.py, the Python reference path, kept for
the tests and selectable with env ``DCW_COSIM_LOG_RECORDS=python``): per batch, numpy lays the messages out
in file order (the order they were given: their call numbers) as arrays of topic, time and where each
message's values start, and one ctypes call writes every record: the per-message work holds no GIL, so in
the writer thread it runs beside the master. The rows of row topics (``SignalBuffer.set_rows``) go to the
record writer as they were recorded (``RowBatch``: their bytes and times), without passing through numpy.
"""
from __future__ import annotations

import ctypes

import numpy as np

from . import logrec_lib
from .signal_batch import BatchTopic

_RECORD_FIXED = 31 + 6 + 25     # record header, {"t": and }, the time's text (at most 25 bytes)
_NUMBER_MAX = 25


def _ptr(a: np.ndarray) -> int:
    return a.ctypes.data


class RecordBuilder:
    """The C record builder for the signal topics ``topics[tid]`` (None: not a signal topic)."""

    def __init__(self, topics: list[BatchTopic | None]):
        self._lib = logrec_lib.load()
        keys, key_at, key0 = [], [0], []
        for tp in topics:
            key0.append(len(key_at) - 1)
            for k in (tp.keys if tp is not None else []):
                keys.append(k)
                key_at.append(key_at[-1] + len(k))
        self._keys = b"".join(keys) or b"\0"
        self._key_at = np.array(key_at, dtype=np.int64)
        self._key0 = np.array(key0, dtype=np.int64)
        self._channel = np.array([tp.channel_id if tp is not None else 0 for tp in topics], dtype=np.int32)
        self._nvals = np.array([len(tp.keys) if tp is not None else 0 for tp in topics], dtype=np.int32)
        key_bytes = np.array([sum(map(len, tp.keys)) if tp is not None else 0 for tp in topics], dtype=np.int64)
        self._bound = _RECORD_FIXED + _NUMBER_MAX * self._nvals.astype(np.int64) + key_bytes   # bytes a message

    def _call_args(self):
        return (_ptr(self._channel), _ptr(self._nvals), _ptr(self._key0), _ptr(self._key_at), self._keys)

    def build(self, batch: list, first_sequence: int):
        """(blob, channel ids, log times [ns], record lengths) of a ``SignalBuffer.take()``, in file order."""
        if len(batch) == 1 and type(batch[0]) is RowBatch:
            return self._build_rows(batch[0], first_sequence)
        counts = [len(b[1]) for b in batch]
        n = sum(counts)
        if not n:
            return b"", np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, np.int64)
        tids = np.array([b[0] for b in batch], dtype=np.int32)
        topic = np.repeat(tids, counts)
        t = np.concatenate([np.asarray(b[2], dtype=np.float64) for b in batch])
        vals = [np.ascontiguousarray(b[3], dtype=np.float64).reshape(-1) for b in batch]
        base = np.cumsum([0] + [v.size for v in vals[:-1]])
        value_at = np.concatenate([b0 + np.arange(c, dtype=np.int64) * int(self._nvals[tid])
                                   for b0, c, tid in zip(base.tolist(), counts, tids.tolist())])
        order = _file_order(np.concatenate([np.asarray(b[1], dtype=np.int64) for b in batch]))
        topic, t, value_at = topic[order], t[order], value_at[order]
        values = np.concatenate(vals) if len(vals) > 1 else vals[0]
        cap = int(self._bound[topic].sum())
        out = _buffer(cap)
        channels, times_ns, lengths = (np.empty(n, dtype=np.int64) for _ in range(3))
        written = self._lib.dcw_log_records(
            n, _ptr(topic), _ptr(t), _ptr(value_at), _ptr(values), *self._call_args(), first_sequence,
            _address(out), cap, _ptr(channels), _ptr(times_ns), _ptr(lengths))
        return _result(out, written, n, channels, times_ns, lengths)

    def _build_rows(self, rows: "RowBatch", first_sequence: int):
        n = rows.rows * len(rows.tids)
        cap = int(self._bound[rows.tids].sum()) * rows.rows
        out = _buffer(cap)
        channels, times_ns, lengths = (np.empty(n, dtype=np.int64) for _ in range(3))
        written = self._lib.dcw_rows_build(
            rows.rows, rows.width, _ptr(rows.t), rows.values, len(rows.tids), _ptr(rows.tids), _ptr(rows.at),
            *self._call_args(), first_sequence, _address(out), cap, _ptr(channels), _ptr(times_ns), _ptr(lengths))
        return _result(out, written, n, channels, times_ns, lengths)


def _buffer(n_bytes: int) -> np.ndarray:
    """Memory for the C writer, not zero-filled: its pages are first touched by the C call, which holds no
    GIL (a bytearray's zero fill holds it, in the writer thread ~0.2 ms a batch the master waits for)."""
    return np.empty(n_bytes, dtype=np.uint8)


def _address(buf: np.ndarray):
    return buf.ctypes.data if len(buf) else None


def _result(out: np.ndarray, written: int, n: int, channels, times_ns, lengths):
    if written < 0:
        raise RuntimeError(f"the record builder's bound was too small at message {-1 - written} of {n}")
    return memoryview(out)[:written], channels, times_ns, lengths


class RowBatch:
    """The rows of row topics taken from a ``SignalBuffer``: ``rows`` steps at times ``t`` [s] (float64), each
    a row of ``width`` float64 values in ``values`` (bytes); topic ``tids[c]``'s values at offset ``at[c]``."""

    def __init__(self, t: np.ndarray, values: bytes, tids: list[int], sizes: list[int]):
        self.t = np.ascontiguousarray(t, dtype=np.float64)
        self.rows, self.width = len(self.t), sum(sizes)
        if len(values) != 8 * self.rows * self.width:
            raise ValueError(f"{len(values) // 8} values for {self.rows} rows of {self.width} signals")
        self.values = values
        self.tids = np.array(tids, dtype=np.int32)
        self.at = np.concatenate(([0], np.cumsum(sizes)[:-1])).astype(np.int64)

    def split(self) -> list[tuple[int, np.ndarray, np.ndarray, np.ndarray]]:
        """The batch as ``SignalBuffer.take`` gives other topics: (tid, call numbers, times, values (n, m))."""
        block = np.frombuffer(self.values, dtype=np.float64).reshape(self.rows, self.width)
        base = np.arange(self.rows, dtype=np.int64) * len(self.tids)
        ends = self.at.tolist()[1:] + [self.width]
        return [(tid, base + c, self.t, block[:, at:end])
                for c, (tid, at, end) in enumerate(zip(self.tids.tolist(), self.at.tolist(), ends))]


def _file_order(keys: np.ndarray) -> np.ndarray:
    """File position -> message: by increasing key (the keys of a batch are its call numbers 0..n-1: a
    permutation, placed directly; any others are sorted, stable)."""
    n = len(keys)
    if n and keys.min() == 0 and keys.max() == n - 1:
        order = np.empty(n, dtype=np.int64)
        order[keys] = np.arange(n, dtype=np.int64)
        if np.array_equal(keys[order], np.arange(n)):
            return order
    return np.argsort(keys, kind="stable")


def message_indexes(ch: np.ndarray, lt: np.ndarray, off: np.ndarray) -> tuple[memoryview, dict[int, int]]:
    """``mcap_file.message_indexes_numpy`` done by the compiled record builder (the same bytes)."""
    lib = logrec_lib.load()
    ch, lt, off = (np.ascontiguousarray(a, dtype=np.int64) for a in (ch, lt, off))
    n_channels = int(ch.max()) + 1 if len(ch) else 1
    count, where = np.empty(n_channels, dtype=np.int64), np.empty(n_channels, dtype=np.int64)
    out = _buffer(16 * len(ch) + 15 * n_channels)
    written = lib.dcw_log_message_indexes(len(ch), _ptr(ch), _ptr(lt), _ptr(off), n_channels, _ptr(count),
                                          _ptr(where), _address(out))
    used = np.flatnonzero(where >= 0)
    return memoryview(out)[:written], dict(zip(used.tolist(), where[used].tolist()))
