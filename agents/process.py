"""One robot as an independent asyncio OS process talking only through Zenoh.

The agent joins the world (a query on the join key: it gets its config, seed and
rules), declares its liveliness token, then answers every perception with an action:
the velocity command of ``agents.mind.mind_step`` (N = 1) and the outbox. It holds its
own rules, worthiness and mutation rate. It never sees another robot's keys.

- The world goes silent (no perception for the join reply's ``silence`` seconds, or its
  liveliness token disappears): the body stops and the agent waits, asking to join
  again from time to time (a restarted world takes it back).
- ``ended``/``aborted`` status, SIGINT or SIGTERM: the body stops, the session closes,
  the process exits 0 (clean). A refused join exits 1.
- No world on the run within ``join_timeout`` (or, without a run name, not exactly one
  world on the router): exit 2 with one line naming the runs the router has
  (``exit_reason``), so a wrong ``--run`` or endpoint never waits in silence.
- The tick (decode, mind, encode, put) runs on the perception subscriber's own Zenoh
  callback thread (``tick_thread="callback"``, the default), or on the asyncio loop
  (``"asyncio"``, and always for a body that is not ``thread_safe``, i.e. hardware).
- Several robots can share one process and one session (``agents.host``): each keeps
  this class's state, join, checkpoint and liveliness token; the host carries their
  tick traffic in one message each way (``answer`` gives a robot's action bytes).
- ``--noop``: answer with a zero command and no mind (the transport floor benchmark).
- ``--checkpoint FILE``: the agent's own state (rules, worthiness, mutation rate) is
  written atomically every 50 ticks and on exit, and offered to the world on rejoin.
"""

from __future__ import annotations

import asyncio
import logging
import os
import threading
import time
from pathlib import Path

import numpy as np

from agents import checkpoint_file, tick_native
from agents.agent_voices import RunVoices
from agents.body import Body, SimBody
from agents.discovery import live_runs
from agents.genome import LENNARD_JONES, NEWTONIAN
from agents.lifecycle import (
    JoinProgress,
    TickGate,
    fast_callback,
    run_session,
    say_leave,
    undeclare_all,
)
from agents.mind import MindConfig, MindState, initial_state, mind_step
from agents.mind_config import mind_config_of, perception_of
from agents.mind_one import control_lists, plane_ints, plane_reals
from agents.protocol import codec, keys
from agents.protocol.messages import (
    FLAG_ACTIVE,
    ActionMsg,
    JoinReply,
    JoinRequest,
    PerceptionMsg,
    PoseMsg,
    ProtocolError,
)
from agents.protocol.tick import ActionBuffer, PerceptionView, read_perception
from agents.protocol.transport import LEASE_MS, bridge, liveliness_bridge
from agents.radio import outbox_to_messages
from agents.snapshots import MindHistory
from agents.tick_native import NativeError, NativeTick
from agents.tick_profile import TickProfile

log = logging.getLogger("daedalus.agent")
CHECKPOINT_EVERY = 50
# A world that is there (its liveliness token is seen) but slow to answer the join, as
# when a hundred agents start at once on two cores, is given at least this long.
SEEN_JOIN_TIMEOUT = 60.0
TICK_THREADS = ("callback", "asyncio")
# auto: the compiled plain tick (agents.tick_native) is taken at the join, or built on a
# thread of its own if this machine has not built it yet (the ticks meanwhile run the
# same arithmetic in Python); compiled: built if need be before the join; python: never
TICK_KERNELS = ("auto", "compiled", "python")


