"""Links to the Maxelbot's boards, chosen by URL. Every read and write has a timeout.

- ``serial:/dev/ttyUSB0?baud=115200``: one serial bridge answering both boards (pyserial).
- ``pty:/dev/pts/5``: the same over a pseudo-terminal (the emulator); baud is irrelevant.
- ``i2c:/dev/i2c-1?motor=0x10&oam=0x20``: each board an I²C slave (smbus2, the ``hw``
  extra). The host writes a request frame to the board's address, then polls reads of
  :data:`~firmware_bridge.protocol.MAX_FRAME` bytes: a board with no reply ready answers
  with a byte that is not START (0x00); one with a reply sends the frame padded with
  0x00, which the transport trims to the length in the frame's header.

Optional query keys for serial/pty: ``write_timeout`` (s, default 0.5).
"""

from __future__ import annotations

import threading
import time
from abc import ABC, abstractmethod
from urllib.parse import parse_qs, urlsplit

from firmware_bridge.protocol import HEADER, MAX_FRAME, MAX_PAYLOAD, START

BOARDS = ("motor", "oam")


class TransportError(OSError):
    """The link failed (device missing, write timed out, bus error)."""


class Transport(ABC):
    """A byte link to the boards. ``board`` selects the device where that matters (I²C).

    ``lock`` serialises request/response exchanges of clients sharing the link.
    """

    url = ""

    def __init__(self) -> None:
        self.lock = threading.RLock()

    @abstractmethod
    def write(self, data: bytes, board: str = "motor") -> None:
        """Send ``data`` to ``board``; raises TransportError if it cannot within the timeout."""

    @abstractmethod
    def read(self, max_bytes: int, timeout: float, board: str = "motor") -> bytes:
        """Up to ``max_bytes`` bytes, returning as soon as some arrive; b"" after ``timeout`` s."""

    @abstractmethod
    def close(self) -> None:
        """Release the device. Safe to call more than once."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class SerialTransport(Transport):
    """A serial port or pty through pyserial (both boards behind one bridge)."""

    def __init__(self, path: str, baud: int = 115200, write_timeout: float = 0.5, url: str = ""):
        super().__init__()
        try:
            import serial
        except ImportError:
            raise TransportError("serial: and pty: ports need pyserial: pip install -e "
                                 "'.[hw]' in a checkout, or pip install "
                                 "'daedalus-swarm[hw]'") from None

        self.url = url or f"serial:{path}?baud={baud}"
        try:
            self._ser = serial.Serial(path, baudrate=baud, timeout=0.0,
                                      write_timeout=write_timeout, exclusive=True)
        except (serial.SerialException, OSError, ValueError) as exc:
            raise TransportError(f"cannot open {path}: {exc}") from exc
        self._error = serial.SerialException

    def write(self, data: bytes, board: str = "motor") -> None:
        try:
            # no flush(): tcdrain ignores write_timeout and could wait forever on a
            # stalled line; write() already returns once the kernel has the bytes
            self._ser.write(data)
        except (self._error, OSError) as exc:  # includes SerialTimeoutException
            raise TransportError(f"write to {self.url} failed: {exc}") from exc

    def read(self, max_bytes: int, timeout: float, board: str = "motor") -> bytes:
        try:
            self._ser.timeout = max(0.0, timeout)
            first = self._ser.read(1)  # blocks at most `timeout` s
            if not first:
                return b""
            self._ser.timeout = 0.0
            rest = self._ser.read(max(0, min(max_bytes - 1, self._ser.in_waiting)))
            return first + rest
        except (self._error, OSError) as exc:
            raise TransportError(f"read from {self.url} failed: {exc}") from exc

    def close(self) -> None:
        ser, self._ser = getattr(self, "_ser", None), None
        if ser is not None:
            ser.close()


class I2CTransport(Transport):
    """Each board an I²C slave on one bus (smbus2). See the module docstring."""

    POLL_S = 0.002  # between reads while a board prepares its reply

    def __init__(self, bus_path: str, addresses: dict[str, int], url: str = ""):
        super().__init__()
        try:
            import smbus2
        except ImportError:
            raise TransportError(
                "i2c: ports need smbus2: pip install -e '.[hw]' in a checkout, or pip "
                "install 'daedalus-swarm[hw]'") from None
        self.url = url or f"i2c:{bus_path}"
        self.addresses = dict(addresses)
        self._msg = smbus2.i2c_msg
        try:
            self._bus = smbus2.SMBus(bus_path)
        except (OSError, ValueError) as exc:
            raise TransportError(f"cannot open {bus_path}: {exc}") from exc

    def _addr(self, board: str) -> int:
        if board not in self.addresses:
            raise TransportError(f"no I2C address for board {board!r} in {self.url}")
        return self.addresses[board]

    def write(self, data: bytes, board: str = "motor") -> None:
        try:
            self._bus.i2c_rdwr(self._msg.write(self._addr(board), bytes(data)))
        except OSError as exc:
            raise TransportError(f"I2C write to {board} failed: {exc}") from exc

    def read(self, max_bytes: int, timeout: float, board: str = "motor") -> bytes:
        deadline = time.monotonic() + max(0.0, timeout)
        addr = self._addr(board)
        while True:
            msg = self._msg.read(addr, MAX_FRAME)
            try:
                self._bus.i2c_rdwr(msg)
            except OSError as exc:
                raise TransportError(f"I2C read from {board} failed: {exc}") from exc
            data = bytes(list(msg))  # an i2c_msg iterates over its bytes
            if data and data[0] == START and len(data) >= HEADER:
                n = HEADER + min(data[4], MAX_PAYLOAD) + 2
                return data[:min(n, max_bytes)]
            if time.monotonic() >= deadline:
                return b""
            time.sleep(self.POLL_S)

    def close(self) -> None:
        bus, self._bus = getattr(self, "_bus", None), None
        if bus is not None:
            bus.close()


def parse_url(url: str) -> tuple[str, str, dict[str, str]]:
    """``(scheme, path, query)`` of a transport URL; ValueError if malformed."""
    parts = urlsplit(url)
    if parts.scheme not in ("serial", "pty", "i2c") or not parts.path:
        raise ValueError(f"transport URL {url!r}: expected serial:/dev/..., pty:/dev/pts/N "
                         "or i2c:/dev/i2c-N?motor=0x10&oam=0x20")
    query = {k: v[-1] for k, v in parse_qs(parts.query, strict_parsing=False).items()}
    return parts.scheme, parts.path, query


def open_transport(url: str) -> Transport:
    """Open the link named by ``url`` (see the module docstring)."""
    scheme, path, q = parse_url(url)
    try:
        if scheme in ("serial", "pty"):
            return SerialTransport(path, baud=int(q.get("baud", 115200)),
                                   write_timeout=float(q.get("write_timeout", 0.5)), url=url)
        addresses = {b: int(q[b], 0) for b in BOARDS if b in q}
    except ValueError as exc:
        raise ValueError(f"transport URL {url!r}: {exc}") from None
    if not addresses:
        raise ValueError(f"transport URL {url!r}: give at least one of motor=, oam=")
    return I2CTransport(path, addresses, url=url)
