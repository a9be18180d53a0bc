"""MCAP log of a run (docs/replay.md) — the format other tools (replay, report, export) build on.

Topics (message encoding ``json``, schema encoding ``jsonschema``; log_time = publish_time = simulation
time in integer nanoseconds):

    /<component>/outputs     every output of the FMU at every logged communication step
    /<component>/inputs      every input (what the FMU was given: connections, start values, events)
    /<component>/outputs/every_<n>   signals logged at their own decimation n (``logging.decimate``)
    /<component>/parameters  once, after initialization: every parameter's value
    /<component>/strings     String outputs and inputs, when they change (orchestrator/log/string_topics.py)
    /events                  {"t", "kind", ...}: "set" (scenario events), "rollback", ...
    /fmu_log                 {"t", "component", "status", "category", "message"}: FMU log callback
    /errors                  {"t", "component", "variable", "message"}: what stopped a run
    /run_status              {"t", "status", "error", "steps"}: last message of a finished run
    /master/step             {"t", "step_s"}: every communication step taken, with ``master.adaptive`` only

A signal message is a flat JSON object keyed by the FMI variable names plus ``"t"`` (seconds), e.g.
``{"t":0.001,"cp[1].x":12.5,...}``, so a reader with only the ``mcap`` package and ``json`` gets FMI names;
Foxglove plots ``/wall/outputs."impact_force"``. Values are written in their shortest round-trip form
(orjson, joined with the topic's fixed key text: orchestrator/log/signal_json.py), so decoding yields
bit-identical float64 values; a non-finite value (which stops the run) is written ``1e999`` / ``-1e999`` /
``null``. Integer and Boolean signals are written as numbers.

Metadata records: ``scenario`` (name, path, text), ``parameters`` (per component, JSON of the resolved
parameter values), ``versions`` (python, numpy, fmpy, mcap, dcw-cosim, platform), ``fmus`` (per component:
GUID, model name, file, sha256 of the FMU file), ``run`` (algorithm, step, start/stop time, decimation). Attachments: each FMU's
``<component>/modelDescription.xml`` and, with ``logging.attach_fmus``, ``<component>.fmu``.

Chunks are zstd (or lz4) compressed; the writer closes the current chunk and flushes the file at least every
``flush_interval`` seconds of wall time, so a killed run leaves a file whose messages up to the last flush
can be read (``orchestrator.log.reader`` tolerates the missing end; so does ``mcap``'s StreamReader up to the cut).
Signal messages are not rendered one by one: each step's values are copied into a ``SignalBuffer``
(float64 rows; with every topic small and logged every step, one ``row_recorder`` call a step), and a batch
of at most ``BATCH_SECONDS`` of wall time (or a full buffer) is turned into message records at once by the
compiled record builder (orchestrator/log/batch_records.py, logrec.c: no GIL held; a missing or stale library
is a clear error) — the same JSON bytes as ``SignalMessage.render`` and as the Python reference path
(``build_records``, orchestrator/log/signal_batch.py; env ``DCW_COSIM_LOG_RECORDS=python``) — and written
with their message indexes by ``McapFile`` (orchestrator/log/mcap_file.py); any other record writes the batch
first, so the file keeps the order the records were given in.
By default (``logging.writer: thread``) the master's thread only fills the buffer, and a background thread
builds the batches' records, compresses the chunks (zstd releases the GIL) and writes the file
(``ThreadSink``); ``inline`` does all of it in the master's thread (``McapSink``); with ``process`` a child
process renders and writes (``ProcessSink``): the master only packs each step's float64 arrays into one
buffer and pipes it; if the master dies, the writer finishes the file with what it received.

JSON was measured against protobuf in benchmarks/master_overhead.py (docs/performance.md).
"""
from __future__ import annotations

import hashlib
import json
import platform
import struct
import sys
import time
from pathlib import Path

import numpy as np

from ..errors import CosimError
from ..master.observers import Observer
from . import logrec_lib
from .mcap_file import McapFile
from .signal_batch import BatchTopic, build_records
from .signal_buffer import SignalBuffer
from .signal_json import SignalMessage, record_json
from .string_topics import StringTopics

