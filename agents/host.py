"""Several robots in one OS process: one Zenoh session, one message per tick each way.

``daedalus agent --ids 0-99`` (``daedalus launch --per-process 100``) runs robots 0..99
here. Each robot is an :class:`agents.process.Agent` with everything of its own: its
join (on its own join key, with its checkpoint), its liveliness token, its mind, rules,
worthiness and mutation rate, its checkpoint file. What the robots share is the
transport: the session, the run-wide subscriptions (status, commands, the world's
liveliness), and the tick traffic, which the world sends as one bundle of the robots'
individually filtered perceptions and takes back as one bundle of their actions
(``agents.protocol.bundle``). Every robot answers its own perception with the code of a
robot alone in its process (``Agent.answer``), so its trajectory never depends on which
host runs it.

Killing the process kills its K robots (their tokens drop together); a restarted host
brings them back, each from its own checkpoint.
"""

from __future__ import annotations

import asyncio
import logging
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from agents.lifecycle import JoinProgress, TickGate, run_session, undeclare_all
from agents.mind import control
from agents.process import Agent
from agents.protocol import keys
from agents.protocol.bundle import decode_perceptions_columnar, encode_actions
from agents.protocol.messages import ProtocolError
from agents.protocol.transport import bridge, liveliness_bridge

log = logging.getLogger("daedalus.agent")
JOIN_THREADS = 32  # the most join queries one host has in flight
# A host's session lease (ms): the router drops a client it has heard nothing from for
# this long. A robot alone in its process keeps the two seconds of LEASE_MS; a host
# starting hundreds of robots on a machine whose cores the other hosts and the world's
# admissions share missed that at 10,000 robots (the router's log: "expired after 2000
# milliseconds"), and its joined robots were declared dead. The world's own detector
# (WorldOptions.death_after, the same 10 s) still bounds a hung host's death.
HOST_LEASE_MS = 10_000


def host_name(ids: list[int]) -> str:
    """The default name of the host of ``ids``: ``h<first>-<last>`` (a key chunk)."""
    return f"h{ids[0]}-{ids[-1]}"


