"""The world process: physics and radio for a distributed run, over Zenoh.

It owns the ground truth (the batch engine with B = 1), admits agents through the join
queryable, and runs lockstep ticks: publish every joined agent its perception (range
AND line of sight through ``world.medium``) and its inbox, wait until every live agent
answered or the per-tick deadline passed, integrate (a missing answer coasts), route
the outboxes through the medium, record the tick. Robots never see each other's keys.

Real-time mode (``rate``) ticks at a fixed rate whatever the stragglers do. Agent death
is noticed through liveliness (SIGKILL within milliseconds, a hung process after the
lease); the body stays as an inert robot others still sense, and a process with that
id may rejoin and take it back.
"""

from __future__ import annotations

import asyncio
import logging
import secrets
import signal
import time
from collections import deque
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from agents.mind_config import mind_config_map
from agents.perception import Perception
from agents.protocol import keys
from agents.protocol.messages import (
    FLAG_ACTIVE,
    FLAG_AT_GOAL,
    FLAG_DAMAGED,
    FLAG_HIT,
    CommandMsg,
    ProtocolError,
    StatusMsg,
    encode_map,
)
from agents.protocol.transport import (
    Coalescer,
    bridge,
    liveliness_bridge,
    size_router_runtime,
    zenoh_config,
)
from world import medium
from world.engine import BatchEngine
from world.intake import ActionTable
from world.membership import Membership
from world.options import WorldOptions, WorldStats
from world.output import WorldOutput
from world.perceive import perceive
from world.record import RecordWriter
from world.traffic import MAX_MISSED, TickTraffic
from world.warm import (
    await_kernels,
    kernels_cached,
    settle_kernels,
    start_warm,
    take_compiled_medium,
)

log = logging.getLogger("daedalus.world")
WAIT_SAY_S = 5.0  # seconds between two 'waiting for agents' lines


