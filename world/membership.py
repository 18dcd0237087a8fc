"""Who is in the run: the world's join queryable, its admission rules, and its failure
detection (a liveliness token dropped, or an agent silent past ``death_after``).

A mixin of ``world.process.World`` (like ``world.traffic`` and ``world.output``): the
state it reads and writes (``joined``, ``alive``, ``pid``, ``last_heard``, ...) is the
world's own. A dead agent's body stays as an inert robot others still sense; a process
with that id may rejoin and take it back.
"""

from __future__ import annotations

import logging
import time

import numpy as np

from agents.protocol import keys
from agents.protocol.messages import JoinReply, JoinRequest, ProtocolError
from world.traffic import MAX_MISSED

log = logging.getLogger("daedalus.world")


class Membership:
    def _on_join(self, query, payload: bytes) -> None:
        try:
            req = JoinRequest.decode(payload)
        except ProtocolError as exc:
            self._count(f"join: {exc}")
            query.drop()
            return
        k = req.id
        asked = str(query.key_expr).rsplit("/", 1)[-1]
        if asked != str(k):  # the key (which the ACL ties to a user) must name the id
            self._count("join: id does not match key")
            reply = JoinReply(False, self.run, k, reason=f"asked on the key of id {asked}")
        elif req.leave:
            reply = self._leave(req)
        else:
            reply = self._admit(req)
            if reply.accepted and self.host_of[k] is None:
                self._own_pub(k)  # before the reply: its route is being made as it joins
        try:
            query.reply(query.key_expr, reply.encode())
        finally:
            query.drop()
        if reply.accepted:
            log.info("agent %d joined (pid %d, %s body)", k, req.pid, req.body)

    def _leave(self, req: JoinRequest) -> JoinReply:
        """An agent leaving on purpose: out of the run, its body an inert robot, no death
        counted (its liveliness token drops right after). Only its own process may."""
        k = req.id
        if req.run == self.run and k < self.N and self.joined[k] and self.pid[k] == req.pid:
            self.joined[k] = False
            self._event("leave", k, pid=req.pid)
            log.warning("agent %d left (its process was stopped); its body stays as an inert "
                        "robot", k)
        return JoinReply(False, self.run, k, reason="left")

    def _admit(self, req: JoinRequest) -> JoinReply:
        k = req.id
        if req.run != self.run:
            return JoinReply(False, self.run, k, reason=f"this world runs {self.run!r}")
        if k >= self.N:
            return JoinReply(False, self.run, k, reason=f"id {k} out of range 0..{self.N - 1}")
        if self.joined[k] and self.pid[k] != req.pid:
            return JoinReply(False, self.run, k, reason=f"id {k} is taken by pid {self.pid[k]}")
        if self.stats.state in ("ended", "aborted"):
            return JoinReply(False, self.run, k, reason="the run is over")
        again = self.joined[k] and self.pid[k] == req.pid
        if req.state is not None and req.state["rules"].size == self.rules.shape[1]:
            self.rules[k] = req.state["rules"]
            self.worthiness[k] = req.state["worthiness"]
            self.mutation_rates[k] = req.state["mutation_rate"]
            self.rules_version[k] = req.state["rules_version"]
        if not again:
            kind = "rejoin" if self.ever_joined[k] else "join"
            self.stats.rejoins += kind == "rejoin"
            self.stats.joins += kind == "join"
            self._event(kind, k, pid=req.pid, body=req.body, resumed=req.state is not None)
        self.joined[k] = True
        self.alive[k] = True
        self.last_heard[k] = time.monotonic()
        self.ever_joined[k] = True
        self.pid[k] = req.pid
        self._set_host(k, req.host)
        self.external[k] = req.body == "maxelbot"
        if self.external[k]:
            # Hardware reports odometry from where it started: anchor it at the body's
            # position now, so the swap-in continues from where the simulated robot was.
            self.ext_anchor[k] = self.engine.pos[0, k]
            self.ext_pos[k] = self.engine.pos[0, k]
            self.ext_vel[k] = 0.0
        if self.joined.sum() >= self.o.expected:
            self._joined_event.set()
        return JoinReply(
            True, self.run, k, seed=int(self.engine.seeds[0]), tick=self.engine.tick,
            n_robots=self.N, dim=self.D, mind=self.cfg_map, rules=self.rules[k],
            spin=int(self.engine.spin[0, k]), worthiness=float(self.worthiness[k]),
            mutation_rate=float(self.mutation_rates[k]),
            rules_version=int(self.rules_version[k]), silence_timeout=self.o.silence_timeout,
            world=self.incarnation,
        )

    def _on_alive(self, key: str, alive: bool) -> None:
        k = keys.agent_id_of(key)
        if k is None or not 0 <= k < self.N:
            self._count("liveliness id")
            return
        self.alive[k] = alive
        if self.stats.state in ("ended", "aborted"):
            self.joined[k] &= alive  # agents leaving after the end are not deaths
            return
        if not alive and self.joined[k]:
            self._declare_dead(k, "lease")

    def _declare_dead(self, k: int, cause: str) -> None:
        """Agent ``k`` is gone (``cause``: its liveliness token dropped, or it stayed
        silent past ``death_after``); its body stays as an inert robot until it rejoins."""
        self.joined[k] = False
        self.stats.deaths += 1
        self._event("death", k, detected=time.time(), cause=cause)
        log.warning("agent %d died at tick %d (%s); its body stays as an inert robot", k,
                    self.engine.tick, cause)
        if self.table.done_waiting(k):
            self._answered.set()

    def _bury_the_silent(self) -> None:
        """Declare dead every joined agent silent for ``death_after`` s and MAX_MISSED
        ticks: the failure detector of the world's own, beside the transport's lease."""
        now = time.monotonic()
        if now - self.last_heard.max(initial=0.0) > 1.0:
            return  # nobody heard for a second: the world's own receive may be stalled
        silent = self.joined & (self.missed >= MAX_MISSED) & (
            now - self.last_heard > self.o.death_after)
        for k in np.nonzero(silent)[0].tolist():
            self._declare_dead(k, "silent")
