"""A read-only view of a running world over Zenoh: its info, its telemetry, its status.

The observer is a Zenoh client of the world's router. It asks the ``world/info``
queryable for the static world, subscribes to ``telemetry/world`` (published with
congestion control DROP, so a slow or stopped observer can never hold the run back)
and to ``world/status``, and publishes nothing: attaching, detaching or being killed
cannot disturb the run.
"""

from __future__ import annotations

import threading
import time

from agents.discovery import live_runs
from agents.protocol import keys
from agents.protocol.messages import STATES, ProtocolError, StatusMsg, decode_map
from observer.view import Frame, WorldInfo, frame_from_telemetry, info_from_header


class ObserverError(RuntimeError):
    """No world to observe (unreachable router, unknown run); one-line message."""


def discover_runs(session, timeout: float = 3.0) -> list[str]:
    """Run names that have a live world, from the worlds' liveliness tokens."""
    return live_runs(session, None, timeout)


class LiveFeed:
    """The latest frame of one run, updated from Zenoh callbacks (thread-safe)."""

    def __init__(self, session, run: str | None, timeout: float = 5.0):
        self.session = session
        if run is None:
            # A world that has just opened its router may not have declared its token
            # yet: ask again until ``timeout`` passes before saying there is none.
            deadline = time.monotonic() + timeout
            runs = discover_runs(session, min(1.0, timeout))
            while not runs and time.monotonic() < deadline:
                time.sleep(0.25)
                runs = discover_runs(session, min(1.0, max(0.1, deadline - time.monotonic())))
            if not runs:
                raise ObserverError(f"no running world found on this router within "
                                    f"{timeout:g} s (is it up?)")
            if len(runs) > 1:
                raise ObserverError(f"several runs are live ({', '.join(runs)}): "
                                    "pick one with --run")
            run = runs[0]
        self.run = keys.check_run(run)
        self.state = "waiting"  # until the world's info says (its state when it answered)
        self.info = self._query_info(timeout)
        self._lock = threading.Lock()
        self.frame: Frame | None = None
        self.invalid = 0  # telemetry or status messages we could not decode
        self.received = 0
        self.gone = False
        self._subs = [
            session.declare_subscriber(keys.telemetry(self.run, "world"), self._on_telemetry),
            session.declare_subscriber(keys.status(self.run), self._on_status),
            # The world's liveliness token: if the world dies, say so instead of waiting.
            session.liveliness().declare_subscriber(keys.alive(self.run, "world", 0),
                                                    self._on_world_alive),
        ]

    def _query_info(self, timeout: float) -> WorldInfo:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for reply in self.session.get(keys.info(self.run), timeout=min(2.0, timeout)):
                if reply.ok is None:
                    continue
                try:
                    head = decode_map(reply.ok.payload.to_bytes(), "info")
                    if isinstance(head.get("state"), str) and head["state"] in STATES:
                        self.state = head["state"]
                    return info_from_header(head)
                except (ProtocolError, KeyError, TypeError, ValueError) as exc:
                    raise ObserverError(f"the world of run {self.run!r} sent bad info ({exc})"
                                        ) from None
            time.sleep(0.1)  # the world may still be starting: poll within the deadline
        raise ObserverError(f"no world answers for run {self.run!r} within {timeout:.0f} s")

    # Zenoh callbacks: copy the bytes, decode, swap the frame; never call Zenoh here.
    def _on_telemetry(self, sample) -> None:
        data = sample.payload.to_bytes()
        try:
            frame = frame_from_telemetry(decode_map(data, "telemetry"))
        except (ProtocolError, KeyError, TypeError, ValueError):
            self.invalid += 1
            return
        with self._lock:
            self.frame = frame
            if not self.ended:  # a late telemetry sample never revives an ended run
                self.state = frame.state
            self.received += 1

    def _on_status(self, sample) -> None:
        try:
            s = StatusMsg.decode(sample.payload.to_bytes())
        except ProtocolError:
            self.invalid += 1
            return
        with self._lock:
            self.state = s.state

    def _on_world_alive(self, sample) -> None:
        import zenoh

        if sample.kind == zenoh.SampleKind.DELETE:
            with self._lock:
                if not self.ended:
                    self.state = "world gone"
                self.gone = True

    def latest(self) -> tuple[Frame | None, str]:
        with self._lock:
            return self.frame, self.state

    @property
    def ended(self) -> bool:
        return self.state in ("ended", "aborted", "world gone")

    def close(self) -> None:
        for s in self._subs:
            s.undeclare()
        self._subs = []