class World(Membership, TickTraffic, WorldOutput):
    def __init__(self, opts: WorldOptions):
        self.o = opts
        sc = opts.scenario
        self.run = keys.check_run(opts.run)
        self.engine = BatchEngine(sc, [opts.seed], opts.rules[None] if opts.rules.ndim == 2
                                  else opts.rules, mode="reference", learner=None)
        self.N, self.D = self.engine.N, self.engine.D
        # numpy visibility and connectivity (equal bit for bit) until the compiled ones are
        # ready (world.warm.take_compiled_medium): a cold numba cache costs no wait
        # (a filled cache needs no child: the first tick loads the kernels, in a second)
        self._cached = opts.bare or kernels_cached() is True
        self.engine.compiled_medium = self._cached or not self.engine.numpy_medium_fits()
        self._kernels = None  # the task waiting for the kernels' compile (world.warm)
        self.rules = np.array(opts.rules if opts.rules.ndim == 2
                              else np.broadcast_to(opts.rules, (self.N, opts.rules.size)))
        self.mutation_rates = (np.zeros(self.N) if opts.mutation_rates is None
                               else np.asarray(opts.mutation_rates, np.float64))
        self.worthiness = np.full(self.N, 1000.0)
        self.rules_version = np.zeros(self.N, np.int64)
        self.stuck = np.zeros(self.N, bool)
        self.alive = np.zeros(self.N, bool)  # liveliness token present
        self.joined = np.zeros(self.N, bool)  # admitted and answering
        self.ever_joined = np.zeros(self.N, bool)
        self.pid = np.zeros(self.N, np.int64)
        self.external = np.zeros(self.N, bool)  # hardware bodies: pose from reports
        self.ext_pos = np.zeros((self.N, self.D))
        self.ext_vel = np.zeros((self.N, self.D))
        self.ext_anchor = np.zeros((self.N, self.D))
        self.stats = WorldStats()
        self.events: list[dict] = []
        self.inbox: dict[int, list[dict]] = {}
        self.exchanges: list = []
        self.exchanges_total = 0
        self.missed = np.zeros(self.N, np.int64)  # consecutive ticks without an action
        self.last_heard = np.zeros(self.N)  # monotonic s of the last join or action
        # The world's serial part of each tick, seconds: (perceive + encode + publish,
        # action decode, integrate + route + record) of the last 100k ticks.
        self.serial: deque[tuple[float, float, float]] = deque(maxlen=100_000)
        self._decode_s = 0.0
        self._t_publish = 0.0
        self.telemetry_map: dict | None = None  # the last telemetry published (dashboards)
        self.survivors: list[int] = []
        self.table = ActionTable(self.N, self.D)  # this tick's actions (world.intake)
        self._answered = asyncio.Event()
        self._stop = asyncio.Event()
        self._resume = asyncio.Event()
        self._resume.set()
        self._joined_event = asyncio.Event()
        self.ready = asyncio.Event()  # set once the router listens and keys are declared
        self.paused = False
        self.abort_reason = ""
        self._alone_since: float | None = None  # since when no agent is joined (running)
        self._alone_said = 0.0
        self.record: RecordWriter | None = None
        self._last_status = 0.0
        self._status_state = "waiting"
        # This process's incarnation: agents that hear another one rejoin at once (a
        # world resumed after kill -9 must not pass for the one they joined).
        self.incarnation = secrets.randbits(62) + 1
        # compiling its kernels before the first tick: since when (monotonic s), else 0
        self.compiling = 0.0
        self.checkpoint_tick = 0  # the newest durable checkpoint's tick (0: none yet)
        self.cfg_map = mind_config_map(replace(self.engine.cfg, learner=opts.learner))
        self._init_hosts()

    # ------------------------------------------------------------------ lifecycle
    def request_stop(self, reason: str = "stop") -> None:
        self.abort_reason = self.abort_reason or reason
        self._stop.set()
        self._resume.set()
        self._answered.set()

    async def run_async(self, progress: Callable[[World], None] | None = None) -> WorldStats:
        import zenoh

        loop = asyncio.get_running_loop()
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                loop.add_signal_handler(sig, self.request_stop, "signal")
            except (NotImplementedError, RuntimeError, ValueError):
                pass
        o = self.o
        if o.connect:
            cfg = zenoh_config("client", connect=[o.connect], **o.zenoh_kwargs)
        else:
            size_router_runtime(o.sessions or self.N + 8)  # agents, observers, launchers
            cfg = zenoh_config("router", listen=[o.listen or "tcp/127.0.0.1:7447"],
                               **o.zenoh_kwargs)
        session = await loop.run_in_executor(None, zenoh.open, cfg)
        try:
            return await self._serve(session, loop, progress)
        finally:
            if self.record is not None:
                self.record.close()
            await loop.run_in_executor(None, session.close)

    async def _serve(self, session, loop, progress) -> WorldStats:
        import zenoh

        run = self.run
        block = zenoh.CongestionControl.BLOCK
        self._session = session
        self.status_pub = session.declare_publisher(keys.status(run), congestion_control=block)
        self.tele_pub = session.declare_publisher(keys.telemetry(run, "world"),
                                                  congestion_control=zenoh.CongestionControl.DROP)
        token = session.liveliness().declare_token(keys.alive(run, "world", 0))
        decls = [
            session.declare_subscriber(keys.all_actions(run),
                                       Coalescer(loop, self._on_action).callback),
            session.declare_subscriber(keys.all_host_actions(run),
                                       Coalescer(loop, self._on_host_action).callback),
            session.declare_subscriber(keys.all_poses(run), bridge(loop, self._on_pose)),
            session.declare_subscriber(keys.all_commands(run), bridge(loop, self._on_command)),
            session.liveliness().declare_subscriber(keys.alive_role(run, "agent"),
                                                    liveliness_bridge(loop, self._on_alive),
                                                    history=True),
            session.declare_queryable(keys.all_joins(run), self._query_callback(loop)),
            session.declare_queryable(keys.info(run), self._info_callback(loop)),
        ]
        try:
            self._open_record()
            # The kernels compile (or load) in a child while the agents join; a world
            # whose medium fits in numpy ticks on it until they are ready.
            self._kernels = asyncio.ensure_future(await_kernels(
                self, None if self._cached else start_warm(self.o.scenario), log))
            self.ready.set()
            await self._wait_for_agents()
            if self.engine.compiled_medium:
                await self._kernels
            await self._await_routes()
            if not self._stop.is_set():
                await self._tick_loop(progress)
            return self.stats
        finally:
            self.stats.finished = time.monotonic()
            self._set_state("aborted" if self.abort_reason == "abort" else "ended")
            self._close_record()
            await settle_kernels(self, log)  # the agents have left on "ended"
            for d in decls:
                d.undeclare()
            token.undeclare()
            self._undeclare_publishers()
            self.status_pub.undeclare()
            self.tele_pub.undeclare()

    # ------------------------------------------------------------------ joining
    def _query_callback(self, loop):
        def callback(query) -> None:
            payload = query.payload.to_bytes() if query.payload is not None else b""
            try:
                loop.call_soon_threadsafe(self._on_join, query, payload)
            except RuntimeError:
                pass

        return callback

    def _info_callback(self, loop):
        """Observers ask for the static world (scenario, obstacles, goals) at any time."""
        def callback(query) -> None:
            try:
                loop.call_soon_threadsafe(self._on_info, query)
            except RuntimeError:
                pass

        return callback

    def _on_info(self, query) -> None:
        try:
            head = {k: v for k, v in self.header().items() if k != "t"}
            head["state"] = self._status_state  # so an observer starts from the truth
            query.reply(query.key_expr, encode_map("info", head))
        finally:
            query.drop()

    async def _wait_for_agents(self) -> None:
        if self.o.expected <= 0:
            return
        self._set_state("waiting")
        deadline = time.monotonic() + self.o.join_timeout
        said = time.monotonic()
        while not (self._joined_event.is_set() or self._stop.is_set()):
            now = time.monotonic()
            left = deadline - now
            if left <= 0 and not self.joined.any():
                log.warning("no agent joined within %.0f s: ending the run (start the "
                            "agents, e.g. daedalus launch --agents 0-%d --credentials "
                            "RUN_DIR/credentials, within --join-timeout)",
                            self.o.join_timeout, self.o.expected - 1)
                self.request_stop("no agents")
                return
            if left <= 0:
                log.warning("%d of %d agents joined within %.0f s; starting with them",
                            int(self.joined.sum()), self.o.expected, self.o.join_timeout)
                return
            if now - said >= WAIT_SAY_S:  # a world started by hand says what it waits for
                said = now
                log.warning("waiting for agents: %d of %d joined; starting with those in "
                            "%.0f s (to wait for fewer, start the world with --agents N, or "
                            "--robots N for a smaller swarm)", int(self.joined.sum()),
                            self.o.expected, left)
            try:
                await asyncio.wait_for(self._first_of(self._joined_event, self._stop),
                                       timeout=min(1.0, left))
            except asyncio.TimeoutError:
                # The status every second: agents that joined early hear the world while
                # it waits for the rest, instead of taking it for silent and rejoining.
                self._publish_status()

    async def _await_routes(self, timeout: float = 5.0) -> None:
        """Wait (at most ``timeout`` s) until every joined agent's perception subscriber
        matches its publisher. An agent's join can reach the world before the router has
        routed its subscriber: tick 0's perception was then lost and the agent coasted
        its first tick (docs/distributed.md)."""
        end = time.monotonic() + timeout
        waiting: list = []
        while time.monotonic() < end and not self._stop.is_set():
            waiting = [k for k in np.nonzero(self.joined)[0].tolist()
                       if self.host_of[k] is None
                       and not self._own_pub(k).matching_status.matching]
            waiting += self._host_routes_waiting()
            if not waiting:
                return
            await asyncio.sleep(0.01)  # polling interval of a bounded wait
        if self._stop.is_set():
            return
        log.warning("perception routes to agents %s not seen within %.0f s; starting",
                    waiting, timeout)

    async def _first_of_timeout(self, event: asyncio.Event, timeout: float) -> None:
        try:
            await asyncio.wait_for(event.wait(), timeout=timeout)
        except asyncio.TimeoutError:
            pass

    @staticmethod
    async def _first_of(*events: asyncio.Event) -> None:
        waiters = [asyncio.ensure_future(e.wait()) for e in events]
        try:
            await asyncio.wait(waiters, return_when=asyncio.FIRST_COMPLETED)
        finally:
            for w in waiters:
                w.cancel()

    # ------------------------------------------------------------------ ticking
    async def _tick_loop(self, progress) -> None:
        eng = self.engine
        self.stats.started = time.monotonic()
        self.stats.first_tick_at = time.time()
        self._set_state("running")
        rate_t0, rate_ticks = time.monotonic(), 0
        period = 1.0 / self.o.rate if self.o.rate else None
        next_tick = time.monotonic()
        while not self._stop.is_set() and not eng.done[0]:
            if self.o.max_ticks is not None and eng.tick >= self.o.max_ticks:
                break
            take_compiled_medium(self, log)
            if self.paused:
                await self._hold_paused()
                rate_t0, rate_ticks, next_tick = time.monotonic(), 0, time.monotonic()
                continue
            t = eng.tick
            t0 = time.perf_counter()
            visible = self._publish(t)
            t_pub = time.perf_counter() - t0
            wait = self.o.deadline
            if period is not None:  # real time: the actions are due at the period's end
                next_tick += period
                wait = max(0.0, next_tick - time.monotonic())
            if self.table.n_waiting > 0:
                try:
                    await asyncio.wait_for(self._answered.wait(), timeout=wait)
                except asyncio.TimeoutError:
                    pass
            if self._stop.is_set():
                break
            t0 = time.perf_counter()
            self._integrate(t, visible)
            self.serial.append((t_pub, self._decode_s, time.perf_counter() - t0))
            if period is not None:
                left = next_tick - time.monotonic()
                if left > 0:  # the next tick starts on the period's boundary, not early
                    await self._first_of_timeout(self._stop, left)
                else:  # the world itself overran: restart the clock, never burst
                    self.stats.overruns += 1
                    next_tick = time.monotonic()
            rate_ticks += 1
            now = time.monotonic()
            if now - rate_t0 >= 1.0:
                self.stats.tick_rate = rate_ticks / (now - rate_t0)
                rate_t0, rate_ticks = now, 0
            if now - self._last_status >= 1.0:
                self._publish_status()
                self._check_abandoned(now)
            if progress is not None:
                progress(self)

    def _check_abandoned(self, now: float) -> None:
        """Every agent gone: say so every ``WAIT_SAY_S`` s, and end the run after
        ``abandoned_after`` s unless one rejoins (the robots only coast meanwhile)."""
        if self.o.expected <= 0 or self.o.abandoned_after <= 0 or self.joined.any():
            self._alone_since = None
            return
        if self._alone_since is None:
            self._alone_since, self._alone_said = now, 0.0
        gone = now - self._alone_since
        if gone >= self.o.abandoned_after:
            log.warning("every agent has left (%.0f s ago): ending the run at tick %d",
                        gone, self.engine.tick)
            self.request_stop("abandoned")
        elif now - self._alone_said >= WAIT_SAY_S:
            self._alone_said = now
            log.warning("every agent has left: the robots coast; the run ends in %.0f s "
                        "unless an agent rejoins", self.o.abandoned_after - gone)

    async def _hold_paused(self) -> None:
        """Wait for resume or stop, telling agents and observers once a second that the
        world is alive and paused (status, and telemetry with the tick frozen): an agent
        that heard nothing for its silence timeout would take the world for dead and
        rejoin, and a dashboard would go on showing the last running frame."""
        self.stats.tick_rate = 0.0
        while not (self._resume.is_set() or self._stop.is_set()):
            self._publish_status()
            if self.telemetry_map is not None:
                self.telemetry_map.update(state="paused", rate=0.0)
                self.tele_pub.put(encode_map("telemetry", self.telemetry_map))
            await self._first_of_timeout(self._resume, 1.0)

    def _publish(self, t: int) -> tuple | None:
        """Send tick ``t``'s perceptions; returns the radio visibility lists for routing."""
        self._decode_s = 0.0
        self._answered.clear()
        live = np.nonzero(self.joined)[0]
        # An agent that missed MAX_MISSED deadlines in a row (a partition its lease has
        # not yet revealed) is no longer waited for; it still gets its perceptions, and
        # its next answer makes it a full member again.
        self.table.begin(live[self.missed[live] < MAX_MISSED])
        self._t_publish = time.monotonic()
        if self.table.n_waiting <= 0:
            self._answered.set()
        if self.o.bare:
            self._send(t, live, _empty_perception(self.N, self.D),
                       np.full(self.N, FLAG_ACTIVE), {})
            return None
        eng, sc = self.engine, self.o.scenario
        vis = eng.visible_lists(0, sc.sensor_range)
        radio = (vis if sc.radio_range == sc.sensor_range
                 else eng.visible_lists(0, sc.radio_range))
        p = _with_visible(eng, vis)
        flags = (p.hit * FLAG_HIT | p.damaged * FLAG_DAMAGED | p.at_goal * FLAG_AT_GOAL
                 | p.active * FLAG_ACTIVE).astype(int)
        self._send(t, live, p, flags, self.inbox)
        return radio

    def _integrate(self, t: int, radio: tuple | None) -> None:
        eng, table = self.engine, self.table
        got = table.got
        commands, has = table.cmd[None], got[None]
        self.worthiness[got] = table.w[got]
        self.mutation_rates[got] = table.mu[got]
        self.rules_version[got] = table.rv[got]
        self.stuck[got] = table.stuck[got]
        outboxes = table.outboxes
        n_got = int(got.sum())
        missing = int(self.joined.sum()) - n_got
        self.stats.coasted += missing
        self.stats.complete += missing <= 0
        self.missed = np.where(got | ~self.joined, 0, self.missed + 1)
        self._bury_the_silent()
        if self.o.bare:
            eng.tick += 1
            self.stats.ticks = eng.tick
            return
        ext = self.external & self.joined
        res = eng.apply(commands, has, ext[None] if ext.any() else None,
                        self.ext_pos[None], self.ext_vel[None])
        self.inbox = medium.route(outboxes, radio) if outboxes else {}
        self.exchanges = [[m["from"], r, m["k"]] for r, msgs in self.inbox.items()
                          for m in msgs if m["k"] == "rules"]
        self.exchanges_total += len(self.exchanges)
        self.survivors += [int(v) for _, _s, v, _d in res.closed]
        self.stats.ticks = eng.tick
        self._record_tick(res)
        self._checkpoint()
        self._telemetry(res)

    # ------------------------------------------------------------------ operator
    def _on_command(self, key: str, data: bytes) -> None:
        try:
            c = CommandMsg.decode(data)
        except ProtocolError as exc:
            self._count(f"command: {exc}")
            return
        if c.run != self.run:
            return
        self._event("command", -1, verb=c.verb, operator=c.operator, reason=c.reason)
        log.warning("operator %s: %s %s", c.operator, c.verb, c.reason)
        if c.verb == "pause":
            self.paused = True
            self._resume.clear()
            self._set_state("paused")
        elif c.verb == "resume":
            self.paused = False
            self._resume.set()
            self._set_state("running")
        elif c.verb in ("stop", "abort"):
            self.request_stop(c.verb)

    # ------------------------------------------------------------------ output
    def _count(self, reason: str, n: int = 1) -> None:
        self.stats.invalid[reason] = self.stats.invalid.get(reason, 0) + n

    @property
    def latencies(self) -> np.ndarray:
        """Perception published -> action received, seconds, of the ticks kept (benches)."""
        return self.table.latencies()

    @property
    def robot_latencies(self) -> list[np.ndarray]:
        """The same per robot."""
        return self.table.robot_latencies()

    def _event(self, kind: str, agent: int, **detail) -> None:
        ev = {"t": "event", "tick": self.engine.tick, "kind": kind, "id": int(agent),
              "wall": time.time(), **detail}
        self.events.append(ev)
        if self.record is not None:
            self.record.write(ev)

    def _set_state(self, state: str) -> None:
        self.stats.state = state
        self._status_state = state
        self._publish_status()

    def _publish_status(self) -> None:
        """The heartbeat (once a second, and at each change of state). It also hands the
        record's buffered events to the OS: a world waiting for agents, compiling or
        paused writes no tick whose write would flush the joins and commands before it."""
        self._last_status = time.monotonic()
        if self.record is not None:
            self.record.flush()
        if hasattr(self, "status_pub"):
            self.status_pub.put(StatusMsg(self.run, self._status_state, self.engine.tick,
                                          self.incarnation, self.checkpoint_tick).encode())

