"""The byte protocol between the host and the Maxelbot's boards (version 1).

Two boards speak it: the motor-control MiniDRAGON ("motor") and the obstacle-avoidance
module ("oam"). On a serial link one bridge answers both; on I²C each board has its
own address. The host sends a request, the board answers with the reply type
(``request type | 0x80``) and the request's sequence number.

Frame (all multi-byte fields big-endian)::

    +--------+------+-----------------------------------------------------------+
    | offset | size | field                                                     |
    +========+======+===========================================================+
    | 0      | 1    | START = 0xA5                                              |
    | 1      | 1    | VERSION = 1                                               |
    | 2      | 1    | TYPE (table below)                                        |
    | 3      | 1    | SEQ 0..255, echoed by the reply                           |
    | 4      | 1    | LEN of the payload, 0..32 (fixed per type)                |
    | 5      | LEN  | payload                                                   |
    | 5+LEN  | 2    | CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF), big-endian |
    |        |      | over bytes 1 .. 4+LEN (VERSION through the payload)       |
    +--------+------+-----------------------------------------------------------+

Messages (payload as ``struct`` formats)::

    type  name          dir          payload
    0x01  SetPower      host->motor  B left, B right: % power 0..100, forward only
    0x02  Stop          host->motor  -
    0x03  GetOdometry   host->motor  -
    0x04  ReadIR        host->oam    -
    0x05  Ping          host->any    -
    0x81  Ack           motor->host  B status (0 = ok), B left, B right: applied % power
    0x83  Odometry      motor->host  B flags, B left, B right (applied % power),
                                     i left_ticks, i right_ticks, i x_mm, i y_mm,
                                     h heading (1e-4 rad, |h| <= 31416)
    0x84  IRReadings    oam->host    4 x H raw A/D S0 (right) .. S3 (left), 0..1023
    0x85  Pong          any->host    B board (1 motor, 2 oam, 3 both), H watchdog_ms

Odometry flags: bit 0 pose valid (the board integrates x, y, heading; else only the
ticks mean anything), bit 1 the motor watchdog has switched the motors off.

Decoding never raises for bad bytes: :class:`Decoder` hunts for START, waits for a
whole frame, checks the CRC, then version, type, length and value ranges, and counts
each rejection in ``Decoder.errors`` under ``bad_crc``, ``bad_length``,
``bad_version``, ``unknown_type``, ``out_of_range``, ``truncated`` (a partial frame
dropped by :meth:`Decoder.flush`) and ``garbage`` (bytes skipped looking for START).
After a bad CRC it drops only the START byte and rescans, so a valid frame hidden in
the rejected bytes is still found; an incomplete candidate (say, a corrupted LEN) is
dropped as ``truncated`` as soon as a complete valid frame follows it. Future versions
keep bytes 0..4 and the CRC trailer, so an old decoder rejects new frames as
``bad_version``, not as noise.
"""

from __future__ import annotations

import struct
from collections import Counter
from dataclasses import dataclass, field, fields

START = 0xA5
VERSION = 1
HEADER = 5
MAX_PAYLOAD = 32
MAX_FRAME = HEADER + MAX_PAYLOAD + 2
MAX_POWER = 100  # % power
ADC_MAX = 1023  # 10-bit A/D
HEADING_SCALE = 1e-4  # rad per heading count
HEADING_MAX = 31416  # pi / HEADING_SCALE, rounded up
FLAG_POSE_VALID = 0x01
FLAG_WATCHDOG = 0x02
BOARD_MOTOR, BOARD_OAM, BOARD_BOTH = 1, 2, 3


def _crc_table() -> list[int]:
    table = []
    for byte in range(256):
        crc = byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else (crc << 1)
        table.append(crc & 0xFFFF)
    return table


_TABLE = _crc_table()


def crc16(data: bytes, crc: int = 0xFFFF) -> int:
    """CRC-16/CCITT-FALSE (check value of ``b"123456789"`` is 0x29B1)."""
    for b in data:
        crc = ((crc << 8) & 0xFFFF) ^ _TABLE[((crc >> 8) ^ b) & 0xFF]
    return crc


