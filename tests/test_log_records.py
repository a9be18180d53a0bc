"""The compiled record builder of the MCAP log (orchestrator/log/logrec.c, batch_records.py) against the Python
reference path (orchestrator/log/signal_batch.py, mcap_file.message_indexes_numpy), byte for byte: the
float64 texts against orjson (random bit patterns, every power of two, subnormals, decimals, ±inf, NaN), the
records of random batches (irregular steps, row batches, a topic of no values, sequence numbers past 2^32),
a chunk's message indexes, and whole runs (every message read back with the ``mcap`` package's reader, the
same bytes as the Python path's log). A missing or stale library is a clear error."""
import ctypes
import shutil
import subprocess

import numpy as np
import pytest
from mcap.reader import make_reader

from orchestrator import load_scenario, run
from orchestrator.log import logrec_lib, pow10_table
from orchestrator.log.batch_records import RecordBuilder, RowBatch, message_indexes
from orchestrator.log.mcap_file import message_indexes_numpy
from orchestrator.log.signal_batch import BatchTopic, build_records, number_tokens
from orchestrator.log.signal_buffer import SignalBuffer
from orchestrator.log.signal_json import SignalMessage

NAMES = [["x", "v"], ["F"], [], ['c[1].y"q', "b"], [f"node[{k}].w" for k in range(40)]]


def _c_tokens(values: np.ndarray, lib=None) -> list[bytes]:
    lib = lib or logrec_lib.load()
    a = np.ascontiguousarray(values, dtype=np.float64)
    out = ctypes.create_string_buffer(25 * len(a) + 1)
    lengths = np.empty(len(a), dtype=np.int64)
    n = lib.dcw_log_numbers(len(a), a.ctypes.data, out, lengths.ctypes.data)
    raw, ends = out.raw[:n], np.cumsum(lengths).tolist()
    return [raw[e - k:e] for e, k in zip(ends, lengths.tolist())]


def _number_sets():
    rng = np.random.default_rng(20261217)
    powers = np.array([2.0 ** e for e in range(-1074, 1024)])
    near = powers[52:-1].view(np.uint64)[:, None] + np.arange(-2, 3, dtype=np.int64).astype(np.uint64)[None, :]
    return {
        "random bits": rng.integers(0, 2 ** 64, size=300_000, dtype=np.uint64).view(np.float64),
        "subnormals": np.arange(0, 20_000, dtype=np.uint64).view(np.float64),
        "powers of two": np.concatenate([powers, -powers]),
        "next to powers of two": near.reshape(-1).view(np.float64),
        "short decimals": np.array([float(f"{rng.random():.{k}g}e{e}") for k in range(1, 18)
                                    for e in range(-320, 308, 7)]),
        "integers and halves": np.arange(-3000, 3000) * 0.5,
        "format edges": np.array([1e16, 9999999999999998.0, 1e15, 1e-5, 1.5e-5, 9.9e-6, 1e-7, 1e21, 1e22, 1e23,
                                  5e-324, 1.7976931348623157e308, 2.2250738585072014e-308, 0.1, -0.0, 0.0,
                                  123456789012345678.0, np.inf, -np.inf, np.nan, -np.nan]),
    }


@pytest.mark.parametrize("name", list(_number_sets()))
def test_number_texts_are_orjsons(name):
    values = _number_sets()[name]
    ref, got = number_tokens(values), _c_tokens(values)
    bad = [i for i, (a, b) in enumerate(zip(ref, got)) if a != b]
    assert len(got) == len(ref) and not bad, [(repr(float(values[i])), ref[i], got[i]) for i in bad[:5]]


def test_number_texts_read_back_bit_identical():
    values = _number_sets()["random bits"]
    back = np.array([float(t) if t != b"null" else np.nan for t in _c_tokens(values)])
    same = (back.view(np.uint64) == values.view(np.uint64)) | (np.isnan(back) & np.isnan(values))
    assert same.all()


def test_pow10_table_is_the_generated_one():
    assert pow10_table.HEADER.read_text() == pow10_table.header_text()
    for e in range(-1600, 1600):          # floor(log2 10^e) of logrec.c against exact integer arithmetic
        f = pow10_table.floor_log2_pow10(e)
        num, den = (10 ** e, 1) if e >= 0 else (1, 10 ** -e)
        assert (num >= den << f if f >= 0 else num << -f >= den) and \
            (num < den << (f + 1) if f + 1 >= 0 else num << -(f + 1) < den)


