"""Validation helpers shared by every message decoder (the wire's one rulebook).

Every message is a msgpack map with a schema version and a type tag. A decoder checks
everything a receiver relies on: msgpack well-formed and bounded, the schema version,
the type tag, every field's type, array sizes and shapes, finiteness, ids in range. A
failure raises :class:`ProtocolError` with a short reason; receivers drop the message
and count the reason, they never crash.

Float arrays travel as little-endian float64 bytes (exact, and far cheaper than
lists). Two readers of a float field share one check: :func:`_arr` (numpy, for
observers and tools) and :func:`_floats` (plain Python floats, for the tick path of
agent processes, where a hundred processes share two cores and every numpy call runs
with cold caches).
"""

from __future__ import annotations

import math
import struct
import sys

import msgpack
import numpy as np

SCHEMA_VERSION = 1
MAX_MESSAGE = 4 * 1024 * 1024  # bytes
MAX_NEIGHBOURS = 4096
MAX_OBSTACLES = 65536
MAX_OUTBOX = 16
MAX_INBOX = 4096
MAX_ID = 1_000_000
MAX_GENES = 13

FLAG_HIT, FLAG_DAMAGED, FLAG_AT_GOAL, FLAG_ACTIVE = 1, 2, 4, 8
_F8 = np.dtype("<f8")


class ProtocolError(ValueError):
    """An invalid message; ``str(err)`` is a short reason used as a counter key."""


def _unpack(data: bytes, kind: str) -> dict:
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise ProtocolError("not bytes")
    if len(data) > MAX_MESSAGE:
        raise ProtocolError("too large")
    try:
        obj = msgpack.unpackb(
            bytes(data), raw=False, strict_map_key=True,
            max_array_len=MAX_INBOX * 2, max_map_len=64, max_str_len=256,
            max_bin_len=MAX_MESSAGE, max_ext_len=0,
        )
    except Exception:  # msgpack raises many types on garbage; all mean the same here
        raise ProtocolError("malformed msgpack") from None
    if not isinstance(obj, dict):
        raise ProtocolError("not a map")
    v = obj.get("v")
    if type(v) is not int or v != SCHEMA_VERSION:  # True and 1.0 are not version 1
        raise ProtocolError("schema version")
    if obj.get("t") != kind:
        raise ProtocolError(f"not a {kind}")
    return obj


def _unpack_list(blob: bytes, key: str, limit: int) -> list:
    """A msgpack list of at most ``limit`` items (a binary tick message's radio tail)."""
    try:
        obj = msgpack.unpackb(
            blob, raw=False, strict_map_key=True, max_array_len=max(limit, 16),
            max_map_len=64, max_str_len=256, max_bin_len=MAX_MESSAGE, max_ext_len=0,
        )
    except Exception:  # msgpack raises many types on garbage; all mean the same here
        raise ProtocolError(f"malformed {key}") from None
    if not isinstance(obj, list) or len(obj) > limit:
        raise ProtocolError(f"bad {key}")
    return obj


def _int(obj: dict, key: str, lo: int = 0, hi: int = 2**62) -> int:
    v = obj.get(key)
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        raise ProtocolError(f"bad {key}")
    return v


def _num(obj: dict, key: str, lo: float = -math.inf, hi: float = math.inf) -> float:
    v = obj.get(key)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ProtocolError(f"bad {key}")
    v = float(v)
    if not (math.isfinite(v) and lo <= v <= hi):
        raise ProtocolError(f"bad {key}")
    return v


def _str(obj: dict, key: str, choices=None) -> str:
    v = obj.get(key)
    if not isinstance(v, str) or (choices is not None and v not in choices):
        raise ProtocolError(f"bad {key}")
    return v


def _bool(obj: dict, key: str) -> bool:
    v = obj.get(key)
    if not isinstance(v, bool):
        raise ProtocolError(f"bad {key}")
    return v


def f8(a) -> bytes:
    if type(a) is np.ndarray and a.dtype == _F8 and a.flags.c_contiguous:
        return a.tobytes()
    return np.ascontiguousarray(a, dtype="<f8").tobytes()


def i4(a) -> bytes:
    return np.ascontiguousarray(a, dtype="<i4").tobytes()


_ITEMSIZE = {"<f8": 8, "<i4": 4, "<i8": 8, "i1": 1, "u1": 1}
_LITTLE = sys.byteorder == "little"


def _finite(vals: list) -> bool:
    """The finiteness rule of every float field: the left-to-right sum is finite (NaN or
    inf anywhere, or magnitudes so absurd that they overflow, make it non-finite)."""
    return math.isfinite(sum(vals))