# --- messages ------------------------------------------------------------------------
@dataclass(frozen=True)
class Message:
    """Base: ``TYPE``, payload ``FORMAT``, the board that serves it, and ``seq``."""

    TYPE = 0
    FORMAT = ""
    BOARD = "motor"

    def values(self) -> tuple:
        """The payload fields in wire order (every dataclass field but ``seq``)."""
        return tuple(getattr(self, f.name) for f in fields(self) if f.name != "seq")

    @classmethod
    def from_values(cls, values: tuple, seq: int) -> Message:
        return cls(*values, seq=seq)

    def problem(self) -> str | None:
        """Why the field values are out of range, or None."""
        return None


def _power_problem(*powers) -> str | None:
    for p in powers:
        if not isinstance(p, int) or not 0 <= p <= MAX_POWER:
            return f"power {p!r} outside 0..{MAX_POWER} %"
    return None


@dataclass(frozen=True)
class SetPower(Message):
    """Set the motors' forward power, % (0..100). Refreshes the board's watchdog."""

    TYPE, FORMAT = 0x01, ">BB"
    left: int = 0
    right: int = 0
    seq: int = 0

    def problem(self):
        return _power_problem(self.left, self.right)


@dataclass(frozen=True)
class Stop(Message):
    """Both motors off now. Refreshes the watchdog."""

    TYPE = 0x02
    seq: int = 0


@dataclass(frozen=True)
class GetOdometry(Message):
    """Ask the motor board for :class:`Odometry`."""

    TYPE = 0x03
    seq: int = 0


@dataclass(frozen=True)
class ReadIR(Message):
    """Ask the OAM for :class:`IRReadings`."""

    TYPE, BOARD = 0x04, "oam"
    seq: int = 0


@dataclass(frozen=True)
class Ping(Message):
    """Ask a board who it is (:class:`Pong`)."""

    TYPE = 0x05
    seq: int = 0


@dataclass(frozen=True)
class Ack(Message):
    """Reply to SetPower / Stop: status (0 = ok) and the powers now applied, %."""

    TYPE, FORMAT = 0x81, ">BBB"
    status: int = 0
    left: int = 0
    right: int = 0
    seq: int = 0

    def problem(self):
        return _power_problem(self.left, self.right)


@dataclass(frozen=True)
class Odometry(Message):
    """Wheel ticks since power-up, applied powers (%), and the pose if the board has one.

    x_mm, y_mm: mm; heading: 1e-4 rad counts (use :attr:`heading_rad`), x along the
    start heading, y to its left.
    """

    TYPE, FORMAT = 0x83, ">BBBiiiih"
    flags: int = 0
    left: int = 0
    right: int = 0
    left_ticks: int = 0
    right_ticks: int = 0
    x_mm: int = 0
    y_mm: int = 0
    heading: int = 0
    seq: int = 0

    def problem(self):
        if not -HEADING_MAX <= self.heading <= HEADING_MAX:
            return f"heading {self.heading} outside +-{HEADING_MAX}"
        return _power_problem(self.left, self.right)

    @property
    def pose_valid(self) -> bool:
        return bool(self.flags & FLAG_POSE_VALID)

    @property
    def watchdog_tripped(self) -> bool:
        return bool(self.flags & FLAG_WATCHDOG)

    @property
    def x_cm(self) -> float:
        return self.x_mm / 10.0

    @property
    def y_cm(self) -> float:
        return self.y_mm / 10.0

    @property
    def heading_rad(self) -> float:
        return self.heading * HEADING_SCALE


@dataclass(frozen=True)
class IRReadings(Message):
    """Four raw GP2D12 A/D readings, S0 (right) .. S3 (left), 0..1023 (0 = nothing)."""

    TYPE, FORMAT, BOARD = 0x84, ">HHHH", "oam"
    raw: tuple = (0, 0, 0, 0)
    seq: int = 0

    def values(self):
        return tuple(self.raw)

    @classmethod
    def from_values(cls, values, seq):
        return cls(tuple(values), seq=seq)

    def problem(self):
        if len(self.raw) != 4 or not all(isinstance(r, int) and 0 <= r <= ADC_MAX
                                         for r in self.raw):
            return f"raw readings {self.raw!r} not four ints 0..{ADC_MAX}"
        return None


@dataclass(frozen=True)
class Pong(Message):
    """Reply to Ping: which board (1 motor, 2 oam, 3 both) and its watchdog, ms."""

    TYPE, FORMAT = 0x85, ">BH"
    board: int = BOARD_BOTH
    watchdog_ms: int = 500
    seq: int = 0




MESSAGES = {m.TYPE: m for m in (SetPower, Stop, GetOdometry, ReadIR, Ping,
                                Ack, Odometry, IRReadings, Pong)}