def _empty_perception(n: int, dim: int) -> Perception:
    """What the bare floor sends every robot: nothing seen, standing still, stage 0."""
    z = np.zeros((n, dim))
    return Perception(velocity=z, goal=z, robot_rel=np.zeros((n, 0, dim)),
                      robot_id=np.zeros((n, 0), np.int64), robot_spin=np.zeros((n, 0), np.int8),
                      obstacle_rel=np.zeros((n, 0, dim)), obstacle_radius=np.zeros((n, 0)),
                      hit=np.zeros(n, bool), damaged=np.zeros(n, bool),
                      at_goal=np.zeros(n, bool), stage=np.zeros(n, np.int64),
                      active=np.ones(n, bool))


def _with_visible(eng: BatchEngine, vis):
    """The reference perception of env 0 with precomputed visibility lists."""
    sc = eng.sc
    return perceive(
        eng.pos[0], eng.vel[0], eng.goal_of_robots()[0], eng.spin[0], eng.obstacles[0],
        eng.radii[0], sensor_range=sc.sensor_range, obstacle_margin=sc.obstacle_margin,
        occlusion=sc.obstacles_occlusion, noise=sc.noise_sensor, seed=int(eng.seeds[0]),
        tick=eng.tick, hit=eng.hit[0], damaged=eng.damaged[0], at_goal=eng.at_goal[0],
        stage=eng.stage[0], active=eng.active[0], visible=vis, walls=eng.walls[0],
        wall_half=eng.wall_half[0], compiled=eng.compiled_medium,
    )
