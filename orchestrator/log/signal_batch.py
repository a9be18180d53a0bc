"""The MCAP message records of a whole batch of signal messages, built at once (docs/architecture.md, "Log").

A batch holds, per signal topic, the times [s] and the float64 rows of the steps it was logged at. The
records are laid out in the order the per-message writer used: by step, and within a step by topic. Each
message's JSON text is the one ``SignalMessage.render`` gives (orchestrator/log/signal_json.py) byte for
byte: the topic's fixed key text between orjson's shortest round-trip numbers, ``1e999`` / ``-1e999`` /
``null`` for non-finite values. What is done per batch instead of per message: orjson renders each topic's
rows and times in one call, the numbers are split in one call, the 31-byte record headers (with the
``{"t":`` that starts every message) are one numpy structured array, and every piece lands at its place in
one object array joined once; the message indexes of the chunk come from the same arrays
(orchestrator/log/mcap_file.py).
"""
from __future__ import annotations

import numpy as np
import orjson

from .mcap_file import MESSAGE_HEAD_BYTES, MESSAGE_OPCODE
from .signal_json import _non_finite

_NUMPY = orjson.OPT_SERIALIZE_NUMPY
_OPEN = b'{"t":'
_HEAD = np.dtype([("op", "u1"), ("len", "<u8"), ("ch", "<u2"), ("seq", "<u4"), ("log", "<u8"), ("pub", "<u8"),
                  ("open", "S5")])         # packed: 36 bytes, ends with ':' (numpy keeps leading zero bytes)


def number_tokens(values: np.ndarray) -> list[bytes]:
    """The JSON text of each float64 of ``values`` (flattened, C order), as ``SignalMessage.render``."""
    arr = np.ascontiguousarray(values, dtype=np.float64).reshape(-1)
    if not arr.size:
        return []
    text = orjson.dumps(arr, option=_NUMPY)        # b"[v1,v2,...]": a number contains no comma
    tokens = text[1:-1].split(b",")
    if b"n" in text:            # only in "null": orjson writes every non-finite value as null
        for i in np.flatnonzero(~np.isfinite(arr)).tolist():
            tokens[i] = _non_finite(float(arr[i]))
    return tokens


def time_tokens(t_s: np.ndarray) -> tuple[list[bytes], np.ndarray]:
    """The JSON text of each time, as ``number_text`` (orjson of the Python float), and its length."""
    t = np.asarray(t_s, dtype=np.float64)
    if not np.isfinite(t).all():
        tokens = number_tokens(t)
        return tokens, _lengths(tokens)
    text = orjson.dumps(t.tolist())
    bounds = np.flatnonzero(np.frombuffer(text, dtype=np.uint8) == 44)     # the commas
    edges = np.concatenate(([0], bounds, [len(text) - 1]))
    return text[1:-1].split(b","), np.diff(edges) - 1


def row_tokens(values: np.ndarray) -> tuple[list[bytes], np.ndarray]:
    """The texts of an (n, m) float64 array (row-major, as ``number_tokens``) and each row's total length,
    counted from the positions of the commas in orjson's text of the flattened array."""
    arr = np.ascontiguousarray(values, dtype=np.float64)
    n, m = arr.shape
    text = orjson.dumps(arr.reshape(-1), option=_NUMPY)     # b"[v11,v12,v21,v22]"
    if b"n" in text or not n:
        tokens = number_tokens(arr)
        return tokens, _lengths(tokens).reshape(n, m).sum(axis=1)
    commas = np.flatnonzero(np.frombuffer(text, dtype=np.uint8) == 44)
    edges = np.concatenate(([0], commas, [len(text) - 1]))[::m]    # before each row's first value, and the end
    return text[1:-1].split(b","), np.diff(edges) - m


def _lengths(tokens: list[bytes]) -> np.ndarray:
    return np.fromiter(map(len, tokens), dtype=np.int64, count=len(tokens))


