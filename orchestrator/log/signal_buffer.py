"""The signal messages of a run held until they are written as one batch (orchestrator/log/signal_batch.py).

Per topic: the times [s], the values and, for the order of the file, the number of the call that gave them
(one counter over all topics, so the batch is written in the order the messages were given). A topic of at
most ``SMALL`` values keeps them in a Python list (``ndarray.tolist`` of a few values costs less than a numpy
row copy); a larger one in a preallocated float64 array of ``rows`` rows. ``full`` says when a topic reached
its capacity (the caller takes the batch at the end of the step, so that batches hold whole steps; a put
into a topic at capacity must take it first: ``at_capacity``); ``take`` hands over every topic's batch as
new arrays (the buffers are reused at once).

*Row topics* (``set_rows``): small topics written together at every logged step from fixed float64
arrays (e.g. a simulator's ``real_values``); ``row_recorder``'s function appends the bytes of all of them to
one bytearray (one join and one extend a step: no Python float is made), read back with ``np.frombuffer`` when the
batch is taken; with ``row_batch`` set, ``take`` hands them over unsplit, as one ``RowBatch``
(orchestrator/log/batch_records.py: the compiled record builder reads the bytes as they are).
"""
from __future__ import annotations

import numpy as np

SMALL = 16


class _Topic:
    __slots__ = ("m", "cap", "t", "k", "flat", "rows")

    def __init__(self, m: int, cap: int):
        self.m, self.cap = m, cap
        self.t: list[float] = []
        self.k: list[int] = []
        self.flat: list[float] | None = [] if m <= SMALL else None
        self.rows = None if m <= SMALL else np.empty((cap, m))


class SignalBuffer:
    """Buffers of the signal topics ``sizes[tid]`` (values per message; None: not a signal topic)."""

    def __init__(self, sizes: list[int | None], batch_values: int = 1 << 15, batch_steps: int = 4096):
        per_step = max(1, sum(m for m in sizes if m is not None))      # a batch of about batch_values values
        cap = max(1, min(batch_steps, batch_values // per_step))
        self.topics = [None if m is None else _Topic(m, cap) for m in sizes]
        self.calls = 0
        self.full = False
        self.row_batch = False
        self.set_rows([], [])

    def set_rows(self, tids: list[int], sources: list[np.ndarray]) -> None:
        """The row topics ``tids`` (each a small topic) and the float64 arrays their values are read from at
        every recorded row (the same array objects for the whole run, e.g. a simulator's ``real_values``)."""
        for a in sources:
            if a.dtype != np.float64 or not a.flags.c_contiguous:
                raise ValueError("row topic sources must be C-contiguous float64 arrays")
        self.row_tids = list(tids)
        self.row_views = [memoryview(a).cast("B") for a in sources]     # bytearray.extend copies them
        self.row_sizes = [self.topics[tid].m for tid in tids]
        self.row_cap = min([self.topics[tid].cap for tid in tids], default=1)
        self.row_t: list[float] = []         # cleared in place by take: row_recorder holds them
        self.row_bytes = bytearray()
        self._row_started = [0.0]
        self._rows_taken = 0

    def row_recorder(self, max_age_s: float, on_full):
        """A function ``record(_, t)`` (the signature of an observer's ``step_complete``, so that the master
        calls it directly): one message on every row topic at time ``t`` [s], the values copied from their
        sources now (one join of the sources, one bytearray extend); it calls ``on_full()`` when the batch
        should be taken (a topic is full, or the first row is ``max_age_s`` of wall time old). Row topics are
        then the batch's only signal messages."""
        import time

        times, extend, join, cap = self.row_t, self.row_bytes.extend, b"".join, self.row_cap
        views, clock, started = tuple(self.row_views), time.monotonic, self._row_started

        def record(_, t: float) -> None:
            if not times:
                started[0] = clock()
            times.append(t)
            extend(join(views))
            if len(times) >= cap or clock() - started[0] >= max_age_s:
                on_full()
        return record

    @property
    def rows_recorded(self) -> int:
        """How many rows ``row_recorder``'s function recorded (taken or not)."""
        return self._rows_taken + len(self.row_t)

    def put(self, tid: int, t: float, values: np.ndarray) -> None:
        """One message of topic ``tid``: time ``t`` [s] and its float64 values (copied)."""
        if self.row_tids:
            raise RuntimeError("signal messages of row topics are written with row_recorder only")
        b = self.topics[tid]
        b.t.append(t)
        b.k.append(self.calls)
        self.calls += 1
        if b.flat is not None:
            b.flat.extend(values.tolist())
        else:
            if values.size != b.m:
                raise ValueError(f"{values.size} values for {b.m} signal names")
            b.rows[len(b.t) - 1] = values
        if len(b.t) >= b.cap:
            self.full = True

    def at_capacity(self, tid: int) -> bool:
        """Whether topic ``tid`` holds as many messages as it can (take the batch before the next put)."""
        b = self.topics[tid]
        return len(b.t) >= b.cap

    @property
    def empty(self) -> bool:
        return self.calls == 0 and not self.row_t

    def take(self) -> list[tuple[int, np.ndarray, np.ndarray, np.ndarray]]:
        """(tid, call numbers, times [s], values (n, m)) of every topic with messages; the buffers are emptied."""
        out = self._take_rows()
        for tid, b in enumerate(self.topics):
            if b is None or not b.t:
                continue
            n = len(b.t)
            if b.flat is not None:
                if len(b.flat) != n * b.m:
                    raise ValueError(f"{len(b.flat)} values for {n} messages of {b.m} signal names")
                vals = np.array(b.flat, dtype=np.float64).reshape(n, b.m)
                b.flat = []
            else:
                vals = b.rows[:n].copy()
            out.append((tid, np.array(b.k, dtype=np.int64), np.array(b.t, dtype=np.float64), vals))
            b.t, b.k = [], []
        self.calls = 0
        self.full = False
        return out

    def _take_rows(self) -> list:
        from .batch_records import RowBatch

        n = len(self.row_t)
        if not n:
            return []
        batch = RowBatch(np.array(self.row_t, dtype=np.float64), bytes(self.row_bytes), self.row_tids,
                         self.row_sizes)
        self._rows_taken += n
        self.row_t.clear()
        self.row_bytes.clear()
        return [batch] if self.row_batch else batch.split()