def _values(rng, n, m):
    bits = rng.integers(0, 2 ** 63, size=(n, m), dtype=np.int64)
    bits[rng.random((n, m)) < 0.5] *= -1
    v = bits.view(np.float64).copy()          # any bit pattern, or physics-like values of one scale
    if rng.random() < 0.5:
        v = rng.standard_normal((n, m)) * 10.0 ** float(rng.integers(-9, 12))
    if n > 8 and m:
        v[3, 0], v[4, 0], v[5, 0], v[6, 0] = np.inf, -np.inf, np.nan, -0.0
    return v


def _topics(names=NAMES):
    return [BatchTopic(c + 1, SignalMessage(nm).keys) for c, nm in enumerate(names)] + [None]


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_batch_records_are_the_python_paths(seed):
    rng = np.random.default_rng(seed)
    buf = SignalBuffer([len(nm) for nm in NAMES] + [None], batch_values=1 << 14)
    for step in range(60):                   # every topic on some steps, in varying order, irregular times
        t = step * 1e-3 + float(rng.random()) * 1e-4
        for c in rng.permutation(len(NAMES))[: int(rng.integers(1, len(NAMES) + 1))].tolist():
            buf.put(c, t, _values(rng, 1, len(NAMES[c]))[0])
    batch = buf.take()
    topics = _topics()
    first = 2 ** 32 - 17                     # the sequence numbers wrap in the record (u32)
    ref = build_records([topics[b[0]] for b in batch], [b[1:] for b in batch], first)
    got = RecordBuilder(topics).build(batch, first)
    assert bytes(got[0]) == ref[0] and len(ref[0]) > 0
    for a, b in zip(got[1:], ref[1:]):
        np.testing.assert_array_equal(a, b)


def test_row_batches_are_the_python_paths():
    rng = np.random.default_rng(7)
    names = NAMES[:4]
    sources = [np.zeros(len(nm)) for nm in names]
    buf = SignalBuffer([len(nm) for nm in names])
    buf.set_rows(list(range(len(names))), sources)
    record = buf.row_recorder(1e9, lambda: None)
    for step in range(300):
        for s in sources:
            s[:] = _values(rng, 1, s.size)[0]
        record(None, step * 2.5e-4)
    buf.row_batch = True
    (rows,) = buf.take()
    assert type(rows) is RowBatch and rows.rows == 300
    topics = _topics(names)
    ref = build_records(topics, [b[1:] for b in rows.split()], 5)
    got = RecordBuilder(topics).build([rows], 5)
    assert bytes(got[0]) == ref[0]
    for a, b in zip(got[1:], ref[1:]):
        np.testing.assert_array_equal(a, b)


def test_message_indexes_are_the_numpy_ones():
    rng = np.random.default_rng(3)
    n = 5000
    ch = rng.choice([1, 2, 5, 9], size=n).astype(np.int64)
    lt = np.sort(rng.integers(0, 10 ** 12, size=n)).astype(np.int64)
    off = np.cumsum(rng.integers(40, 400, size=n)).astype(np.int64)
    ref, ref_at = message_indexes_numpy(ch, lt, off)
    got, got_at = message_indexes(ch, lt, off)
    assert bytes(got) == ref and got_at == ref_at and list(got_at) == [1, 2, 5, 9]


def _messages(path):
    with open(path, "rb") as f:
        return [(ch.topic, m.sequence, m.log_time, m.publish_time, m.data)
                for _, ch, m in make_reader(f).iter_messages(log_time_order=False)]


@pytest.mark.parametrize("writer", ["thread", "inline"])
def test_runs_log_what_the_python_path_logs(osc_scenario, tmp_path, monkeypatch, writer):
    """A real run of two oscillator FMUs (Real and Integer outputs: the put path): every message as ``mcap``
    reads it is the Python path's, byte for byte."""
    logs = {}
    for mode in ("python", "c"):
        monkeypatch.setenv("DCW_COSIM_LOG_RECORDS", mode)
        s, infos = load_scenario(osc_scenario(step=1e-3, stop=0.4, name=f"osc_{mode}"))
        s.logging.writer = writer
        r = run(s, infos, out_dir=tmp_path / mode)
        assert r.ok, r.error
        logs[mode] = _messages(r.log_path)
    assert len(logs["c"]) > 1600 and logs["c"] == logs["python"]