REPLY = {SetPower: Ack, Stop: Ack, GetOdometry: Odometry, ReadIR: IRReadings, Ping: Pong}


# --- framing -------------------------------------------------------------------------
def build_frame(msg_type: int, seq: int, payload: bytes, version: int = VERSION) -> bytes:
    """A frame around ``payload`` with no checks on its content (tests build bad ones)."""
    if len(payload) > MAX_PAYLOAD:
        raise ValueError(f"payload of {len(payload)} bytes > {MAX_PAYLOAD}")
    body = bytes([version & 0xFF, msg_type & 0xFF, seq & 0xFF, len(payload)]) + payload
    return bytes([START]) + body + crc16(body).to_bytes(2, "big")


def encode(msg: Message, validate: bool = True) -> bytes:
    """The frame for ``msg``. Raises ValueError for out-of-range fields (a caller's bug)."""
    if validate and (why := msg.problem()):
        raise ValueError(f"{type(msg).__name__}: {why}")
    try:
        payload = struct.pack(msg.FORMAT, *msg.values())
    except struct.error as exc:
        raise ValueError(f"{type(msg).__name__}: {exc}") from None
    return build_frame(msg.TYPE, msg.seq, payload)


@dataclass
class Decoder:
    """Streaming decoder: ``feed(bytes) -> [messages]``; rejections counted in ``errors``."""

    errors: Counter = field(default_factory=Counter)
    frames: int = 0  # messages decoded
    _buf: bytearray = field(default_factory=bytearray, repr=False)

    def feed(self, data: bytes) -> list[Message]:
        """Add bytes; return every complete valid message in them, in order."""
        buf = self._buf
        buf += data
        out: list[Message] = []
        while buf:
            i = buf.find(START)
            if i != 0:  # skip to the next START (or drop everything)
                skipped = len(buf) if i < 0 else i
                self.errors["garbage"] += skipped
                del buf[:skipped]
                continue
            if len(buf) < HEADER:
                break
            length = buf[4]
            if length > MAX_PAYLOAD:  # reject now rather than wait for bytes never sent
                self.errors["bad_length"] += 1
                del buf[:1]
                continue
            n = HEADER + length + 2
            if len(buf) < n:
                if self._skip_to_hidden_frame():
                    continue
                break
            frame = bytes(buf[:n])
            if crc16(frame[1:n - 2]) != int.from_bytes(frame[n - 2:], "big"):
                self.errors["bad_crc"] += 1
                del buf[:1]  # a valid frame may start inside the rejected bytes
                continue
            del buf[:n]
            msg = self._parse(frame)
            if msg is not None:
                self.frames += 1
                out.append(msg)
        return out

    def _skip_to_hidden_frame(self) -> bool:
        """Drop an incomplete candidate if a complete valid frame starts after it.

        A corrupted LEN would otherwise hold back the frames behind it until LEN bytes
        arrive. Counted ``truncated``: that is what such a candidate usually is.
        """
        buf = self._buf
        j = buf.find(START, 1)
        while 0 < j <= len(buf) - HEADER - 2:
            n = HEADER + buf[j + 4] + 2
            if buf[j + 4] <= MAX_PAYLOAD and j + n <= len(buf) and crc16(
                    buf[j + 1:j + n - 2]) == int.from_bytes(buf[j + n - 2:j + n], "big"):
                self.errors["truncated"] += 1
                del buf[:j]
                return True
            j = buf.find(START, j + 1)
        return False

    def flush(self) -> None:
        """Drop a partial frame (the link went quiet mid-frame): counted ``truncated``."""
        if self._buf:
            self.errors["truncated"] += 1
            self._buf.clear()

    @property
    def pending(self) -> int:
        """Bytes buffered waiting for the rest of a frame."""
        return len(self._buf)

    def _parse(self, frame: bytes) -> Message | None:
        version, msg_type, seq, length = frame[1], frame[2], frame[3], frame[4]
        if version != VERSION:
            self.errors["bad_version"] += 1
            return None
        cls = MESSAGES.get(msg_type)
        if cls is None:
            self.errors["unknown_type"] += 1
            return None
        if length != struct.calcsize(cls.FORMAT):
            self.errors["bad_length"] += 1
            return None
        msg = cls.from_values(struct.unpack(cls.FORMAT, frame[HEADER:HEADER + length]), seq)
        if msg.problem():
            self.errors["out_of_range"] += 1
            return None
        return msg