class Agent(RunVoices):
    """Robot ``agent_id`` of run ``run`` (None: the only world's), connected to the
    router at ``connect``."""

    def __init__(self, run: str | None, agent_id: int, connect: str, *,
                 body: Body | None = None, noop: bool = False, checkpoint: str | None = None,
                 zenoh_kwargs: dict | None = None, join_timeout: float = 15.0,
                 parent_pid: int | None = None, tick_thread: str = "callback",
                 host: str | None = None, tick_kernel: str = "auto"):
        if tick_thread not in TICK_THREADS:
            raise ValueError(f"tick thread {tick_thread!r}: one of {', '.join(TICK_THREADS)}")
        if tick_kernel not in TICK_KERNELS:
            raise ValueError(f"tick kernel {tick_kernel!r}: one of {', '.join(TICK_KERNELS)}")
        self.tick_kernel = tick_kernel
        self._compiled_fn = None  # agents.tick_compiled's function, once loaded
        self._loading = False
        self._fast = None  # this robot's CompiledTick while on the plain path
        self.run = None if run is None else keys.check_run(run)
        self.host = None if host is None else keys.check_host(host)
        self.tick_thread = tick_thread
        # The tick may run on the perception subscriber's thread while the loop adopts a
        # join reply or writes the checkpoint: both sides hold this lock.
        self._lock = threading.Lock()
        self.gate = TickGate()  # the tick against the loop's undeclaring at the end
        self.id = agent_id
        self.connect = connect
        self.body = body or SimBody()
        self.noop = noop
        self.checkpoint = Path(checkpoint) if checkpoint else None
        self.zenoh_kwargs = zenoh_kwargs or {}
        self.lease_ms = LEASE_MS
        self.join_timeout = join_timeout
        self.cfg: MindConfig | None = None
        self.state: MindState | None = None
        # The last perception that arrived before the join reply was adopted: the world
        # may publish the first tick between admitting the agent and the reply's arrival.
        self._early: bytes | None = None
        self._early_view: PerceptionView | None = None  # the same, from a host's bundle
        self.dim = 2
        self.silence = 3.0
        self.invalid: dict[str, int] = {}
        self.ticks = 0
        self.compiled_ticks = 0  # of them answered by the compiled tick
        self.exit_reason = ""
        self.parent_pid = parent_pid
        self.world = 0  # the incarnation of the world this robot joined (0: none yet)
        self.history = MindHistory()  # minds a resumed world may take this robot back to
        self.rolled_back: list[tuple[int, int]] = []  # (from tick, to tick) per resume
        self._world_gone, self._restarted_by = False, None  # by: the world that said so
        self._last_tick = -1  # the newest perception tick answered
        self.profile = TickProfile.from_env(agent_id)  # opt-in (benchmarks)
        # A host's robots share one JoinProgress: while the world admits any of them, it
        # is alive and busy, and none of them gives up its first join
        self.join_progress: JoinProgress | None = None

    # ------------------------------------------------------------------ run
    def run_sync(self) -> int:
        return asyncio.run(self.run_async())

    @property
    def label(self) -> str:
        return f"agent {self.id}"

    async def run_async(self) -> int:
        return await run_session(self, self._serve, self._cleanup)

    def _cleanup(self) -> None:
        fast = self.gate.count[0]
        log.info("agent %d: %d ticks answered, %d of them by the compiled tick", self.id,
                 self.ticks + fast, self.compiled_ticks + fast)
        self.body.stop()
        if self.profile is not None:
            self.profile.write()
        with self._lock:
            self._write_checkpoint()

    @property
    def tick_in_callback(self) -> bool:
        """Whether the tick runs on the Zenoh callback thread: asked for, and the body
        may be driven from a thread other than the loop's (else the asyncio fallback)."""
        return self.tick_thread == "callback" and self.body.thread_safe

    async def _serve(self, session, loop, stop: asyncio.Event) -> int:
        """Declare everything, join, then react to messages until told to stop.

        The perception is answered on the subscriber's own thread (``tick_in_callback``:
        decode, mind, encode, put; zenoh-python runs each subscriber's callbacks on one
        Python thread of its own, docs/distributed.md) or handed to the loop
        (``bridge``); joins, liveliness, status, commands and checkpoints are the loop's.
        """
        import zenoh

        own = self.declare_own(session, stop)  # first: answer() needs the stop event
        if self.tick_kernel == "compiled" and not self.noop:
            await loop.run_in_executor(None, self._load_compiled)
        shared = [
            session.declare_subscriber(keys.status(self.run),
                                       bridge(loop, lambda k, d: self._on_status(d))),
            session.declare_subscriber(keys.all_commands(self.run),
                                       bridge(loop, lambda k, d: self._on_command(d))),
            session.liveliness().declare_subscriber(
                keys.alive(self.run, "world", 0),
                liveliness_bridge(loop, lambda k, alive: self._on_world(alive))),
        ]
        pub = session.declare_publisher(keys.action(self.run, self.id),
                                        congestion_control=zenoh.CongestionControl.BLOCK)
        self._pub = pub
        if self.tick_in_callback and self.profile is not None:
            on_sample = self.profile.callback(self.gate, self.answer_msg, self.send)
        elif self.tick_in_callback:
            on_sample = fast_callback(self.gate, pub.put, self.body.act, self._on_perception,
                                      codec.MAX_MESSAGE)
        else:
            on_sample = bridge(loop, lambda k, d: self._on_perception(d))
        perception = session.declare_subscriber(keys.perception(self.run, self.id), on_sample)
        stopper = asyncio.ensure_future(stop.wait())
        stopper.add_done_callback(lambda _f: self.gate.arm(None))  # stopped: no fast tick
        try:
            return await self.supervise(session, loop, stopper)
        finally:
            stopper.cancel()
            self.gate.close()  # no tick in flight on the callback thread from here on
            undeclare_all((perception, *shared, pub, *own))

    def declare_own(self, session, stop: asyncio.Event) -> list:
        """What is this robot's alone whoever carries its tick traffic: the pose
        publisher and the liveliness token. Returns them for undeclaring."""
        import zenoh

        self._stop = stop
        self._code = 0
        self._last_seen = time.monotonic()
        self._world_gone = False
        self._pose_pub = session.declare_publisher(
            keys.pose(self.run, self.id), congestion_control=zenoh.CongestionControl.BLOCK)
        token = session.liveliness().declare_token(keys.alive(self.run, "agent", self.id))
        return [self._pose_pub, token]

    async def supervise(self, session, loop, stopper) -> int:
        """Join, then rejoin whenever the world goes silent, until ``stopper``; the exit
        code."""
        stop = self._stop
        code = await self._join(session, loop, stopper, bounded=True)
        if code is not None:
            return code
        self._last_seen = time.monotonic()
        fast_seen = self.gate.count[0]
        while not stop.is_set():
            await asyncio.wait({stopper}, timeout=max(self.silence / 4, 0.05))
            if stop.is_set():
                break
            if self.gate.count[0] != fast_seen:  # the fast lane answered since: heard
                fast_seen = self.gate.count[0]
                self._last_seen = time.monotonic()
            gone = self._world_gone
            if time.monotonic() - self._last_seen >= self.silence or gone:
                self.body.stop()
                if gone == "restarted":
                    log.warning("agent %d: a new world runs %s (restarted); body stopped, "
                                "rejoining", self.id, self.run)
                else:
                    log.warning("agent %d: world silent for %.1f s; body stopped, rejoining",
                                self.id, time.monotonic() - self._last_seen)
                self._world_gone = False
                code = await self._join(session, loop, stopper, bounded=False)
                if code is not None:
                    return code
                self._last_seen = time.monotonic()
        if not self.exit_reason:
            self.exit_reason = "signal"
            req = JoinRequest(self.run, self.id, self.body.kind, os.getpid(), leave=True)
            await loop.run_in_executor(None, say_leave, session, keys.join(self.run, self.id),
                                       req.encode(), self.label)
        return self._code

    def _finish(self, code: int, reason: str) -> None:
        self.body.stop()
        self._code = code
        self.exit_reason = reason
        self._stop.set()
        self.gate.arm(None)

    def _on_world(self, alive: bool) -> None:
        if not alive and self.state is not None:
            self.body.stop()
            self._world_gone = True
            log.warning("agent %d: the world left; body stopped", self.id)

    # ------------------------------------------------------------------ join
    async def _join(self, session, loop, stopper, bounded: bool) -> int | None:
        """Ask to join until accepted; None when joined, else an exit code.

        ``bounded`` (the first join): give up with exit 2 after ``join_timeout`` s if the
        run's world is not seen, after at least SEEN_JOIN_TIMEOUT s if it is. A rejoin
        after silence waits for a restarted world as long as it takes."""
        req = JoinRequest(self.run, self.id, self.body.kind, os.getpid(), self._checkpoint_state(),
                          host=self.host)
        payload = req.encode()
        t0, seen = time.monotonic(), False
        while not stopper.done():
            replies = await loop.run_in_executor(None, self._query_join, session, payload)
            for data in replies:
                try:
                    reply = JoinReply.decode(data)
                except ProtocolError as exc:
                    self._count(f"join reply: {exc}")
                    log.warning("agent %d: ignoring an invalid join reply (%s)", self.id, exc)
                    continue
                if not reply.accepted:
                    log.error("agent %d: join refused: %s", self.id, reply.reason)
                    self.exit_reason = f"refused: {reply.reason}"
                    return 1
                with self._lock:
                    self._adopt(reply)
                    early, self._early = self._early, None
                    early_view, self._early_view = self._early_view, None
                log.info("agent %d: joined run %s at tick %d", self.id, self.run, reply.tick)
                if self.join_progress is not None:
                    self.join_progress.last = time.monotonic()
                    self.join_progress.seen = True
                if early is not None:  # a stale tick's answer is only counted late
                    self._on_perception(early)
                if early_view is not None:
                    out = self.answer_view(early_view)
                    if out is not None:
                        self.send(out)
                return None
            if bounded:
                shared = self.join_progress
                seen = seen or (shared is not None and shared.seen) or bool(
                    await loop.run_in_executor(None, live_runs, session, self.run, 1.0))
                if shared is not None and seen:
                    shared.seen = True  # a router busy with thousands of joins answers
                    # a liveliness query late: one robot of the host seeing it is enough
                limit = max(self.join_timeout, SEEN_JOIN_TIMEOUT) if seen else self.join_timeout
                since = t0 if shared is None else max(t0, shared.last)
                if time.monotonic() - since >= limit:
                    self.exit_reason = await loop.run_in_executor(
                        None, self._no_world, session, seen, limit)
                    return 2
            await asyncio.wait({stopper}, timeout=0.5)
        self.exit_reason = "signal"
        return 0

    def _no_world(self, session, seen: bool, waited: float) -> str:
        """Why the first join failed, naming the runs this router has."""
        if seen:
            return (f"the world of run {self.run!r} on {self.connect} did not answer the "
                    f"join within {waited:g} s")
        others = ", ".join(repr(r) for r in live_runs(session)) or "none"
        return (f"no world of run {self.run!r} on {self.connect} within {waited:g} s "
                f"(worlds there: {others})")

    def _query_join(self, session, payload: bytes) -> list[bytes]:
        import zenoh

        # No consolidation: a consolidating get holds replies until the query's final
        # message, and drops them if that is late; the first answer is all we need.
        replies = session.get(keys.join(self.run, self.id), payload=payload, timeout=2.0,
                              consolidation=zenoh.ConsolidationMode.NONE)
        for reply in replies:
            if reply.ok is not None:
                return [reply.ok.payload.to_bytes()]
        return []

    def _adopt(self, reply: JoinReply) -> None:
        self.cfg = mind_config_of(reply.mind)
        self.dim = reply.dim
        self.silence = reply.silence_timeout
        kept = (self.state if self.state is not None
                and self.state.rules.size == reply.rules.size else None)
        restarted = bool(self.world) and reply.world != self.world
        self.world = reply.world
        if self._world_gone == "restarted" and self._restarted_by == reply.world:
            self._world_gone = False  # its status, heard while this join was on its way
        if kept is not None and self.cfg.learner is not None:
            # A rejoin: the mind keeps what it learned, except from ticks a world
            # resumed from its checkpoint has forgotten (agents.snapshots).
            if restarted:
                self._go_back(reply.tick)
            self._cache_plain()
            return
        self.history.clear()
        self.state = initial_state(np.array([self.id]), reply.seed, reply.rules[None, :],
                                   np.array([reply.spin], np.int8), reply.mutation_rate,
                                   reply.worthiness)
        self.state.rules_version[:] = reply.rules_version
        if self.cfg.learner is not None:
            # lazy: the learner (about 25 ms) loads only when a world names one
            from agents.learner_registry import init_learner

            self.state = init_learner(self.state, self.cfg)
        self._cache_plain()

    def _go_back(self, tick: int) -> None:
        """Take back the mind of before perception ``tick`` (a resumed world's tick)."""
        back = self.history.before(tick)
        if back is not None:
            self.rolled_back.append((self._last_tick, tick))
            self.state = back
            log.info("agent %d: the world resumed at tick %d; mind taken back from tick %d",
                     self.id, tick, self._last_tick)
        elif self._last_tick >= tick:
            log.warning("agent %d: the world resumed at tick %d but this mind is of tick %d "
                        "and none older is kept; the run goes on with it", self.id, tick,
                        self._last_tick)
        self.history.clear()
        self._last_tick = tick - 1

    def _cache_plain(self) -> None:
        """What the plain tick path needs, fixed while no learner changes the rules."""
        st = self.state
        self._plain = (self.cfg.learner is None and not self.body.external_pose
                       and type(self.body).sense is Body.sense)
        self._genes = st.rules[0].tolist()
        self._spin = int(st.spin[0])
        self._report = (float(st.worthiness[0]), float(st.mutation_rate[0]),
                        int(st.rules_version[0]))
        # the own-key answer of the plain path: its record built once, a tick writes
        # its number and command into it
        self._wire = ActionBuffer(self.run, self.id, self.dim, *self._report)
        self._fast = None
        self.gate.arm(None)
        if not self._compiled_wanted():
            return
        if self._compiled_fn is None:
            try:  # a millisecond when the library is built (tick_native)
                self._compiled_fn = tick_native.load(build_missing=False)
            except NativeError:
                if not self._loading:  # built on a thread of its own, then taken
                    self._loading = True
                    threading.Thread(target=self._load_compiled, name="tick-build",
                                     daemon=True).start()
                return
        self._fast = self._compiled_tick()
        self._arm_fast()

    def _arm_fast(self) -> None:
        """Give the callback's fast lane this robot's compiled tick when nothing else
        must see its ticks (no checkpoint to write, no profile, a simulated body, the
        tick on the callback thread, not stopping); else close the lane."""
        fast, stop = self._fast, getattr(self, "_stop", None)
        ok = (fast is not None and self.checkpoint is None and self.profile is None
              and type(self.body) is SimBody and self.tick_in_callback
              and not (stop is not None and stop.is_set()))
        self.gate.arm(fast.parts if ok else None)

    def _compiled_wanted(self) -> bool:
        """The compiled tick can answer this robot: the plain path of a plane robot under
        a built-in law, alone in its process, and not turned off."""
        return (self._plain and not self.noop and self.dim == 2 and self.tick_kernel != "python"
                and self.host is None  # a host steps its robots' controllers together
                and self.cfg.law in (LENNARD_JONES, NEWTONIAN))

    def _compiled_tick(self) -> NativeTick:
        """This robot's compiled tick for its current rules."""
        return NativeTick(self._compiled_fn, self.run, self.id, plane_ints(self.cfg),
                          plane_reals(self.cfg), self._genes, self._spin, *self._report)

    def _load_compiled(self) -> None:
        """Build (if missing) and load the compiled tick; the robot takes it at once if it
        is on the plain path. A failure leaves the Python path, said once."""
        try:
            fn = tick_native.load()
        except (NativeError, OSError) as exc:
            log.warning("agent %d: compiled tick not available (%s); ticking in Python",
                        self.id, exc)
            return
        with self._lock:
            self._compiled_fn = fn
            if self.state is not None and self._compiled_wanted():
                self._fast = self._compiled_tick()
                self._arm_fast()

    # ------------------------------------------------------------------ tick
    def _on_perception(self, data: bytes) -> None:
        with self.gate as open_:
            if not open_:
                return
            out = self.answer_msg(data)
            if out is not None:
                self.send(out)

    def send(self, action: ActionMsg | bytes) -> None:
        """Publish this robot's action (a message, or the plain path's record) on its own
        key (a host replaces this: its robots' actions travel in its bundle)."""
        self._pub.put(action if type(action) is bytes else action.encode())


    def answer_msg(self, data: bytes) -> ActionMsg | bytes | None:
        """The action answering perception ``data`` (on the plain path its encoded
        record, ``agents.protocol.tick.ActionBuffer``), or None (invalid, paused, not
        joined yet: then kept and answered once the join reply is adopted). Safe on any
        one thread at a time beside the loop."""
        if self._stop.is_set():
            return None
        with self._lock:
            if self.state is None:
                self._early = data
                return None
            fast = self._fast
            if fast is not None:  # the plain tick compiled: the same bytes out, or None
                got = fast(data)
                if got is not None:
                    out, tick, command = got
                    self._last_seen = time.monotonic()
                    self.body.act(command)
                    self.compiled_ticks += 1
                    self._ticked(tick)
                    return out
            try:
                v = read_perception(data, self.run, self.id)
            except ProtocolError as exc:
                self._count(str(exc))
                return None
            return self._answer(v, wire=True)

    def answer_view(self, v: PerceptionView) -> ActionMsg | None:
        """:meth:`answer_msg` for a perception already validated (a host's columnar
        bundle, ``agents.protocol.bundle``)."""
        if self._stop.is_set():
            return None
        with self._lock:
            if self.state is None:
                self._early_view = v
                return None
            return self._answer(v)

    def plain_ready(self) -> bool:
        """Joined, running, on the plain path (no learner, a simulated body): a host may
        step this robot's controller together with others' (:meth:`take_plain`)."""
        return (self.state is not None and not self.noop and self._plain
                and not self._stop.is_set())

    def take_plain(self, tick: int, command: list) -> ActionMsg | None:
        """The action of the plain path for ``command`` (its controller's output for
        tick ``tick``, computed by a host beside others'): what :meth:`answer_view`
        returns on that path, the same bookkeeping included."""
        with self._lock:
            if self.state is None or self._stop.is_set():
                return None
            self._last_seen = time.monotonic()
            self.body.act(command)
            self._ticked(tick)
            return ActionMsg(self.run, tick, self.id, command, worthiness=self._report[0],
                             mutation_rate=self._report[1], rules_version=self._report[2])

    def _answer(self, v: PerceptionView, wire: bool = False) -> ActionMsg | bytes | None:
        """The action for the validated perception ``v`` (under the lock); ``wire``: on
        the plain path, as its encoded record."""
        self._last_seen = time.monotonic()
        if self.noop:
            return ActionMsg(self.run, v.tick, self.id, [0.0] * v.dim)
        if v.paused:
            self.body.stop()
            return None
        out = self._plain_tick(v, wire) if self._plain else self._full_tick(v)
        self._ticked(v.tick)
        return out

    def _ticked(self, tick: int) -> None:
        """One more tick answered; the checkpoint every CHECKPOINT_EVERY of them."""
        self.ticks += 1
        if self.ticks % CHECKPOINT_EVERY == 0:
            self._write_checkpoint(tick)

    def _plain_tick(self, v: PerceptionView, wire: bool) -> ActionMsg | bytes:
        """No learner and a body that adds no sensing: the controller straight from the
        validated message, in Python floats (``mind.control`` for N = 1 does the same
        arithmetic: ``agents.mind_one``)."""
        command = control_lists(self.cfg, self._genes, self._spin, v.vel, v.goal, v.robot_rel,
                                v.robot_id, v.robot_spin, v.obstacle_rel, v.obstacle_radius,
                                bool(v.flags & FLAG_ACTIVE))
        self.body.act(command)
        if wire:
            return self._wire.encode(v.tick, command)
        return ActionMsg(self.run, v.tick, self.id, command, worthiness=self._report[0],
                         mutation_rate=self._report[1], rules_version=self._report[2])

    def _full_tick(self, v: PerceptionView) -> ActionMsg:
        if self.cfg.learner is not None:
            self.history.keep(v.tick, self.state)
        self._last_tick = v.tick
        p = self.body.sense(perception_of(PerceptionMsg.of_view(v)))
        self.state, command, outbox = mind_step(self.state, p, v.inbox or None, v.tick, self.cfg)
        self.body.act(command[0])
        st = self.state
        out = ActionMsg(
            self.run, v.tick, self.id, command[0], outbox=outbox_to_messages(outbox),
            worthiness=float(st.worthiness[0]), mutation_rate=float(st.mutation_rate[0]),
            rules_version=int(st.rules_version[0]),
            stuck=_stuck(st.learner),
        )
        measured = self.body.pose()
        if measured is not None:
            self._pose_pub.put(PoseMsg(self.run, v.tick, self.id, measured[0],
                                       measured[1]).encode())
        return out

    def _count(self, reason: str) -> None:
        self.invalid[reason] = self.invalid.get(reason, 0) + 1

    # ------------------------------------------------------------------ checkpoint
    def _checkpoint_state(self) -> dict | None:
        if self.checkpoint is None:
            return None
        return checkpoint_file.read(self.checkpoint, self.label)

    def _write_checkpoint(self, tick: int = 0) -> None:
        if self.checkpoint is None or self.state is None:
            return
        checkpoint_file.write(self.checkpoint, self.label, self.run, self.id, tick, self.state)


def _stuck(learner) -> bool:
    """The robot's stuck flag, if its learner keeps one (DAEDALUS's ``stuck`` array, or
    a user learner's ``"stuck"`` entry)."""
    flag = learner.get("stuck") if isinstance(learner, dict) else getattr(learner, "stuck", None)
    return False if flag is None else bool(flag[0])
