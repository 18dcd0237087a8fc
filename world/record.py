"""Run records: an append-only, crash-safe log of a run (schema in docs/record.md).

File layout: the 8-byte magic ``DAEDREC1``, then frames. A frame is
``u32 length | u32 crc32(payload) | payload`` (little-endian), the payload a msgpack
map with ``"t"`` (header, tick, event, end). The writer flushes to the OS at least
every ``flush_every`` seconds (default 1 s) and fsyncs on close, so a crash loses at
most the last second. The reader stops at the first torn frame (short length,
short payload or CRC mismatch) and reports it instead of failing.
"""

from __future__ import annotations

import os
import struct
import time
import zlib
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import msgpack
import numpy as np

MAGIC = b"DAEDREC1"
RECORD_VERSION = 1
_HEAD = struct.Struct("<II")
MAX_FRAME = 64 * 1024 * 1024


class RecordError(ValueError):
    """Not a daedalus record (wrong magic, unreadable)."""


class RecordWriter:
    """Append frames to ``path`` (created, or continued when ``append`` and it exists)."""

    def __init__(self, path: str | Path, flush_every: float = 1.0, append: bool = False):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        exists = self.path.exists() and self.path.stat().st_size >= len(MAGIC)
        if append and exists:
            good = _valid_length(self.path)
            self._f = open(self.path, "r+b")
            self._f.truncate(good)  # drop a torn tail before appending
            self._f.seek(good)
        else:
            self._f = open(self.path, "wb")
            self._f.write(MAGIC)
        self.flush_every = flush_every
        self._last_flush = time.monotonic()
        self.frames = 0

    def write(self, frame: dict) -> None:
        payload = msgpack.packb(frame, use_bin_type=True)
        self._f.write(_HEAD.pack(len(payload), zlib.crc32(payload)))
        self._f.write(payload)
        self.frames += 1
        now = time.monotonic()
        if now - self._last_flush >= self.flush_every:
            self._f.flush()
            self._last_flush = now

    def flush(self) -> None:
        self._f.flush()
        self._last_flush = time.monotonic()

    def size(self) -> int:
        """Bytes written so far (call after :meth:`flush` for bytes the OS holds)."""
        return self._f.tell()

    def close(self) -> None:
        if self._f.closed:
            return
        self._f.flush()
        try:
            os.fsync(self._f.fileno())
        except OSError:
            pass
        self._f.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _frames(path: Path) -> Iterator[tuple[int, dict | None]]:
    """Yield ``(end_offset, frame)``; a final ``(offset, None)`` marks a torn tail."""
    with open(path, "rb") as f:
        if f.read(len(MAGIC)) != MAGIC:
            raise RecordError(f"{path}: not a daedalus run record")
        offset = len(MAGIC)
        while True:
            head = f.read(_HEAD.size)
            if not head:
                return
            if len(head) < _HEAD.size:
                yield offset, None
                return
            length, crc = _HEAD.unpack(head)
            if length > MAX_FRAME:
                yield offset, None
                return
            payload = f.read(length)
            if len(payload) < length or zlib.crc32(payload) != crc:
                yield offset, None
                return
            try:
                frame = msgpack.unpackb(payload, raw=False)
            except Exception:  # a CRC-valid frame that is not msgpack: treat as torn
                yield offset, None
                return
            offset += _HEAD.size + length
            yield offset, frame


def _valid_length(path: Path) -> int:
    good = len(MAGIC)
    for end, frame in _frames(path):
        if frame is None:
            break
        good = end
    return good


@dataclass
class Record:
    """A record read back: header, tick frames in order, events, end frame, and
    whether the file ended in a torn frame."""

    header: dict
    ticks: list[dict] = field(default_factory=list)
    events: list[dict] = field(default_factory=list)
    end: dict | None = None
    torn: bool = False

    @property
    def n(self) -> int:
        return int(self.header["n"])

    @property
    def dim(self) -> int:
        return int(self.header["dim"])

    def positions(self) -> np.ndarray:
        """``(T, N, D)`` positions after each recorded tick."""
        return np.stack([arr(t["pos"], (self.n, self.dim)) for t in self.ticks]) if self.ticks \
            else np.zeros((0, self.n, self.dim))


def arr(raw: bytes, shape, dtype: str = "<f8") -> np.ndarray:
    return np.frombuffer(raw, dtype=dtype).reshape(shape)


def read(path: str | Path) -> Record:
    """Read a record up to its first torn frame."""
    path = Path(path)
    if path.is_dir():
        path = path / "record.dmr"
    if not path.is_file():
        raise RecordError(f"{path}: no such record")
    header = None
    rec = None
    for _, frame in _frames(path):
        if frame is None:
            if rec is not None:
                rec.torn = True
            break
        kind = frame.get("t")
        if kind == "header":
            header = frame
            rec = Record(header=header)
        elif rec is None:
            raise RecordError(f"{path}: record does not start with a header")
        elif kind == "tick":
            rec.ticks.append(frame)
        elif kind == "event":
            rec.events.append(frame)
        elif kind == "end":
            rec.end = frame
    if rec is None:
        raise RecordError(f"{path}: empty record (no header)")
    return rec
