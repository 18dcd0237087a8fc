"""The world's tick traffic: perceptions out, actions in, on a robot's own keys or in its
host's bundle (robots that share one agent process, ``--per-process K``).

A robot that joins with a host name keeps everything of its own (join key, liveliness
token, checkpoint, its own filtered perception and radio); only its tick traffic rides
in its host's one message per tick each way (``agents.protocol.bundle``). The world
checks that every action of a host's bundle belongs to a robot that joined with that
host: a host speaks for its robots and no other.
"""

from __future__ import annotations

import functools
import logging
import time

import numpy as np

from agents.protocol import keys
from agents.protocol.bundle import decode_action_columns, encode_perceptions_columnar
from agents.protocol.messages import ActionMsg, PoseMsg, ProtocolError
from agents.protocol.tick import encode_perceptions

MAX_MISSED = 3  # deadlines an agent may miss in a row before ticks stop waiting for it

log = logging.getLogger("daedalus.world")


def _decode_time(handler):
    """Add the handler's time to the tick's action-decode share of the serial part."""
    @functools.wraps(handler)
    def timed(self, key: str, data: bytes) -> None:
        t0 = time.perf_counter()
        try:
            handler(self, key, data)
        finally:
            self._decode_s += time.perf_counter() - t0

    return timed