JOIN_ABOVE = 16      # topics with more values: each message's text joined on its own (cache-friendly)


class BatchTopic:
    """One signal topic's constant parts: channel id, the key texts ``,"name":`` and their lengths. A topic
    of at most ``JOIN_ABOVE`` values puts its pieces in the batch by column (one slice assignment per key and
    batch); a larger one joins each message's text first (one join per message, as ``SignalMessage``)."""

    def __init__(self, channel_id: int, keys: list[bytes]):
        self.channel_id = channel_id
        self.keys = keys                                   # b',"cp[1].x":' ... (SignalMessage's fixed text)
        self.fixed_bytes = len(_OPEN) + sum(len(k) for k in keys) + 1      # + the closing "}"
        self.joined = len(keys) > JOIN_ABOVE
        self.pieces = 2 if self.joined else 2 * len(keys) + 3   # head+{"t":, then the rest or its pieces
        if self.joined:
            self._parts = [b""] * (2 * len(keys) + 2)      # t, key, value, ..., key, value, }
            self._parts[1:2 * len(keys):2] = keys
            self._parts[-1] = b"}"

    def joined_texts(self, tt: list[bytes], vt: list[bytes]) -> list[bytes]:
        """Each message's text after ``{"t":`` (time, keys and values, ``}``) of a joined topic."""
        parts, m, join = self._parts, len(self.keys), b"".join
        out = []
        for i, t in enumerate(tt):
            parts[0] = t
            parts[2::2] = vt[i * m:(i + 1) * m]
            out.append(join(parts))
        return out


def _objects(items: list) -> np.ndarray:
    """A numpy object array of the given objects (bytes stay bytes, not a fixed-width string array)."""
    out = np.empty(len(items), dtype=object)
    out[:] = items
    return out


def build_records(topics: list[BatchTopic], rows: list[tuple[np.ndarray, np.ndarray, np.ndarray]],
                  first_sequence: int):
    """The records of a batch: ``rows[i]`` = (order keys, times [s], values (n, m)) of ``topics[i]``; the
    records are laid out by increasing key (the order the messages were given). Returns (blob, channel ids,
    log times [ns], record lengths) in file order."""
    used = [(tp, r) for tp, r in zip(topics, rows) if len(r[0])]
    if not used:
        return b"", np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, np.int64)
    interleaved = _interleaved(used)
    if interleaved is not None:
        return _same_steps(interleaved, first_sequence)
    keys = np.concatenate([r[0] for _, r in used])
    rank_topic = np.concatenate([np.full(len(r[0]), i) for i, (_, r) in enumerate(used)])
    order = np.argsort(keys, kind="stable")                 # file position -> message
    position = np.empty_like(order)
    position[order] = np.arange(len(order))                # message -> file position
    pieces = np.array([tp.pieces for tp, _ in used])[rank_topic]
    starts = np.zeros(len(order), dtype=np.int64)
    np.cumsum(pieces[order][:-1], out=starts[1:])           # first piece of each file position
    slots = np.empty(int(pieces.sum()), dtype=object)
    lengths = np.empty(len(order), dtype=np.int64)
    times_ns = np.empty(len(order), dtype=np.int64)
    channels = np.empty(len(order), dtype=np.int64)
    k = 0
    for tp, (_, t, vals) in used:
        n = len(t)
        pos = position[k:k + n]
        at = starts[pos]
        tt, vt, data_len = _texts(tp, t, vals)
        m = len(tp.keys)
        if tp.joined:
            slots[at + 1] = _objects(tp.joined_texts(tt, vt))
        elif m:
            slots[at + 1] = _objects(tt)
            cols = at[:, None] + 2 * np.arange(m)[None, :]
            slots[cols + 2] = _objects(tp.keys)[None, :]
            slots[cols + 3] = _objects(vt).reshape(n, m)
        else:
            slots[at + 1] = _objects(tt)
        if not tp.joined:
            slots[at + tp.pieces - 1] = b"}"
        ns = _ns(t)
        slots[at] = _objects(_heads(tp, data_len, first_sequence + pos, ns))
        lengths[pos], times_ns[pos], channels[pos] = data_len + MESSAGE_HEAD_BYTES, ns, tp.channel_id
        k += n
    return b"".join(slots.tolist()), channels, times_ns, lengths