class Host:
    """Robots ``ids`` of run ``run`` (None: the only world's) through router ``connect``.

    ``checkpoint_dir``: one file ``agent-<id>.ckpt`` per robot there."""

    def __init__(self, run: str | None, ids: list[int], connect: str, *,
                 name: str | None = None, noop: bool = False,
                 checkpoint_dir: str | None = None, zenoh_kwargs: dict | None = None,
                 join_timeout: float = 15.0, parent_pid: int | None = None,
                 tick_thread: str = "callback"):
        if not ids:
            raise ValueError("a host needs at least one robot id")
        self.ids = sorted(ids)
        self.name = keys.check_host(name or host_name(self.ids))
        self.run = None if run is None else keys.check_run(run)
        self.connect = connect
        self.zenoh_kwargs = zenoh_kwargs or {}
        self.lease_ms = HOST_LEASE_MS
        self.join_timeout = join_timeout
        self.parent_pid = parent_pid
        self.tick_thread = tick_thread
        ckpt = Path(checkpoint_dir) if checkpoint_dir else None
        self.robots = {k: Agent(run, k, connect, noop=noop, join_timeout=join_timeout,
                                checkpoint=str(ckpt / f"agent-{k}.ckpt") if ckpt else None,
                                tick_thread=tick_thread, host=self.name)
                       for k in self.ids}
        progress = JoinProgress()  # the world admitting any of them keeps all waiting
        for r in self.robots.values():
            r.join_progress = progress
        self.invalid: dict[str, int] = {}
        self.exit_reason = ""
        self._gate = TickGate()

    def run_sync(self) -> int:
        return asyncio.run(self.run_async())

    @property
    def label(self) -> str:
        return f"host {self.name}"

    async def run_async(self) -> int:
        return await run_session(self, self._serve, self._cleanup)

    def _cleanup(self) -> None:
        for r in self.robots.values():
            if r.run is None:
                r.run = self.run
            r._cleanup()

    async def _serve(self, session, loop, stop: asyncio.Event) -> int:
        import zenoh

        # Each robot's join query blocks a thread of the loop's executor: with the default
        # handful, the last robots of a host of 500 spent their join time in its queue
        # (9,248 of 10,000 joined in bench scale); a wider pool lets them ask together.
        loop.set_default_executor(ThreadPoolExecutor(max_workers=min(JOIN_THREADS,
                                                                     len(self.ids) + 4)))
        for r in self.robots.values():  # the run found by the lifecycle, if none was given
            r.run = self.run
        run, robots = self.run, list(self.robots.values())
        in_callback = all(r.tick_in_callback for r in robots)
        on_bundle = ((lambda sample: self._on_bundle(sample.payload.to_bytes()))
                     if in_callback else bridge(loop, lambda k, d: self._on_bundle(d)))
        stops = {k: asyncio.Event() for k in self.ids}
        decls = []
        for r in robots:  # before the bundle subscriber: answer() needs each robot's stop
            decls += r.declare_own(session, stops[r.id])
            r.send = self._send_one  # an answer outside a bundle (tick 0 before the join)
        self._pub = session.declare_publisher(keys.host_action(run, self.name),
                                              congestion_control=zenoh.CongestionControl.BLOCK)
        decls += [
            self._pub,
            session.declare_subscriber(keys.host_perception(run, self.name), on_bundle),
            session.declare_subscriber(keys.status(run), bridge(
                loop, lambda k, d: [r._on_status(d) for r in robots])),
            session.declare_subscriber(keys.all_commands(run), bridge(
                loop, lambda k, d: [r._on_command(d) for r in robots])),
            session.liveliness().declare_subscriber(keys.alive(run, "world", 0), liveliness_bridge(
                loop, lambda k, alive: [r._on_world(alive) for r in robots])),
        ]
        stoppers = {k: asyncio.ensure_future(e.wait()) for k, e in stops.items()}
        host_stop = asyncio.ensure_future(stop.wait())
        host_stop.add_done_callback(lambda _f: [e.set() for e in stops.values()])
        try:
            codes = await asyncio.gather(*(r.supervise(session, loop, stoppers[r.id])
                                           for r in robots))
            failed = [r for r, c in zip(robots, codes) if c == 2]
            if failed:
                self.exit_reason = f"robot {failed[0].id}: {failed[0].exit_reason}"
                return 2
            reasons = {r.exit_reason for r in robots}
            self.exit_reason = ", ".join(sorted(reasons))
            return max(codes)
        finally:
            host_stop.cancel()
            for f in stoppers.values():
                f.cancel()
            self._gate.close()  # no bundle in flight on the callback thread from here on
            undeclare_all(reversed(decls))

    def _on_bundle(self, data: bytes) -> None:
        """Every robot's answer to its perception in the world's bundle, sent back as one
        bundle (robots that do not answer, e.g. paused or not joined yet, are left out)."""
        with self._gate as open_:
            if open_:
                self._answer_bundle(data)

    def _answer_bundle(self, data: bytes) -> None:
        try:
            tick, cols = decode_perceptions_columnar(data, self.run, self.name)
        except ProtocolError as exc:
            self._count(f"bundle: {exc}")
            return
        plain, rest, cfg = [], [], None
        for row, k in enumerate(cols.ids.tolist()):
            r = self.robots.get(k)
            if r is None:
                self._count("perception of a robot this host does not run")
            elif r.plain_ready() and not cols.paused and (cfg is None or r.cfg == cfg):
                cfg = r.cfg  # stepped together only under one mind configuration
                plain.append((row, r))
            else:
                rest.append((row, r))
        actions = self._plain_actions(tick, cols, plain) if plain else []
        if rest:
            views = cols.views()
            for row, r in rest:
                out = r.answer_view(views[row])
                if out is not None and out.tick == tick:
                    actions.append(out)
        if actions:
            actions.sort(key=lambda a: a.id)
            self._pub.put(encode_actions(self.run, tick, self.name, actions))

    def _plain_actions(self, tick: int, cols, plain: list) -> list:
        """The robots on the plain path (no learner, a simulated body) stepped together:
        ``agents.mind.control`` over their padded perceptions, each with its own rules
        and spin (the same command as its own controller, bit for bit:
        tests/test_bundle_columns.py), then each robot's own bookkeeping."""
        rows = np.array([row for row, _ in plain], np.int64)
        robots = [r for _, r in plain]
        cfg = robots[0].cfg
        rules = np.array([r._genes for r in robots])
        spin = np.array([r._spin for r in robots], np.int64)
        commands = control(cfg, rules, spin, cols.padded(rows)).tolist()
        return [a for r, c in zip(robots, commands)
                if (a := r.take_plain(tick, c)) is not None]

    def _send_one(self, action) -> None:
        self._pub.put(encode_actions(self.run, action.tick, self.name, [action]))

    def _count(self, reason: str) -> None:
        self.invalid[reason] = self.invalid.get(reason, 0) + 1

    @property
    def ticks(self) -> int:
        return sum(r.ticks for r in self.robots.values())