TOOL_VERSION = "0.1.0"


def _compiled_indexes():
    from .batch_records import message_indexes

    return message_indexes


def record_builder(topics):
    """The compiled record builder of a log's signal topics (orchestrator/log/batch_records.py); a missing
    or stale library is a clear error (CosimError) naming the rebuild command."""
    from .batch_records import RecordBuilder

    try:
        return RecordBuilder(topics)
    except logrec_lib.LogRecordsLibraryError as exc:
        raise CosimError(str(exc)) from None


def _ns(t: float) -> int:
    return int(round(t * 1e9))


def _signal_schema(title: str, names: list[str], units: list[str], descriptions: list[str]) -> bytes:
    props = {"t": {"type": "number", "description": "simulation time [s]"}}
    for n, u, d in zip(names, units, descriptions):
        props[n] = {"type": "number", "description": (d + (f" [{u}]" if u else "")).strip()}
    return json.dumps({"title": title, "type": "object", "properties": props}, separators=(",", ":")).encode()


_JSON_TYPE = {"Real": "number", "Integer": "integer", "Boolean": "boolean", "String": "string"}


def _parameter_schema(title: str, variables) -> bytes:
    """JSON schema of a component's /parameters message: one property per logged parameter, with its type,
    description and unit; ``null`` allowed (a value the FMU would not report is logged as null)."""
    props = {"t": {"type": "number", "description": "simulation time [s]"}}
    for v in variables:
        if v.causality in ("parameter", "calculatedParameter") and v.type in _JSON_TYPE:
            unit = getattr(v, "unit", None)
            desc = ((v.description or "") + (f" [{unit}]" if unit else "")).strip()
            props[v.name] = {"type": [_JSON_TYPE[v.type], "null"], **({"description": desc} if desc else {})}
    return json.dumps({"title": title, "type": "object", "properties": props}, separators=(",", ":")).encode()


def _event_schema(props: dict) -> bytes:
    """Schema of /events, /fmu_log, /errors, /run_status: every field but t may be null (e.g. no error)."""
    return json.dumps({"type": "object", "properties": {"t": {"type": "number"},
                                                        **{k: {"type": [v, "null"]} for k, v in props.items()}}}).encode()


def versions() -> dict[str, str]:
    out = {"dcw-cosim": TOOL_VERSION, "python": sys.version.split()[0], "platform": platform.platform(),
           "numpy": np.__version__}
    for mod in ("fmpy", "mcap", "pythonfmu", "scipy", "yaml"):
        try:
            m = __import__(mod)
            out[mod] = str(getattr(m, "__version__", "?"))
        except Exception:
            pass
    return out