class TickTraffic:
    """Mixin of :class:`world.process.World`: sending perceptions, taking actions."""

    def _init_hosts(self) -> None:
        self.host_of: list[str | None] = [None] * self.N  # the host each robot joined with
        # the same as indices into host_names (-1: a process of its own), for array work
        self.host_ix = np.full(self.N, -1, np.int64)
        self.host_names: list[str] = []
        self.host_pubs: dict[str, object] = {}
        # a robot in a process of its own: its perception publisher, declared on first
        # use (declared up front, one per robot, they kept a 10,000-robot world from
        # answering any join for tens of seconds; a host's robots never need one)
        self.pubs: dict[int, object] = {}

    def _set_host(self, k: int, name: str | None) -> None:
        """Robot ``k`` joined with host ``name`` (None: in a process of its own)."""
        self.host_of[k] = name
        if name is None:
            self.host_ix[k] = -1
            return
        if name not in self.host_names:
            self.host_names.append(name)
        self.host_ix[k] = self.host_names.index(name)

    def _host_pub(self, name: str):
        """The publisher of host ``name``'s perception bundles, declared on first use."""
        pub = self.host_pubs.get(name)
        return pub if pub is not None else self._declare(
            self.host_pubs, name, keys.host_perception(self.run, name))

    def _own_pub(self, k: int):
        """The publisher of robot ``k``'s perceptions on its own key, declared on first
        use."""
        pub = self.pubs.get(k)
        return pub if pub is not None else self._declare(
            self.pubs, k, keys.perception(self.run, k))

    def _declare(self, cache: dict, name, key: str):
        """A BLOCK publisher on ``key``, kept as ``cache[name]``."""
        import zenoh  # lazy: the world's module imports without the transport

        pub = cache[name] = self._session.declare_publisher(
            key, congestion_control=zenoh.CongestionControl.BLOCK)
        return pub

    def _split_by_host(self, ids: np.ndarray) -> tuple[list[int], dict[str, list[int]]]:
        """``ids`` (ascending) as (robots of their own process, host -> its robots)."""
        ids = np.asarray(ids, np.int64)
        hix = self.host_ix[ids]
        own = ids[hix < 0].tolist()
        hosted = {self.host_names[h]: ids[hix == h].tolist()
                  for h in np.unique(hix[hix >= 0]).tolist()}
        return own, hosted

    def _send(self, t: int, ids: list[int], p, flags, inboxes: dict) -> None:
        """Publish the perceptions of robots ``ids`` (ascending) from the batch perception
        ``p`` with ``flags (N,)``: a message of its own on a robot's own key, a columnar
        bundle per host for the robots a host runs."""
        own, hosted = self._split_by_host(ids)
        # Every message is encoded before the first is put: each put wakes an agent
        # process, and on a machine with fewer cores than processes every one awake takes
        # its share of the world's core from the encoding still to do (docs/distributed.md,
        # "Ten thousand robots are bound by the two cores").
        bundles = [(self._host_pub(name), encode_perceptions_columnar(
            self.run, t, name, self.N, p, flags, members, inboxes))
            for name, members in hosted.items()]
        if own:
            for k, data in zip(own, encode_perceptions(self.run, t, self.N, p, flags, own,
                                                       inboxes)):
                self._own_pub(k).put(data)
        for pub, data in bundles:
            pub.put(data)

    @_decode_time
    def _on_host_action(self, key: str, data: bytes) -> None:
        name = keys.host_of(key)
        if name is None:
            self._count("host action key")
            return
        try:
            cols, refused = decode_action_columns(data, self.run, name, self.N, self.D,
                                                  self.o.scenario.robots_vmax)
        except ProtocolError as exc:
            self._count(f"host bundle: {exc}")
            return
        for _k, why in refused:
            self._count(why)
        self._take_rows(name, cols)

    def _host_routes_waiting(self) -> list[str]:
        """Hosts with joined robots whose perception bundle has no subscriber yet."""
        hix = self.host_ix[self.joined]
        names = {self.host_names[h] for h in np.unique(hix[hix >= 0]).tolist()}
        return sorted(n for n in names if not self._host_pub(n).matching_status.matching)

    def _undeclare_publishers(self) -> None:
        for pub in [*self.pubs.values(), *self.host_pubs.values()]:
            pub.undeclare()
        self.pubs.clear()
        self.host_pubs.clear()

    @_decode_time
    def _on_action(self, key: str, data: bytes) -> None:
        k = keys.agent_id_of(key)
        try:
            a = ActionMsg.decode(data, self.run, self.N, self.D, self.o.scenario.robots_vmax)
        except ProtocolError as exc:
            self._count(str(exc))
            return
        if k != a.id:
            self._count("id does not match key")
            return
        if self.host_of[k] is not None:
            self._count("action on the own key of a hosted robot")
            return
        self._take_action(k, a)

    def _take_action(self, k: int, a: ActionMsg) -> None:
        """Agent ``k``'s validated action for this tick, on its own key. The rules are
        :meth:`_take_rows`' for one robot, written for one (a per-robot process sends a
        message per tick: array calls would cost more than the rule)."""
        if not self.joined[k]:
            if self.ever_joined[k]:  # in flight when its token dropped (or the run ended):
                self.stats.late += 1  # stale, as an answer past its tick, not a forgery
            else:
                self._count("action from an agent that has not joined")
            return
        table = self.table
        back = self.missed[k] >= MAX_MISSED and not table.got[k]  # not waited for
        if a.tick != self.engine.tick or not (table.waiting[k] or back):
            self.stats.late += 1
            return
        self.last_heard[k] = now = time.monotonic()
        table.take(k, a, now - self._t_publish)
        if not back and table.done_waiting(k):  # a robot back counts, waited for next tick
            self._answered.set()

    def _take_rows(self, name: str, cols) -> None:
        """Host ``name``'s validated action rows (``ActionColumns``) for this tick: a row
        counts if its robot joined with this host, answers this tick and is waited for
        (or is back after missing MAX_MISSED deadlines); else it is counted as late
        (stale, or past its tick) or invalid (another host's robot, never joined)."""
        ids = cols.ids
        foreign = self.host_ix[ids] != (self.host_names.index(name)
                                        if name in self.host_names else -2)
        if foreign.any():
            self._count("action of a robot this host does not run", int(foreign.sum()))
        joined = self.joined[ids] & ~foreign
        stale = ~joined & ~foreign
        if stale.any():
            ever = self.ever_joined[ids[stale]]
            self.stats.late += int(ever.sum())  # in flight when its token dropped
            if not ever.all():
                self._count("action from an agent that has not joined", int((~ever).sum()))
        table = self.table
        back = (self.missed[ids] >= MAX_MISSED) & ~table.got[ids]
        fresh = table.waiting[ids] | back
        ok = joined & fresh if cols.tick == self.engine.tick else np.zeros_like(joined)
        self.stats.late += int((joined & ~ok).sum())
        rows = np.nonzero(ok)[0]
        if not rows.size:
            return
        now = time.monotonic()
        self.last_heard[ids[rows]] = now
        table.take_rows(cols, rows, now - self._t_publish)
        answered = ids[rows[~back[rows]]]  # robots back count, waited for from next tick
        if answered.size and table.done_waiting(answered):
            self._answered.set()

    def _on_pose(self, key: str, data: bytes) -> None:
        k = keys.agent_id_of(key)
        try:
            m = PoseMsg.decode(data, self.run, self.N, self.D)
        except ProtocolError as exc:
            self._count(f"pose: {exc}")
            return
        if k != m.id or not self.external[k]:
            self._count("pose from a body that is not external")
            return
        self.ext_pos[k], self.ext_vel[k] = self.ext_anchor[k] + m.pos, m.vel
