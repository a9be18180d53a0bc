"""JSON text of one signal message, ``{"t":0.001,"cp[1].x":12.5,...}``, rendered fast (docs/replay.md).

The keys of a topic are fixed, so each topic keeps one ``SignalMessage``: the JSON text between the values
(``{"t":``, ``,"cp[1].x":``, ..., ``}``) is made once; each step ``orjson`` renders the float64 array in C,
the text is split at the commas and joined with the fixed pieces (about 65 ns a value, against about 500 ns
for ``repr`` in a Python loop; docs/performance.md).

Numbers are orjson's shortest round-trip form (``1e-7``, ``1e+16``, ``-0.0``, ``0.1``): ``json.loads`` gives
back the bit-identical float64 (tests/test_signal_json.py checks random bit patterns). Non-finite values are
not JSON numbers; the master stops on them anyway, but a message that carries one must still parse everywhere:
+inf / -inf are written ``1e999`` / ``-1e999`` (valid JSON number literals that overflow to ±inf in Python's
``json`` and in JavaScript), NaN is written ``null`` (``np.array(..., dtype=float)`` reads it as NaN).
"""
from __future__ import annotations

import json
import math

import numpy as np
import orjson

_NUMPY = orjson.OPT_SERIALIZE_NUMPY
_POS_INF, _NEG_INF, _NAN = b"1e999", b"-1e999", b"null"


def _non_finite(x: float) -> bytes:
    return _NAN if x != x else (_POS_INF if x > 0 else _NEG_INF)


def number_text(x: float) -> bytes:
    """The JSON text of one float (forms as in the module doc)."""
    x = float(x)
    return orjson.dumps(x) if math.isfinite(x) else _non_finite(x)


class SignalMessage:
    """Renders one topic's messages: ``"t"`` first, then the FMI names in the given order (JSON-escaped as
    ``json.dumps`` does, ASCII)."""

    def __init__(self, names: list[str]):
        self.names = list(names)
        n = len(self.names)
        self.keys = [b"," + json.dumps(k).encode("ascii") + b":" for k in self.names]    # ,"cp[1].x":
        fixed = [b'{"t":'] + self.keys
        self._parts: list[bytes] = [b""] * (2 * n + 3)     # fixed, t, fixed, v1, ..., fixed, vn, "}"
        self._parts[0:2 * n + 1:2] = fixed
        self._parts[-1] = b"}"

    def render(self, t: float, values: np.ndarray) -> bytes:
        """The message's JSON bytes for time ``t`` [s] and the float64 ``values`` (one per name, in order)."""
        arr = np.ascontiguousarray(values, dtype=np.float64).reshape(-1)
        if arr.size != len(self.names):
            raise ValueError(f"{arr.size} values for {len(self.names)} signal names")
        parts = self._parts.copy()
        parts[1] = number_text(t)
        if arr.size:
            text = orjson.dumps(arr, option=_NUMPY)        # b"[v1,v2,...]": a number contains no comma
            nums = text[1:-1].split(b",")
            if b"n" in text:      # (memchr) only in "null": orjson writes every non-finite value as null
                for i in np.flatnonzero(~np.isfinite(arr)).tolist():
                    nums[i] = _non_finite(float(arr[i]))
            parts[3::2] = nums
        return b"".join(parts)


def record_json(obj: dict) -> bytes:
    """Compact JSON of a non-signal record (events, parameters, FMU log, errors), valid JSON even where a
    value is non-finite (written as in the module doc; ``json.dumps`` would write the non-JSON ``NaN`` /
    ``Infinity``). Objects json cannot encode are written as their ``str``."""
    try:
        return json.dumps(obj, separators=(",", ":"), default=str, allow_nan=False).encode()
    except ValueError:
        pass
    tokens: dict[str, bytes] = {}

    def swap(o):            # non-finite floats -> unique placeholder strings, put back as number text below
        if isinstance(o, float) and not math.isfinite(o):
            key = f"\x00nonfinite{len(tokens)}\x00"
            tokens[key] = _non_finite(o)
            return key
        if isinstance(o, dict):
            return {k: swap(v) for k, v in o.items()}
        if isinstance(o, (list, tuple)):
            return [swap(v) for v in o]
        return o

    text = json.dumps(swap(obj), separators=(",", ":"), default=str, allow_nan=False).encode()
    for key, token in tokens.items():
        text = text.replace(json.dumps(key).encode(), token)
    return text


def render_signal(names: list[str], t: float, values: np.ndarray) -> bytes:
    """One message for ``names`` (convenience for a single message; topics keep a ``SignalMessage``)."""
    return SignalMessage(names).render(t, values)