class McapSink:
    """Writes the records of one log (in this process). Topics are registered first. Signal messages are
    held in a ``SignalBuffer`` (float64 rows) and written as one batch of records (orchestrator/log/
    signal_batch.py) when a topic's buffer is full, ``BATCH_SECONDS`` of wall time passed at the end of a
    step, or before any other record (so the file keeps the order the records were given in)."""

    BATCH_SECONDS = 0.1           # keeps flush_interval's promise for slow runs (a killed run loses ~0.1 s more)
    BATCH_VALUES = 1 << 17        # values a batch (SignalBuffer): its Python work is per batch, the rest in C

    def __init__(self, path, compression="zstd", chunk_size=1 << 20, flush_interval_s=1.0):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.path, "wb")
        compiled = not logrec_lib.python_requested()
        self._writer = McapFile(self._file, chunk_size=chunk_size, compression=compression,
                                message_indexes=_compiled_indexes() if compiled else None)
        self._writer.start(profile="", library=f"dcw-cosim {TOOL_VERSION}")
        self.flush_interval_s = flush_interval_s
        self._last_flush = time.monotonic()
        self._cids: list[int] = []
        self._messages: list[SignalMessage | None] = []
        self._batch_topics: list[BatchTopic | None] = []
        self._pending = SignalBuffer([])
        self._pending_since = time.monotonic()
        self._builder = None              # the compiled record builder (None: the Python reference path)

    def header(self, metadata: dict, attachments: list, topics: list) -> None:
        """metadata {name: {k: v}}, attachments [(name, media_type, t, data)], topics [(topic, schema_name,
        schema bytes, names or None)]; topic ids are the list positions."""
        w = self._writer
        for name, data in metadata.items():
            w.add_metadata(name, data)
        for name, media, t, data in attachments:
            w.add_attachment(log_time=_ns(t), create_time=_ns(t), name=name, media_type=media, data=data)
        for topic, schema_name, schema, names in topics:
            sid = w.register_schema(name=schema_name, encoding="jsonschema", data=schema)
            self._cids.append(w.register_channel(topic=topic, message_encoding="json", schema_id=sid))
            message = SignalMessage(names) if names is not None else None
            self._messages.append(message)
            self._batch_topics.append(None if message is None else BatchTopic(self._cids[-1], message.keys))
        self._pending = SignalBuffer([None if names is None else len(names) for *_, names in topics],
                                     batch_values=self.BATCH_VALUES)
        if not logrec_lib.python_requested():
            self._builder = record_builder(self._batch_topics)

    def _write(self, tid: int, t: float, data: bytes) -> None:
        ns = _ns(t)
        self._writer.add_message(self._cids[tid], ns, data, ns)
        self._maybe_flush()

    def _write_batch(self, batch: list) -> None:
        """The records of a ``SignalBuffer.take()``."""
        w = self._writer
        if self._builder is not None:
            blob, channels, times_ns, lengths = self._builder.build(batch, w.sequence)
        else:
            blob, channels, times_ns, lengths = build_records([self._batch_topics[b[0]] for b in batch],
                                                              [b[1:] for b in batch], w.sequence)
        w.sequence += len(lengths)
        w.add_records(blob, channels, times_ns, lengths)
        self._maybe_flush()

    def _maybe_flush(self) -> None:
        if time.monotonic() - self._last_flush >= self.flush_interval_s:
            self._flush_file()

    def _flush_file(self) -> None:
        self._writer.flush()
        self._last_flush = time.monotonic()

    _add = _write            # ThreadSink hands the record to its thread instead
    _add_batch = _write_batch

    def _write_pending(self) -> None:
        if not self._pending.empty:
            self._add_batch(self._pending.take())
        self._pending_since = time.monotonic()

    def signal(self, tid: int, t: float, values) -> None:
        if self._pending.at_capacity(tid):       # (a step with more messages than usual on this topic)
            self._write_pending()
        self._pending.put(tid, t, values)

    def row_recorder(self, tids: list[int], sources: list[np.ndarray]):
        """Row topics (``SignalBuffer.set_rows``) and the function ``record(_, t)`` that records one message
        on each (and writes the batch when it is full or old)."""
        self._pending.set_rows(tids, sources)
        self._pending.row_batch = self._builder is not None
        return self._pending.row_recorder(self.BATCH_SECONDS, self.write_pending)

    @property
    def rows_recorded(self) -> int:
        return self._pending.rows_recorded

    def write_pending(self) -> None:
        """Write (hand over) the signal messages held so far."""
        self._write_pending()

    def json(self, tid: int, t: float, obj: dict) -> None:
        self._write_pending()
        self._add(tid, t, record_json({"t": t, **obj}))

    def end_of_step(self) -> None:
        """The records of one communication step are complete: the batch is written when a topic is full or
        the batch is old enough."""
        if self._pending.full or time.monotonic() - self._pending_since >= self.BATCH_SECONDS:
            self._write_pending()

    def flush(self, wait: bool = False) -> None:
        self._write_pending()
        self._flush_file()

    def finish(self) -> None:
        self._write_pending()
        self._writer.finish()
        self._file.close()