def _interleaved(used):
    """``used`` in file order when the topics take turns (one message of each, always in the same order, at
    the same times), else None."""
    n = len(used[0][1][0])
    if any(len(r[0]) != n for _, r in used):
        return None
    keys = np.stack([r[0] for _, r in used])
    perm = np.argsort(keys[:, 0], kind="stable")
    c = len(used)
    expect = keys[perm[0], 0] + np.arange(c)[:, None] + c * np.arange(n)[None, :]
    if not np.array_equal(keys[perm], expect):
        return None
    ordered = [used[i] for i in perm.tolist()]
    t0 = ordered[0][1][1]
    if any(not np.array_equal(r[1], t0) for _, r in ordered[1:]):
        return None
    return ordered


def _same_steps(used, first_sequence: int):
    """build_records when every topic has a message at every step of the batch: the pieces repeat with a
    fixed stride, so they go into a list by slice assignment."""
    n, n_topics = len(used[0][1][0]), len(used)
    stride = sum(tp.pieces for tp, _ in used)
    slots: list = [b""] * (stride * n)
    lengths = np.empty((n, n_topics), dtype=np.int64)
    ns = _ns(used[0][1][1])
    tt, t_len = time_tokens(used[0][1][1])
    at = 0
    for i, (tp, (_, t, vals)) in enumerate(used):
        m = len(tp.keys)
        _, vt, data_len = _texts(tp, t, vals, tt, t_len)
        if tp.joined:
            slots[at + 1::stride] = tp.joined_texts(tt, vt)
        else:
            slots[at + 1::stride] = tt
            for j, key in enumerate(tp.keys):
                slots[at + 2 + 2 * j::stride] = [key] * n
                slots[at + 3 + 2 * j::stride] = vt[j::m]
            slots[at + tp.pieces - 1::stride] = [b"}"] * n
        slots[at::stride] = _heads(tp, data_len, first_sequence + i + n_topics * np.arange(n), ns)
        lengths[:, i] = data_len + MESSAGE_HEAD_BYTES
        at += tp.pieces
    channels = np.tile(np.array([tp.channel_id for tp, _ in used], dtype=np.int64), n)
    return b"".join(slots), channels, np.repeat(ns, n_topics), lengths.reshape(-1)


def _ns(t: np.ndarray) -> np.ndarray:
    """Log times [ns] as ``int(round(t * 1e9))`` (round half to even of the same product)."""
    return np.rint(np.asarray(t, dtype=np.float64) * 1e9).astype(np.int64)


def _heads(tp: BatchTopic, data_len: np.ndarray, sequence: np.ndarray, ns: np.ndarray) -> list[bytes]:
    """Each message's record header followed by ``{"t":`` (36 bytes each)."""
    head = np.zeros(len(ns), dtype=_HEAD)
    head["op"], head["len"], head["ch"] = MESSAGE_OPCODE, data_len + 22, tp.channel_id
    head["seq"] = sequence & 0xFFFFFFFF
    head["log"] = head["pub"] = ns
    head["open"] = _OPEN
    return head.view("S36").tolist()


def _texts(tp: BatchTopic, t: np.ndarray, vals: np.ndarray, tt=None, t_len=None):
    """A topic's time texts, value texts (row-major) and each message's data bytes."""
    n, m = len(t), len(tp.keys)
    if tt is None:
        tt, t_len = time_tokens(t)
    data_len = t_len + tp.fixed_bytes
    vt: list[bytes] = []
    if m:
        vt, row_len = row_tokens(vals[:n])
        data_len = data_len + row_len
    return tt, vt, data_len
