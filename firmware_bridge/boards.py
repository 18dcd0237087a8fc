"""Host-side clients of the Maxelbot's boards: :class:`MotorBoard` and :class:`ObstacleModule`.

Each call is one request/response exchange over a :class:`Link` (a transport, a
decoder and a sequence counter shared by every client on that transport, so replies
are never read by the wrong client). An exchange waits at most ``timeout`` s per
attempt and makes ``1 + retries`` attempts with fresh sequence numbers; a reply to any
attempt of the same request is accepted (every request is idempotent). If no reply
comes, :class:`BoardTimeout` is raised. Replies with other sequence numbers (late
replies to earlier, abandoned requests) are dropped and counted in ``Link.stats``.

The motor board's watchdog switches the motors off when no SetPower / Stop arrives for
its ``watchdog_ms`` (500 by default): a controller must call :meth:`MotorBoard.set_power`
at least every 0.5 s while it wants the robot to move.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import replace

import numpy as np

from firmware_bridge import protocol
from firmware_bridge.protocol import (
    Ack,
    Decoder,
    GetOdometry,
    IRReadings,
    Message,
    Odometry,
    Ping,
    Pong,
    ReadIR,
    SetPower,
    Stop,
)
from firmware_bridge.transport import Transport, TransportError, open_transport


class BoardError(RuntimeError):
    """A board refused a request (non-zero status)."""


class BoardTimeout(TimeoutError):
    """No valid reply after every attempt."""


class Link:
    """A transport plus the shared decoder and sequence counter (one per transport)."""

    def __init__(self, transport: Transport):
        self.transport = transport
        self.decoder = Decoder()
        self.stats: Counter = Counter()
        self._seq = 0

    @classmethod
    def of(cls, transport_or_link: Transport | Link) -> Link:
        """The link of a transport (created once, then shared) or the link itself."""
        if isinstance(transport_or_link, Link):
            return transport_or_link
        link = getattr(transport_or_link, "_bridge_link", None)
        if link is None:
            link = cls(transport_or_link)
            transport_or_link._bridge_link = link
        return link

    def _next_seq(self) -> int:
        self._seq = (self._seq + 1) & 0xFF
        return self._seq

    def request(self, msg: Message, board: str, timeout: float, retries: int) -> Message:
        """Send ``msg`` to ``board``; return its reply. Raises BoardTimeout."""
        want = protocol.REPLY[type(msg)]
        with self.transport.lock:
            sent: set[int] = set()
            for attempt in range(1 + max(0, retries)):
                if attempt:
                    self.stats["retries"] += 1
                seq = self._next_seq()
                sent.add(seq)
                self.transport.write(protocol.encode(replace(msg, seq=seq)), board)
                deadline = time.monotonic() + timeout
                while (left := deadline - time.monotonic()) > 0:
                    data = self.transport.read(protocol.MAX_FRAME, left, board)
                    for reply in self.decoder.feed(data):
                        if isinstance(reply, want) and reply.seq in sent:
                            self.stats["ok"] += 1
                            return reply
                        self.stats["stale"] += 1
                self.decoder.flush()  # a half-received reply will never complete now
            self.stats["timeouts"] += 1
        raise BoardTimeout(f"no {want.__name__} from the {board} board on "
                           f"{self.transport.url} after {1 + max(0, retries)} attempts "
                           f"of {timeout} s")


class _Client:
    board = "motor"

    def __init__(self, transport: Transport | Link, timeout: float = 0.1, retries: int = 2):
        self.link = Link.of(transport)
        self.timeout = timeout  # s per attempt
        self.retries = retries

    def _request(self, msg: Message) -> Message:
        return self.link.request(msg, self.board, self.timeout, self.retries)

    def ping(self) -> Pong:
        """Who is there (board id, watchdog in ms)."""
        return self._request(Ping())


class MotorBoard(_Client):
    """The motor-control board: forward power per wheel (% 0..100), stop, odometry."""

    board = "motor"

    def set_power(self, left: float, right: float) -> Ack:
        """Drive the wheels forward at ``left``, ``right`` % power (0..100, rounded).

        Raises ValueError outside 0..100 (the protocol has no reverse), BoardError if the
        board refuses. Also refreshes the board's watchdog.
        """
        lp, rp = _power(left), _power(right)
        ack = self._request(SetPower(lp, rp))
        if ack.status != 0:
            raise BoardError(f"motor board refused SetPower({lp}, {rp}): status {ack.status}")
        return ack

    def stop(self) -> Ack:
        """Both motors off."""
        return self._request(Stop())

    def odometry(self) -> Odometry:
        """Ticks, applied powers and (if ``pose_valid``) x_cm, y_cm, heading_rad."""
        return self._request(GetOdometry())


class ObstacleModule(_Client):
    """The OAM: four GP2D12 readings."""

    board = "oam"

    def read_ir(self) -> np.ndarray:
        """``(4,)`` int64 raw A/D readings S0 (right) .. S3 (left); 0 = nothing seen."""
        reply: IRReadings = self._request(ReadIR())
        return np.array(reply.raw, dtype=np.int64)


def _power(p: float) -> int:
    if not 0 <= p <= protocol.MAX_POWER:  # also rejects NaN
        raise ValueError(f"power {p!r} outside 0..{protocol.MAX_POWER} % (forward only)")
    return int(round(p))


def connect(url: str, timeout: float = 0.1, retries: int = 2):
    """Open ``url`` and return ``(transport, MotorBoard, ObstacleModule)`` sharing one link.

    Raises TransportError if the device cannot be opened; the boards are not contacted
    (call ``ping()`` to check them).
    """
    transport = open_transport(url)
    return (transport, MotorBoard(transport, timeout, retries),
            ObstacleModule(transport, timeout, retries))


__all__ = ["BoardError", "BoardTimeout", "Link", "MotorBoard", "ObstacleModule",
           "TransportError", "connect"]