class ThreadSink(McapSink):
    """McapSink whose writing (building the batches' records, zstd chunk compression, file I/O) runs in a
    background thread. The caller's thread only copies each message's values into the ``SignalBuffer``; each
    full or ``BATCH_SECONDS`` old batch (a snapshot: new arrays), each event, error and flush is handed to the
    thread at once, in the order given. zstd compression releases the GIL, so it runs on another core when
    one is free; when more than ``QUEUE_BATCHES`` batches wait, the caller waits for the thread. A killed run
    loses the batches not yet written besides what a flush had not reached yet."""

    QUEUE_BATCHES = 16

    def __init__(self, path, compression="zstd", chunk_size=1 << 20, flush_interval_s=1.0):
        import queue

        super().__init__(path, compression, chunk_size, flush_interval_s)
        self._queue = queue.SimpleQueue()        # C queue: a put is ~0.1 µs (queue.Queue: several µs)
        self._thread = None
        self._error: BaseException | None = None
        self._reported = False
        self.thread_cpu_s = 0.0            # CPU time of the writer thread (benchmarks/master_overhead.py)

    def header(self, metadata, attachments, topics):
        import threading

        super().header(metadata, attachments, topics)
        self._thread = threading.Thread(target=self._drain, name="cosim-mcap-writer", daemon=True)
        self._thread.start()

    def _drain(self):
        import threading

        q = self._queue
        cpu0 = time.thread_time()
        try:
            while (item := q.get()) is not _FINISH_ITEM:
                if item is _FLUSH_ITEM:
                    self._flush_file()
                elif isinstance(item, threading.Event):
                    item.set()
                elif isinstance(item, list):
                    self._write_batch(item)
                else:
                    self._write(*item)
        except BaseException as exc:        # reported to the master at its next record (or at finish)
            self._error = exc
            while q.get() is not _FINISH_ITEM:
                pass
        finally:
            self.thread_cpu_s = time.thread_time() - cpu0

    def _hand_over(self, item) -> None:
        if self._error is not None:        # raised once (the run stops with it); later records are dropped
            if not self._reported:
                self._reported = True
                raise CosimError(f"writing the MCAP log {self.path} failed: {self._error}") from self._error
            return
        q = self._queue
        if q.qsize() > self.QUEUE_BATCHES:
            while q.qsize() > self.QUEUE_BATCHES // 2 and self._error is None and self._thread.is_alive():
                time.sleep(0.0005)
        q.put(item)

    def _add(self, tid, t, data):
        self._hand_over((tid, t, data))

    _add_batch = _hand_over

    def flush(self, wait: bool = False):
        """Hand everything over and flush the file; ``wait``: return once it is in the file (the first
        step of a run, so that a crash of the master soon after leaves a log with its header)."""
        import threading

        self._write_pending()
        self._hand_over(_FLUSH_ITEM)
        if wait and self._thread is not None:
            done = threading.Event()
            self._hand_over(done)
            while not done.wait(0.05) and self._error is None and self._thread.is_alive():
                pass

    def finish(self):
        if self._thread is not None:
            try:
                self._write_pending()
            except CosimError:
                pass                      # raised again below
            self._queue.put(_FINISH_ITEM)
            self._thread.join()
            self._thread = None
        if self._error is None:
            self._writer.finish()
            self._file.close()
            return
        try:
            self._file.close()
        except OSError:
            pass                          # the same error as the one reported below
        raise CosimError(f"writing the MCAP log {self.path} failed: {self._error}") from self._error


_FLUSH_ITEM, _FINISH_ITEM = object(), object()


_SIG, _JSON, _FLUSH, _FINISH = 0, 1, 2, 3
_HEAD = struct.Struct("<BHdI")         # kind, topic id, t, payload bytes; then the payload


def _writer_process(conn, args):
    """Child process of ProcessSink: receive batches of records, write them; finish the file on EOF too."""
    import signal as _signal

    _signal.signal(_signal.SIGINT, _signal.SIG_IGN)      # Ctrl-C is the parent's to handle
    sink = McapSink(*args)
    try:
        sink.header(*conn.recv())
        while True:
            try:
                buf = conn.recv_bytes()
            except EOFError:          # the parent died: keep what we have, finish the file
                break
            if not _write_piped(sink, buf):
                break
            sink.end_of_step()
    finally:
        sink.finish()
        conn.close()


