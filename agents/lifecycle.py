"""The life of an agent process around its serving: signals, the launcher watch, the
session, finding the run, cleanup. Shared by one robot (``agents.process.Agent``) and a
host of several (``agents.host.Host``).

The owner has ``connect``, ``zenoh_kwargs``, ``lease_ms`` (its session's Zenoh lease:
how long the router waits for a sign of life before dropping it), ``run`` (None: the
only world's), ``join_timeout``, ``parent_pid``, ``exit_reason`` and ``label`` (for
logs); ``run`` is set on it once found, ``exit_reason`` on every exit but a served one.
"""

from __future__ import annotations

import asyncio
import logging
import os
import signal
import threading
from collections.abc import Awaitable, Callable

from agents.discovery import NoWorld, find_run, zenoh_error
from agents.protocol.transport import zenoh_config

log = logging.getLogger("daedalus.agent")


async def watch_parent(owner, stop: asyncio.Event) -> None:
    """Stop when the launcher that started us is gone (nothing is left running)."""
    while not stop.is_set():
        if os.getppid() != owner.parent_pid:
            log.warning("%s: launcher %d is gone; stopping", owner.label, owner.parent_pid)
            owner.exit_reason = "launcher gone"
            stop.set()
            return
        await asyncio.sleep(0.5)


async def run_session(owner, serve: Callable[..., Awaitable[int]],
                      cleanup: Callable[[], None]) -> int:
    """Open the owner's session, find its run if it has none, ``await serve(session,
    loop, stop)``; ``cleanup()`` then close the session. Exit 2 with one line in
    ``owner.exit_reason`` when the router is unreachable or no single world is there;
    0 when a signal stops it first."""
    import zenoh

    loop = asyncio.get_running_loop()
    stop = asyncio.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        try:
            loop.add_signal_handler(sig, stop.set)
        except (NotImplementedError, RuntimeError, ValueError):  # not the main thread
            pass
    watcher = asyncio.ensure_future(watch_parent(owner, stop)) if owner.parent_pid else None
    try:
        try:
            cfg = zenoh_config("client", connect=[owner.connect], lease_ms=owner.lease_ms,
                              **owner.zenoh_kwargs)
            session = await loop.run_in_executor(None, zenoh.open, cfg)
        except Exception as exc:  # ZError for unreachable routers, ValueError for a config
            why = "" if owner.zenoh_kwargs.get("user") else (
                " (no credentials given: a secured run refuses a login without them; "
                "pass --credentials DIR)")
            owner.exit_reason = f"cannot connect to {owner.connect}: {zenoh_error(exc)}{why}"
            return 2
        try:
            if owner.run is None:
                stopper = asyncio.ensure_future(stop.wait())
                try:
                    owner.run = await find_run(session, loop, owner.connect,
                                               owner.join_timeout, stopper)
                except NoWorld as exc:
                    owner.exit_reason = str(exc)
                    return 2
                finally:
                    stopper.cancel()
                if owner.run is None:
                    owner.exit_reason = "signal"
                    return 0
                log.info("%s: the only world on %s runs %r", owner.label, owner.connect,
                         owner.run)
            return await serve(session, loop, stop)
        finally:
            cleanup()
            await loop.run_in_executor(None, session.close)
    finally:
        if watcher is not None:
            watcher.cancel()


class TickGate:
    """Callback-thread ticks pass one at a time until :meth:`close`; then none.

    Publishers a tick puts on must not be undeclared while a put is in flight (the
    binding refuses: "Already borrowed", found by the operator abort test), so the loop
    closes the gate (waiting at most ``timeout`` s for the tick in flight: a BLOCK put is
    bounded by Zenoh's wait_before_close) before it undeclares anything.

    The gate also holds the fast lane of :func:`fast_callback`: ``fast[0]``, the parts of
    a compiled tick the callback may answer with under the gate's lock alone (None: every
    perception takes the full path), and ``count[0]``, the ticks it answered. Closing
    empties the lane under the lock, so no fast tick follows the close."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        # arm() must not wait for the tick lock: the loop arms under the agent's state
        # lock, which the full path takes inside this gate's lock
        self._arming = threading.Lock()
        self.closed = False
        self.fast: list = [None]
        self.count = [0]

    def __enter__(self) -> bool:
        """True if the tick may run."""
        self._lock.acquire()
        return not self.closed

    def __exit__(self, *exc) -> None:
        self._lock.release()

    def arm(self, parts) -> None:
        """Open the fast lane with ``parts`` (``NativeTick.parts``), or close it (None)."""
        with self._arming:
            self.fast[0] = None if self.closed else parts

    def close(self, timeout: float = 10.0) -> None:
        got = self._lock.acquire(timeout=timeout)
        with self._arming:
            self.closed = True
            self.fast[0] = None
        if got:
            self._lock.release()
        else:
            log.warning("a tick still in flight after %.0f s; undeclaring anyway", timeout)


def fast_callback(gate: TickGate, put, act, slow, max_size: int):
    """A perception subscriber's callback with the gate's fast lane.

    While ``gate.fast[0]`` holds a compiled tick's parts ``(call, block, out, unpack,
    at)``, a perception of at most ``max_size`` bytes is answered under the gate's lock
    alone: the compiled call, ``act`` (the body) with the command it wrote, ``put`` of
    its record. Anything else, and any perception the compiled tick does not answer
    (invalid, not for this robot: it returns a negative tick), goes to ``slow`` (the
    full path, which has the last word on validity). One Python frame per tick: with a
    hundred processes on two cores every tick runs with cold caches, and each frame and
    attribute of the full path costs many times its warm price (docs/distributed.md)."""
    lock, cell, count = gate._lock, gate.fast, gate.count

    def on_sample(sample) -> None:
        data = sample.payload.to_bytes()
        with lock:
            c = cell[0]
            if c is not None and len(data) <= max_size:
                if c[0](c[1], data, len(data)) >= 0:
                    out = c[2].tobytes()
                    act(c[3](out, c[4]))
                    put(out)
                    count[0] += 1
                    return
        slow(data)

    return on_sample


def say_leave(session, key: str, payload: bytes, label: str) -> None:
    """Stopped on purpose (a signal): tell the world (a leave join request ``payload``
    on ``key``), so it is not taken for a death. Bounded: a world that does not answer
    within a second is not waited for."""
    import zenoh

    try:
        for _ in session.get(key, payload=payload, timeout=1.0,
                             consolidation=zenoh.ConsolidationMode.NONE):
            break
    except Exception as exc:  # noqa: BLE001  (a closing session: nothing to tell)
        log.info("%s: could not say it leaves (%s)", label, exc)


def undeclare_all(items) -> None:
    """Undeclare every Zenoh entity, each even if another fails (logged, not raised:
    the process is closing its session next)."""
    for item in items:
        try:
            item.undeclare()
        except Exception as exc:  # noqa: BLE001 - one failure must not leak the rest
            log.warning("undeclare %r: %s", item, exc)


class JoinProgress:
    """What a host's robots learnt of their world while joining: when it last admitted
    one of them (monotonic s; 0: none yet), and whether any of them has seen it on the
    router. A hosted robot's first join is bounded from that admission, not from its own
    first ask, and by the seen world's bound once any of them saw it: a world admitting
    thousands of robots answers the last of them after a minute, and a router that busy
    answers some robots' liveliness queries too late."""

    def __init__(self) -> None:
        self.last = 0.0
        self.seen = False