def _bin(obj: dict, key: str, itemsize: int, count: int | None, max_count: int) -> bytes:
    raw = obj.get(key)
    if type(raw) is not bytes:
        raise ProtocolError(f"bad {key}")
    n, rem = divmod(len(raw), itemsize)
    if rem or (count is not None and n != count):
        raise ProtocolError(f"bad {key} size")
    if n > max_count:
        raise ProtocolError(f"{key} too long")
    return raw


def _floats(obj: dict, key: str, count: int | None = None,
            max_count: int = MAX_OBSTACLES * 3) -> list[float]:
    """A float64 bin field as Python floats, checked for size, count and finiteness."""
    raw = _bin(obj, key, 8, count, max_count)
    if _LITTLE:
        vals = memoryview(raw).cast("d").tolist()
    else:
        vals = list(struct.unpack(f"<{len(raw) // 8}d", raw))
    if vals and not _finite(vals):
        raise ProtocolError(f"non-finite {key}")
    return vals


def _ints(obj: dict, key: str, itemsize: int, count: int | None = None,
          max_count: int = MAX_OBSTACLES * 3) -> list[int]:
    """An int32 (itemsize 4) or int8 (itemsize 1) bin field as Python ints."""
    raw = _bin(obj, key, itemsize, count, max_count)
    if itemsize == 1:
        return memoryview(raw).cast("b").tolist()
    if _LITTLE:
        return memoryview(raw).cast("i").tolist()
    return list(struct.unpack(f"<{len(raw) // 4}i", raw))


def _arr(obj: dict, key: str, dtype: str, count: int | None = None, finite: bool = True,
         max_count: int = MAX_OBSTACLES * 3) -> np.ndarray:
    """A read-only array from a bin field, checked for size, count and finiteness."""
    raw = _bin(obj, key, _ITEMSIZE[dtype], count, max_count)
    a = np.frombuffer(raw, dtype=dtype)
    if not _LITTLE:
        a = a.astype(a.dtype.newbyteorder("="))
    if finite and a.size and dtype == "<f8" and not _finite(a.tolist()):
        raise ProtocolError(f"non-finite {key}")
    return a


def f8_bytes(values) -> bytes:
    """Little-endian float64 bytes of an array or of a short list of floats."""
    if type(values) is list:
        return struct.pack(f"<{len(values)}d", *values)
    return f8(values)


# ------------------------------------------------------------------ radio messages
# kind -> {field: (type, lo, hi)}; "g" (genome values) is a bin of float64.
RADIO_KINDS = {
    "beacon": {"w": (float, -1e9, 1e9), "mu": (float, 0.0, 1.0), "mv": (bool,),
               "rv": (int, 0, 2**40)},
    "req": {"what": (str, ("or", "rr", "gr", "all"))},
    "rules": {"what": (str, ("or", "rr", "gr", "all")), "g": (bytes, MAX_GENES),
              "mu": (float, 0.0, 1.0), "w": (float, -1e9, 1e9), "rv": (int, 0, 2**40)},
    "warn": {"mu": (float, 0.0, 1.0)},
    "credit": {"amt": (float, 0.0, 1e6), "rv": (int, 0, 2**40)},
}


def check_radio(item, n_robots: int, sent: bool) -> dict:
    """Validate one radio message map; ``sent``: from an outbox (no 'from' needed)."""
    if not isinstance(item, dict):
        raise ProtocolError("radio not a map")
    kind = item.get("k")
    spec = RADIO_KINDS.get(kind) if isinstance(kind, str) else None
    if spec is None:
        raise ProtocolError("radio kind")
    to = item.get("to")
    if isinstance(to, bool) or not isinstance(to, int) or not -1 <= to < n_robots:
        raise ProtocolError("radio to")
    out = {"k": kind, "to": to}
    if not sent:
        out["from"] = _int(item, "from", 0, n_robots - 1)
    for name, rule in spec.items():
        typ = rule[0]
        if typ is float:
            out[name] = _num(item, name, rule[1], rule[2])
        elif typ is int:
            out[name] = _int(item, name, rule[1], rule[2])
        elif typ is bool:
            out[name] = _bool(item, name)
        elif typ is str:
            out[name] = _str(item, name, rule[1])
        else:
            a = _arr(item, name, "<f8", max_count=rule[1])
            out[name] = a
    return out


def _radio_list(obj: dict, key: str, n_robots: int, sent: bool, limit: int) -> list[dict]:
    items = obj.get(key, [])
    if not isinstance(items, list) or len(items) > limit:
        raise ProtocolError(f"bad {key}")
    return [check_radio(it, n_robots, sent) for it in items]


def _pack_radio(items: list[dict]) -> list[dict]:
    out = []
    for it in items:
        m = dict(it)
        if "g" in m:
            m["g"] = f8(m["g"])
        out.append(m)
    return out