def _write_piped(sink, buf: bytes) -> bool:
    """The records of one batch into ``sink`` in their order; False at the finish record."""
    off, end, head = 0, len(buf), _HEAD.size
    while off < end:
        kind, tid, t, n = _HEAD.unpack_from(buf, off)
        off += head
        if kind == _SIG:
            sink.signal(tid, t, np.frombuffer(buf, dtype=np.float64, count=n // 8, offset=off))
        elif kind == _JSON:
            sink.json(tid, t, json.loads(buf[off:off + n]))
        elif kind == _FLUSH:
            sink.flush()
        else:
            return False
        off += n
    return True


class ProcessSink:
    """Same interface as McapSink; formatting, compression and writing happen in a child process, so the
    master only packs each step's float64 arrays (header + raw bytes) into one buffer, piped to the child in
    one write per step (the machine's second core does the rest), so that a crash of the master loses no
    finished step. Events, errors, flushes and the finish go at once, behind the records before them (the
    file order is the caller's)."""

    def __init__(self, path, compression="zstd", chunk_size=1 << 20, flush_interval_s=1.0):
        import multiprocessing as mp

        if not logrec_lib.python_requested():
            record_builder([])            # a missing record builder is reported here, not by the child
        ctx = mp.get_context("spawn")
        self._conn, child = _pipe(ctx)
        self._proc = ctx.Process(target=_writer_process, args=(child, (str(path), compression, chunk_size,
                                                                      flush_interval_s)),
                                 name="cosim-mcap-writer", daemon=True)
        self._proc.start()
        child.close()
        self.pid = self._proc.pid          # the writer process (orchestrator/master/crash_guard.py waits for it)
        self._buf = bytearray()

    def header(self, metadata, attachments, topics):
        self._conn.send((metadata, attachments, topics))

    def signal(self, tid, t, values):
        data = values if (values.dtype == np.float64 and values.flags.c_contiguous) else \
            np.ascontiguousarray(values, dtype=np.float64)
        self._buf += _HEAD.pack(_SIG, tid, t, data.nbytes)
        self._buf += data.data

    def _send(self) -> None:
        if self._buf:
            self._conn.send_bytes(self._buf)
            self._buf = bytearray()

    def json(self, tid, t, obj):
        data = json.dumps(obj, default=str).encode()
        self._buf += _HEAD.pack(_JSON, tid, t, len(data)) + data
        self._send()

    def end_of_step(self):
        self._send()              # every finished step is in the pipe: a crash of the master loses none

    def flush(self, wait: bool = False):
        self._buf += _HEAD.pack(_FLUSH, 0, 0.0, 0)
        self._send()

    def finish(self):
        try:
            self._buf += _HEAD.pack(_FINISH, 0, 0.0, 0)
            self._send()
        finally:
            self._conn.close()
            self._proc.join(timeout=300)
        if self._proc.exitcode != 0:
            raise CosimError(f"the MCAP writer process failed (exit code {self._proc.exitcode})")


def _pipe(ctx):
    recv_end, send_end = ctx.Pipe(duplex=False)
    return send_end, recv_end


class McapLogger(Observer):
    """Observer writing the run to an MCAP file (see the module docstring for the layout).

    ``writer="thread"`` (default) buffers the values in the caller's thread and builds the records and writes
    them from a background thread (``ThreadSink``); ``"inline"`` does everything in the caller's thread
    (``McapSink``); ``"process"`` renders and writes in a child process (``ProcessSink``).
    """

    def __init__(self, path: str | Path, decimation: int = 1, compression: str = "zstd",
                 chunk_size: int = 1 << 20, flush_interval_s: float = 1.0, attach_fmus: bool = False,
                 metadata: dict[str, dict[str, str]] | None = None, writer: str = "thread",
                 decimate: dict[str, int] | None = None):
        self.finish_error: str | None = None   # a write error found when the log was closed
        self.path = Path(path)
        self.decimation = max(1, int(decimation))
        self.compression = compression
        self.chunk_size = chunk_size
        self.flush_interval_s = flush_interval_s
        self.attach_fmus = attach_fmus
        self.extra_metadata = metadata or {}
        self.writer = writer
        self.decimate = dict(decimate or {})      # "component.pattern" -> period (steps), overrides decimation
        self._sink = None
        self._tid: dict[str, int] = {}
        self._signal_topics: list = []
        self._batched = writer != "process"      # the process writer gets every step's arrays piped at once
        self._record = None                       # every signal topic a row topic: SignalBuffer.row_recorder
        self._row_values = 0
        self._rows = None                        # the sink whose row_recorder counts the rows
        self._strings = StringTopics(())
        self._count = 0
        self._step_tid = None
        self._step_value = np.zeros(1)
        self._values_written = 0
        self.writer_thread_cpu_s = 0.0         # CPU time of the ThreadSink's thread, known after the run

    @property
    def is_open(self) -> bool:
        return self._sink is not None

    @property
    def writer_pid(self) -> int | None:
        """The process id of the writer process (``writer="process"``) while the log is open, else None."""
        return getattr(self._sink, "pid", None)

    def _json(self, topic, t, obj):
        if self._sink is not None:
            self._sink.json(self._tid[topic], t, obj)

    def period_of(self, component: str, name: str) -> int:
        """Logging period (steps) of one signal: the first matching ``decimate`` pattern, else decimation."""
        from ..scenario.patterns import compile_pattern

        for pat, p in self.decimate.items():
            comp, _, var = pat.partition(".")
            if comp == component and compile_pattern(var).match(name):
                return int(p)
        return self.decimation

    def output_periods(self, ex, sim) -> dict[str, int]:
        return {n: self.period_of(sim.name, n) for n in sim.real_names}

    def _row_sources(self) -> list | None:
        """The arrays of every signal topic's values when all of them can be row topics (each logged at every
        logged step, all its FMU's outputs or inputs, few values): a simulator's ``real_values`` and
        ``input_values`` are the same arrays for the whole run (orchestrator/master/simulator.py)."""
        from .signal_buffer import SMALL

        sources = []
        for tid, sim, kind, period, pos in self._signal_topics:
            if period != self.decimation or pos is not None or not self._batched:
                return None
            if kind == "outputs" and not sim._only_real:
                return None
            values = sim.real_values if kind == "outputs" else sim.input_values
            if values.size > SMALL or values.dtype != np.float64 or not values.flags.c_contiguous:
                return None
            sources.append(values)
        return sources

    @property
    def values_written(self) -> int:
        """How many signal values were logged so far."""
        rows = self._rows.rows_recorded if self._rows is not None else 0
        return self._values_written + rows * self._row_values

    def _step_rows(self, ex, t):
        """``step_complete`` when every signal topic is a row topic (with decimation or String topics; else
        the row recorder itself is ``step_complete``): one call records the step."""
        if ex.steps % self.decimation == 0:
            self._record(ex, t)
            if self._strings.sims:
                self._strings.write(self._sink, t)

    def _write_signals(self, t: float, k: int | None = None):
        sink = self._sink
        if self._record is not None:
            self._record(None, t)
            if self._strings.sims:
                self._strings.write(sink, t)
            return
        for tid, sim, kind, period, pos in self._signal_topics:
            if k is not None and k % period:
                continue
            vals = sim.output_values() if kind == "outputs" else sim.input_values
            if pos is not None:
                vals = vals[pos]
            sink.signal(tid, t, vals)
            self._values_written += vals.size
        if self._strings.sims and (k is None or k % self.decimation == 0):
            self._strings.write(sink, t)
        sink.end_of_step()

    def flush(self, wait: bool = False):
        if self._sink is not None:
            self._sink.flush(wait)

    # -- observer hooks --------------------------------------------------------------------------------
    def _metadata(self, ex) -> tuple[dict, dict]:
        """The metadata records of the log and every component's parameter values."""
        s = ex.scenario
        metadata = {
            "scenario": {"name": s.name, "path": str(s.path or ""), "text": s.text, "description": s.description},
            "versions": versions(),
            "run": {"algorithm": s.master.algorithm, "order": json.dumps(s.master.order),
                    "step_s": repr(s.master.step_s), "start_time_s": repr(s.master.start_time_s),
                    "stop_time_s": repr(s.master.stop_time_s), "decimation": str(self.decimation),
                    "defaults": json.dumps(s.master.defaults),
                    "connections": json.dumps([[c.source, c.source_var, c.target, c.target_var, c.scale, c.offset]
                                               for c in s.connections])},
        }
        fmus, params, param_values = {}, {}, {}
        for sim in ex.simulators:
            info = sim.adapter.info
            fmus[f"{sim.name}.guid"] = info.guid
            fmus[f"{sim.name}.model_name"] = info.model_name
            fmus[f"{sim.name}.file"] = str(Path(info.path).resolve())
            fmus[f"{sim.name}.sha256"] = hashlib.sha256(Path(info.path).read_bytes()).hexdigest()
            param_values[sim.name] = self._parameter_values(sim)
            params[sim.name] = record_json(param_values[sim.name]).decode()
        metadata["fmus"] = fmus
        metadata["parameters"] = params
        metadata.update(self.extra_metadata)
        return metadata, param_values

    def simulation_initialized(self, ex, t):
        s = ex.scenario
        metadata, param_values = self._metadata(ex)
        attachments = []
        for sim in ex.simulators:
            info = sim.adapter.info
            attachments.append((f"{sim.name}/modelDescription.xml", "application/xml", t, info.model_description_xml))
            if self.attach_fmus:
                attachments.append((f"{sim.name}.fmu", "application/zip", t, Path(info.path).read_bytes()))
        topics = []

        def add(topic, schema_name, schema, names=None):
            self._tid[topic] = len(topics)
            topics.append((topic, schema_name, schema, names))

        for sim in ex.simulators:
            desc = {v.name: v.description for v in sim.adapter.info.variables.values()}
            for kind, names, units in (("outputs", sim.output_names, sim.output_units),
                                       ("inputs", sim.input_names, sim.input_units)):
                by_period: dict[int, list[int]] = {}
                for i, n in enumerate(names):
                    by_period.setdefault(self.period_of(sim.name, n), []).append(i)
                for period in sorted(by_period, key=lambda p: (p != self.decimation, p)):
                    idx = by_period[period]
                    sub = [names[i] for i in idx]
                    suffix = "" if period == self.decimation else f"/every_{period}"
                    topic = f"/{sim.name}/{kind}{suffix}"
                    add(topic, f"dcw_cosim.{sim.name}.{kind}{suffix.replace('/', '.')}",
                        _signal_schema(f"{sim.name} {kind}{suffix}", sub, [units[i] for i in idx],
                                       [desc[n] for n in sub]), sub)
                    pos = None if len(idx) == len(names) else np.array(idx, dtype=np.intp)
                    self._signal_topics.append((self._tid[topic], sim, kind, period, pos))
            add(f"/{sim.name}/parameters", f"dcw_cosim.{sim.name}.parameters",
                _parameter_schema(f"{sim.name} parameters", sim.adapter.info.variables.values()))
        self._step_tid = None
        if s.master.adaptive is not None:        # every actual communication step (orchestrator/master/adaptive.py)
            add("/master/step", "dcw_cosim.master.step",
                _signal_schema("master step", ["step_s"], ["s"], ["communication step just taken"]), ["step_s"])
            self._step_tid = self._tid["/master/step"]
        self._strings = StringTopics(ex.simulators)
        for sim in self._strings.sims:
            add(f"/{sim.name}/strings", f"dcw_cosim.{sim.name}.strings", StringTopics.schema(sim))
            self._strings.tids.append(self._tid[f"/{sim.name}/strings"])
        for topic, props in (("/events", {"kind": "string"}),
                             ("/fmu_log", {"component": "string", "status": "integer", "category": "string",
                                           "message": "string"}),
                             ("/errors", {"component": "string", "variable": "string", "message": "string"}),
                             ("/run_status", {"status": "string", "error": "string", "steps": "integer"})):
            add(topic, "dcw_cosim" + topic.replace("/", "."), _event_schema(props))
        cls = {"process": ProcessSink, "thread": ThreadSink}.get(self.writer, McapSink)
        try:
            self._sink = cls(self.path, self.compression, self.chunk_size, self.flush_interval_s)
            self._sink.header(metadata, attachments, topics)
        except OSError as exc:            # e.g. disk full or no permission: a clear error, not a traceback
            self._sink = None
            raise CosimError(f"writing the MCAP log {self.path} failed: {exc}") from exc
        sources = None if self._step_tid is not None else self._row_sources()
        self._record = None
        if sources is not None:
            self._record = self._sink.row_recorder([tid for tid, *_ in self._signal_topics], sources)
            self._row_values = sum(a.size for a in sources)
            self._rows = self._sink
            self.step_complete = self._step_rows if self.decimation > 1 or self._strings.sims else self._record
        for sim in ex.simulators:
            self._json(f"/{sim.name}/parameters", t, param_values[sim.name])
        self._write_signals(t)
        self.flush(wait=True)

    @staticmethod
    def _parameter_values(sim) -> dict:
        out = {}
        for v in sim.adapter.info.variables.values():
            if v.causality in ("parameter", "calculatedParameter") and v.type in ("Real", "Integer", "Boolean", "String"):
                try:
                    out[v.name] = sim.adapter.get_value(v.name)
                except Exception:
                    out[v.name] = None
        return out

    def step_complete(self, ex, t):
        if self._step_tid is not None:
            self._step_value[0] = ex.last_step_s
            self._sink.signal(self._step_tid, t, self._step_value)
        self._write_signals(t, ex.steps)

    def event(self, ex, t, kind, data):
        self._json("/events", t, {"kind": kind, **data})

    def log_message(self, ex, t, component, status, category, message):
        self._json("/fmu_log", t, {"component": component, "status": status, "category": category,
                                   "message": message})

    def record_error(self, t: float, component: str | None, variable: str | None, message: str):
        self._json("/errors", t, {"component": component, "variable": variable, "message": message})

    def record_failed_start(self, scenario, t: float, component: str | None, variable: str | None,
                            message: str, simulators=()) -> None:
        """A run that failed before the simulation started still gets a (small, finished) log: metadata,
        attachments of the FMUs that were loaded, the error on /errors and the status on /run_status."""
        if self._sink is not None:
            return
        topics, attachments, fmus = [], [], {}
        for sim in simulators:
            info = sim.adapter.info
            fmus[f"{sim.name}.guid"] = info.guid
            fmus[f"{sim.name}.model_name"] = info.model_name
            fmus[f"{sim.name}.file"] = str(Path(info.path).resolve())
            attachments.append((f"{sim.name}/modelDescription.xml", "application/xml", t, info.model_description_xml))
        metadata = {"scenario": {"name": scenario.name, "path": str(scenario.path or ""), "text": scenario.text,
                                 "description": scenario.description},
                    "versions": versions(), "fmus": fmus}
        for topic, props in (("/errors", {"component": "string", "variable": "string", "message": "string"}),
                             ("/run_status", {"status": "string", "error": "string", "steps": "integer"})):
            self._tid[topic] = len(topics)
            topics.append((topic, "dcw_cosim" + topic.replace("/", "."), _event_schema(props), None))
        sink = McapSink(self.path, self.compression, self.chunk_size, self.flush_interval_s)
        sink.header(metadata, attachments, topics)
        sink.json(self._tid["/errors"], t, {"component": component, "variable": variable, "message": message})
        sink.json(self._tid["/run_status"], t, {"status": "error", "error": message, "steps": 0})
        sink.finish()

    def simulation_finished(self, ex, t, status, error):
        if self._sink is None:
            return
        sink = self._sink
        try:
            try:                          # (the hand-over of /run_status may be the first to see a write error)
                self._json("/run_status", t, {"status": status, "error": error, "steps": ex.steps})
            finally:
                self._sink = None
                sink.finish()
        except Exception as exc:          # found only at the last hand-overs: the run must not say "completed"
            self.finish_error = str(exc)
            raise
        finally:
            self.writer_thread_cpu_s = getattr(sink, "thread_cpu_s", 0.0)
