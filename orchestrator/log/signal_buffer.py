"""The signal messages of a run held until they are written as one batch (orchestrator/log/signal_batch.py).

Per topic: the times [s], the values and, for the order of the file, the number of the call that gave them
(one counter over all topics, so the batch is written in the order the messages were given). A topic of at
most ``SMALL`` values keeps them in a Python list (``ndarray.tolist`` of a few values costs less than a numpy
row copy); a larger one in a preallocated float64 array of ``rows`` rows. ``full`` says when a topic reached
its capacity; ``take`` hands over every topic's batch as new arrays (the buffers are reused at once).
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

    def __init__(self, sizes: list[int | None], batch_values: int = 1 << 16, batch_steps: int = 4096):
        self.topics = [None if m is None else _Topic(m, max(1, min(batch_steps, batch_values // max(m, 1))))
                       for m in sizes]
        self.calls = 0
        self.full = False

    def put(self, tid: int, t: float, values: np.ndarray) -> None:
        """One message of topic ``tid``: time ``t`` [s] and its float64 values (copied)."""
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

    @property
    def empty(self) -> bool:
        return self.calls == 0

    def take(self) -> list[tuple[int, np.ndarray, np.ndarray, np.ndarray]]:
        """(tid, call numbers, times [s], values (n, m)) of every topic with messages; the buffers are emptied."""
        out = []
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