def test_the_trivial_pairs_rows_are_the_python_paths(tmp_path, monkeypatch):
    """Two pythonfmu FMUs with Real signals only (benchmarks/fmus): every topic a row topic."""
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    sys.path.insert(0, str(root / "benchmarks"))
    try:
        import trivial_pair
    finally:
        sys.path.remove(str(root / "benchmarks"))
    osc, spring = trivial_pair.build_pair(tmp_path / "fmus")
    scenario = tmp_path / "pair.yaml"
    scenario.write_text(trivial_pair.SCENARIO.format(osc=osc, spring=spring, stop=0.5))
    logs = {}
    for mode in ("python", "c"):
        monkeypatch.setenv("DCW_COSIM_LOG_RECORDS", mode)
        s, infos = load_scenario(scenario)
        r = run(s, infos, out_dir=tmp_path / mode)
        assert r.ok, r.error
        logs[mode] = _messages(r.log_path)
    signals = [m for m in logs["c"] if m[0].endswith(("/outputs", "/inputs"))]
    assert len(signals) == 4 * 501 and logs["c"] == logs["python"]


def test_missing_library_is_a_clear_error(osc_scenario, tmp_path, monkeypatch):
    monkeypatch.setattr(logrec_lib, "_LIB", None)
    monkeypatch.setenv("DCW_COSIM_LOGREC_PATH", str(tmp_path / "nowhere" / logrec_lib.library_filename()))
    s, infos = load_scenario(osc_scenario(step=0.01, stop=0.1))
    r = run(s, infos, out_dir=tmp_path / "out")
    assert not r.ok and "record builder" in r.error and "is not built" in r.error and "pip install -e ." in r.error


@pytest.mark.skipif(shutil.which("cc") is None, reason="needs a C compiler to build a stale library")
def test_stale_library_is_a_clear_error(tmp_path, monkeypatch):
    lib = tmp_path / logrec_lib.library_filename()
    src = [str(logrec_lib.HERE / s) for s in logrec_lib.SOURCES if s.endswith(".c")]
    subprocess.run(["cc", "-shared", "-fPIC", "-O0", '-DDCW_LOGREC_HASH="0123456789abcdef"', *src, "-o", str(lib),
                    "-lm"], check=True)
    monkeypatch.setattr(logrec_lib, "_LIB", None)
    monkeypatch.setenv("DCW_COSIM_LOGREC_PATH", str(lib))
    with pytest.raises(logrec_lib.LogRecordsLibraryError, match="built from other C sources.*rebuild it with"):
        logrec_lib.load()


def test_a_failing_record_build_fails_the_run(osc_scenario, tmp_path, monkeypatch):
    """An error while the writer thread writes the batches (here the record builder raising) is the run's
    error, also when the thread meets it only at the last batches (handed over with /run_status)."""
    def failing(self, batch, first_sequence):
        raise MemoryError("no memory for the records")
    monkeypatch.setattr(RecordBuilder, "build", failing)
    s, infos = load_scenario(osc_scenario(step=0.01, stop=0.2))
    s.logging.writer = "thread"
    r = run(s, infos, out_dir=tmp_path / "out")
    assert not r.ok and "no memory for the records" in r.error


@pytest.mark.skipif(shutil.which("cc") is None, reason="needs a C compiler")
def test_number_texts_without_128_bit_integers(tmp_path):
    """The portable 64x64 -> 128-bit product (compilers without __int128) gives the same texts."""
    lib_path = tmp_path / logrec_lib.library_filename()
    src = [str(logrec_lib.HERE / s) for s in logrec_lib.SOURCES if s.endswith(".c")]
    subprocess.run(["cc", "-shared", "-fPIC", "-O2", "-DDCW_NO_INT128", *src, "-o", str(lib_path), "-lm"], check=True)
    lib = ctypes.CDLL(str(lib_path))
    logrec_lib._declare(lib)
    for name in ("random bits", "subnormals", "powers of two", "short decimals"):
        values = _number_sets()[name]
        assert _c_tokens(values, lib) == number_tokens(values), name
